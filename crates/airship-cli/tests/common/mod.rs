//! Helpers shared by the CLI's integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `airship` binary under test.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_airship"))
}

/// The workspace root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A fresh, empty directory for one test.
pub fn tmp(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Asserts success, printing both streams otherwise.
pub fn ok(o: Output) -> Output {
    assert!(o.status.success(), "stdout {}\nstderr {}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    o
}

/// The paper study cut to `t_f` seconds and `n` realizations, as `dir/study.json`.
pub fn study_file(dir: &Path, n: usize, t_f: f64) -> PathBuf {
    let text = std::fs::read_to_string(root().join("scenarios/paper_uq.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["simulation"]["t_final_s"] = t_f.into();
    v["uq"]["samples"] = n.into();
    v["uq"]["chunk"] = 16.into();
    let p = dir.join("study.json");
    std::fs::write(&p, v.to_string()).unwrap();
    p
}

/// The bytes of a file that must exist.
pub fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Asserts the exit status `code` without a panic; returns stderr.
pub fn fails(o: Output, code: i32) -> String {
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(code), "stdout {}\nstderr {err}", String::from_utf8_lossy(&o.stdout));
    assert!(!err.contains("panicked"), "{err}");
    err
}
