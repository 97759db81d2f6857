//! No code. A dependency of the CLI and the Python module that turns on, in crates shared with
//! the rest of the workspace, the features the workspace's test build turns on, so that `cargo
//! build -p airship-cli`, the wheel and `cargo test --workspace` share one build (the
//! workspace-hack pattern; the list and why: this crate's Cargo.toml).
