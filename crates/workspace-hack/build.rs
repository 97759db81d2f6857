//! Empty: it only lets the crate's `[build-dependencies]` take part in feature resolution.
fn main() {}
