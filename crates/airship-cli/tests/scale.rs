//! Nothing lost, nothing silent (issue 7): shards merge into exactly the single run, gaps and
//! overlaps are refused, an interrupted study resumes to the same bits, a diverging
//! realization is isolated, and GNU parallel drives the sharded study.

mod common;

use common::*;
use std::path::PathBuf;
use std::process::Command;

#[test]
fn merged_shards_equal_the_single_run() {
    let dir = tmp("shards");
    let scen = study_file(&dir, 256, 2.0);
    ok(bin().arg("uq").arg(&scen).args(["--quiet", "--out"]).arg(dir.join("single")).output().unwrap());
    for k in [1usize, 2, 3, 8] {
        let parts = dir.join(format!("parts{k}"));
        for i in 0..k {
            ok(bin()
                .arg("uq")
                .arg(&scen)
                .args(["--quiet", "--threads", "1", "--shard", &format!("{i}/{k}"), "--out"])
                .arg(&parts)
                .output()
                .unwrap());
        }
        let shards: Vec<PathBuf> = (0..k).rev().map(|i| parts.join(format!("shard-{i}-of-{k}.shard"))).collect();
        let merged = dir.join(format!("merged{k}"));
        ok(bin().arg("merge").args(&shards).arg("--out").arg(&merged).arg("--quiet").output().unwrap());
        for f in ["stats.csv", "samples.csv", "convergence.csv"] {
            assert!(read(&dir.join("single").join(f)) == read(&merged.join(f)), "{f} differs after merging {k} shards");
        }
    }
    // a gap and an overlap are refused, naming the realizations
    let p = |i: usize| dir.join("parts3").join(format!("shard-{i}-of-3.shard"));
    let o = bin().arg("merge").arg(p(0)).arg(p(2)).arg("--out").arg(dir.join("bad")).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("realizations 85..170 are missing"), "{}", String::from_utf8_lossy(&o.stderr));
    let o = bin().arg("merge").arg(p(0)).arg(p(1)).arg(p(1)).arg(p(2)).arg("--out").arg(dir.join("bad")).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("appear twice"));
    // shards of different studies are refused
    let other = dir.join("other");
    ok(bin().arg("uq").arg(&scen).args(["--quiet", "--seed", "5", "--shard", "1/2", "--out"]).arg(&other).output().unwrap());
    let o = bin()
        .arg("merge")
        .arg(dir.join("parts2/shard-0-of-2.shard"))
        .arg(other.join("shard-1-of-2.shard"))
        .arg("--out")
        .arg(dir.join("bad"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("seed"));
}

