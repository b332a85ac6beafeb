//! End-to-end tests of `snn check`: exit codes and located diagnostics (`snn fmt`: cli_fmt.rs).

mod common;

use common::snn;

#[test]
fn check_exit_codes() {
    let (code, out, _) = snn(&["check", "examples/controller.snn"]);
    assert_eq!(code, 0);
    assert!(out.contains("ok (99 neurons)"), "{out}");
    let (code, _, err) = snn(&["check", "tests/corpus/check/three_mistakes.snn"]);
    assert_eq!(code, 1);
    for place in [
        "three_mistakes.snn:8:9",
        "three_mistakes.snn:9:37",
        "three_mistakes.snn:10:56",
    ] {
        assert!(err.contains(place), "missing {place} in:\n{err}");
    }
    assert!(err.contains("3 errors"), "{err}");
    assert_eq!(snn(&["check"]).0, 1);
    assert_eq!(snn(&["check", "no/such/file.snn"]).0, 1);
}

#[test]
fn invalid_utf8_is_a_located_diagnostic() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("bad.snn");
    std::fs::write(&path, b"const N = 5;\npop a[N];\xff\n").expect("write");
    let (code, _, err) = snn(&["check", path.to_str().expect("utf-8 path")]);
    assert_eq!(code, 1);
    assert!(
        err.contains("E0001") && err.contains("bad.snn:2:10"),
        "{err}"
    );
}
