//! Architecture invariants checked on the real dependency graph (`cargo tree`).

use airship_system_tests::root;
use std::process::Command;

fn deps_of(package: &str) -> String {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .current_dir(root())
        .args(["tree", "--offline", "-e", "normal", "--prefix", "none", "-p", package])
        .output()
        .expect("cargo tree runs");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

/// math <- model <- plant, control (model also under control); uq and opt each on its own; plant, control and uq never import each other <- sim <- scenario <- cli;
/// the workspace-hack crate on none of them.
#[test]
fn dependencies_point_one_way() {
    let forbidden: &[(&str, &[&str])] = &[
        ("airship-math", &["airship-model", "airship-plant", "airship-control", "airship-uq", "airship-sim", "serde ", "rand "]),
        ("airship-model", &["airship-plant", "airship-control", "airship-uq", "airship-sim", "airship-scenario", "serde ", "rand "]),
        ("airship-plant", &["airship-control", "airship-uq", "airship-sim", "airship-scenario"]),
        ("airship-control", &["airship-plant", "airship-uq", "airship-sim", "airship-scenario"]),
        ("airship-uq", &["airship-math", "airship-model", "airship-plant", "airship-control", "airship-sim", "airship-scenario"]),
        (
            "airship-opt",
            &["airship-math", "airship-model", "airship-plant", "airship-control", "airship-uq", "airship-sim", "airship-scenario"],
        ),
        ("airship-uq", &["airship-opt"]),
        ("airship-sim", &["airship-uq", "airship-opt", "airship-scenario"]),
        // only third-party crates (it sets their features; it is under the CLI and the module)
        (
            "airship-workspace-hack",
            &[
                "airship-math",
                "airship-model",
                "airship-plant",
                "airship-control",
                "airship-uq",
                "airship-opt",
                "airship-sim",
                "airship-scenario",
            ],
        ),
    ];
    for (pkg, bad) in forbidden {
        let tree = deps_of(pkg);
        for b in *bad {
            assert!(
                !tree.lines().skip(1).any(|l| l.starts_with(b.trim()) && l[b.trim().len()..].starts_with(' ')),
                "{pkg} depends on {b}:\n{tree}"
            );
        }
    }
}