/// Issue 15: the quantile sketch (past the exact store's memory budget) is as reproducible as
/// the exact store. A study of 1 100 realizations, enough for the sketch to compact (levels of
/// 128 and 256 items), gives the same `stats.csv` bytes on 1 and 2 threads, in lanes of 1, 4 and
/// 8, merged from 2, 3 and 8 shards, and interrupted then resumed; and its quantiles are close to the exact ones of the
/// same realizations (a sanity check through each cell's std: the rank-error bound itself is
/// tested against exact ranks in `airship_uq::sketch`).
#[test]
fn the_sketch_is_the_same_bits_for_threads_lanes_and_shards() {
    let dir = tmp("sketch_repro");
    let scen = study_file(&dir, 1100, 0.3);
    let run = |out: &str, mode: &str, extra: &[&str]| {
        ok(bin().arg("uq").arg(&scen).args(["--quiet", "--quantiles", mode, "--out"]).arg(dir.join(out)).args(extra).output().unwrap());
        read(&dir.join(out).join("stats.csv"))
    };
    let reference = run("t2", "sketch", &["--threads", "2"]);
    assert!(run("t1", "sketch", &["--threads", "1"]) == reference, "1 thread");
    for lanes in ["1", "8"] {
        assert!(run(&format!("lanes{lanes}"), "sketch", &["--threads", "2", "--lanes", lanes]) == reference, "lanes {lanes}");
    }
    for k in [2usize, 3, 8] {
        let parts = dir.join(format!("parts{k}"));
        for i in 0..k {
            ok(bin()
                .arg("uq")
                .arg(&scen)
                .args(["--quiet", "--quantiles", "sketch", "--threads", "1", "--shard", &format!("{i}/{k}"), "--out"])
                .arg(&parts)
                .output()
                .unwrap());
        }
        let merged = dir.join(format!("merged{k}"));
        ok(bin().arg("merge").arg(&parts).arg("--out").arg(&merged).arg("--quiet").output().unwrap());
        assert!(read(&merged.join("stats.csv")) == reference, "{k} shards merged");
    }
    // interrupted in the middle of a span (after 608 of 1 100; the sketch's spans here are 256
    // realizations) and resumed from the checkpoint: the same bits
    let part = dir.join("resumed");
    let o =
        bin().arg("uq").arg(&scen).args(["--quiet", "--quantiles", "sketch", "--stop-after", "600", "--out"]).arg(&part).output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", String::from_utf8_lossy(&o.stderr));
    ok(bin().arg("uq").arg(&scen).args(["--quiet", "--quantiles", "sketch", "--resume", "--out"]).arg(&part).output().unwrap());
    assert!(read(&part.join("stats.csv")) == reference, "resumed");
    // against the exact quantiles of the same realizations, every cell
    let exact = run("exact", "exact", &[]);
    let table = |b: &[u8]| -> (Vec<String>, Vec<Vec<f64>>) {
        let text = String::from_utf8(b.to_vec()).unwrap();
        let mut lines = text.lines();
        let head: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
        (head, lines.map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect())
    };
    let (head, sk) = table(&reference);
    let (_, ex) = table(&exact);
    let summary: serde_json::Value = serde_json::from_slice(&read(&dir.join("t2/summary.json"))).unwrap();
    assert!(summary["quantiles"].as_str().unwrap().contains("rank error at most 0.47%"), "{}", summary["quantiles"]);
    // the std tells how far a rank error of 0.45% of n can move a quantile of a near-normal cell:
    // at the 2.5% level the density is 0.058/std, so about 0.0045/0.058 = 0.08 std; allow 0.25
    let mut checked = 0;
    for (c, name) in head.iter().enumerate() {
        if !name.ends_with("_q025") && !name.ends_with("_q975") {
            continue;
        }
        let std_col = head.iter().position(|h| *h == name.replace("_q025", "_std").replace("_q975", "_std")).unwrap();
        for (rs, re) in sk.iter().zip(&ex) {
            let tol = 0.25 * re[std_col] + 1e-6 * re[c].abs() + 1e-12;
            assert!((rs[c] - re[c]).abs() <= tol, "{name} at t = {}: sketch {} exact {} (std {})", re[0], rs[c], re[c], re[std_col]);
            checked += 1;
        }
    }
    assert!(checked >= 31 * 14 * 2, "{checked}");
}

