//! The example as a user runs it: to the end (its checks are the asserts in its main), with
//! its summary printed.

#[test]
fn runs_to_the_end() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_example-custom-controller")).output().expect("the example starts");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "the example failed:\n{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("hover_pd: Completed"), "no summary in:\n{stdout}");
}