#[test]
fn shard_index_from_the_batch_engines_environment() {
    let dir = tmp("env_shard");
    let scen = study_file(&dir, 8, 0.5);
    for (var, val) in [("SLURM_ARRAY_TASK_ID", "1"), ("JOB_COMPLETION_INDEX", "1"), ("AWS_BATCH_JOB_ARRAY_INDEX", "1")] {
        let out = dir.join(var);
        let mut c = bin();
        c.arg("uq").arg(&scen).args(["--quiet", "--shard", "env/4", "--out"]).arg(&out);
        for v in
            ["SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_MIN", "SLURM_ARRAY_TASK_COUNT", "JOB_COMPLETION_INDEX", "AWS_BATCH_JOB_ARRAY_INDEX"]
        {
            c.env_remove(v);
        }
        ok(c.env(var, val).output().unwrap());
        assert!(out.join("shard-1-of-4.shard").exists(), "{var}");
    }
    let o = bin().arg("uq").arg(&scen).args(["--shard", "4/4", "--out"]).arg(dir.join("x")).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn interrupted_study_resumes_to_the_same_bits() {
    let dir = tmp("resume");
    let scen = study_file(&dir, 64, 3.0);
    ok(bin().arg("uq").arg(&scen).args(["--quiet", "--out"]).arg(dir.join("whole")).output().unwrap());
    let part = dir.join("part");
    let o = bin().arg("uq").arg(&scen).args(["--quiet", "--stop-after", "32", "--out"]).arg(&part).output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(part.join("checkpoint.shard").exists() && !part.join("stats.csv").exists());
    ok(bin().arg("uq").arg(&scen).args(["--quiet", "--resume", "--out"]).arg(&part).output().unwrap());
    assert!(read(&dir.join("whole/stats.csv")) == read(&part.join("stats.csv")));
    assert!(read(&dir.join("whole/samples.csv")) == read(&part.join("samples.csv")));
    assert!(!part.join("checkpoint.shard").exists());
}

/// A realization forced to diverge is reported and excluded; the statistics of the others
/// are exactly those of a study of the others alone.
#[test]
fn a_diverging_realization_is_isolated() {
    let dir = tmp("fault");
    let scen = study_file(&dir, 6, 3.0);
    let faulty = dir.join("faulty");
    ok(bin().arg("uq").arg(&scen).args(["--quiet", "--inject-fault", "3", "--out"]).arg(&faulty).output().unwrap());
    let summary: serde_json::Value = serde_json::from_slice(&read(&faulty.join("summary.json"))).unwrap();
    assert_eq!(summary["failed"], 1);
    assert_eq!(summary["failures"][0]["realization"], 3);
    let samples = String::from_utf8(read(&faulty.join("samples.csv"))).unwrap();
    assert!(samples.lines().nth(4).unwrap().contains("diverged"));
    let others: String = samples.lines().enumerate().filter(|(i, _)| *i != 4).map(|(_, l)| format!("{l}\n")).collect();
    std::fs::write(dir.join("others.csv"), others).unwrap();
    let clean = dir.join("clean");
    ok(bin()
        .arg("uq")
        .arg(&scen)
        .args(["--quiet", "--samples-from"])
        .arg(dir.join("others.csv"))
        .arg("--out")
        .arg(&clean)
        .output()
        .unwrap());
    assert!(read(&faulty.join("stats.csv")) == read(&clean.join("stats.csv")));
}

/// GNU parallel runs the shards (docs/scaling.md recipe), then `airship merge`.
#[test]
fn gnu_parallel_drives_the_sharded_study() {
    if Command::new("parallel").arg("--version").output().is_err() {
        assert!(std::env::var_os("CI").is_none(), "GNU parallel is required in CI (.ci/run installs it)");
        eprintln!("skipped: GNU parallel not installed (apt-get install parallel)");
        return;
    }
    let dir = tmp("parallel");
    let scen = study_file(&dir, 32, 2.0);
    ok(bin().arg("uq").arg(&scen).args(["--quiet", "--out"]).arg(dir.join("single")).output().unwrap());
    let b = env!("CARGO_BIN_EXE_airship");
    let script = format!(
        "parallel --will-cite --halt now,fail=1 -j 2 '{b} uq {} --quiet --threads 1 --shard {{}}/4 --out {}' ::: 0 1 2 3 && {b} merge {}/shard-*-of-4.shard --quiet --out {}",
        scen.display(),
        dir.join("parts").display(),
        dir.join("parts").display(),
        dir.join("merged").display()
    );
    ok(Command::new("bash").arg("-c").arg(&script).output().unwrap());
    assert!(read(&dir.join("single/stats.csv")) == read(&dir.join("merged/stats.csv")));
}

/// A real Ctrl-C (SIGINT) in the middle of a study: exit 130 with a checkpoint, then `--resume`
/// gives the same bits as an uninterrupted run.
#[test]
fn sigint_saves_a_checkpoint_and_resume_completes_it() {
    let dir = tmp("sigint");
    let scen = study_file(&dir, 96, 20.0);
    ok(bin().arg("uq").arg(&scen).args(["--quiet", "--out"]).arg(dir.join("whole")).output().unwrap());
    let part = dir.join("part");
    let mut child = bin().arg("uq").arg(&scen).args(["--quiet", "--threads", "1", "--out"]).arg(&part).spawn().unwrap();
    // let it run part of the way (96 x 20 s flights on one thread take about a second)
    std::thread::sleep(std::time::Duration::from_millis(300));
    let killed = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(killed.success());
    let status = child.wait().unwrap();
    if status.code() == Some(0) {
        eprintln!("the study finished before the signal arrived; nothing to resume");
        assert!(read(&dir.join("whole/stats.csv")) == read(&part.join("stats.csv")));
        return;
    }
    assert_eq!(status.code(), Some(130));
    assert!(part.join("checkpoint.shard").exists());
    ok(bin().arg("uq").arg(&scen).args(["--quiet", "--resume", "--out"]).arg(&part).output().unwrap());
    assert!(read(&dir.join("whole/stats.csv")) == read(&part.join("stats.csv")));
}
