//! Hostile inputs on the command line: lines too long for the diagnostic renderer, nesting
//! too deep for the parser, endless or huge files and folders where a file belongs. Each gives
//! a located or named error and exit code 1, never a panic (exit 101) or a hang.

mod common;

use std::path::{Path, PathBuf};

use common::{s, snn, write_file};

/// The text `head`, then a line of 65 540 spaces and `@`: a syntax error past column 65 535.
fn far_column(head: &str) -> String {
    format!("{head}\n{}@\n", " ".repeat(65_540))
}

/// Asserts a located failure at `place` with exit code 1 whose every line is short.
fn assert_located(out: (i32, String, String), place: &str) {
    let (code, _, err) = out;
    assert_eq!(code, 1, "{err}");
    assert!(err.contains(place), "missing `{place}` in:\n{err}");
    let longest = err.lines().map(|l| l.chars().count()).max().unwrap_or(0);
    assert!(
        longest < 300,
        "a line of {longest} characters in:\n{err:.2000}"
    );
    assert!(err.contains('…'), "no excerpt marker in:\n{err:.2000}");
}

#[test]
fn a_syntax_error_past_column_65535_is_located_in_each_text_kind() {
    let dir = tempfile::tempdir().expect("tempdir");
    let src = write_file(dir.path().join("col.snn"), far_column("const N = 3;"));
    assert_located(snn(&["check", s(&src)]), "col.snn:2:65541");

    let exp = write_file(dir.path().join("bad.toml"), far_column("duration_s = 1"));
    let out = dir.path().join("out");
    assert_located(
        common::run(Path::new("examples/reflex.snn"), &exp, &out, &[]),
        "bad.toml:2:",
    );
    assert!(!out.exists(), "nothing is written for a bad experiment");

    let x = dir.path().join("x.rolls");
    assert_located(
        snn(&[
            "compile",
            "examples/reflex.snn",
            "--profile",
            s(&exp),
            "-o",
            s(&x),
        ]),
        "bad.toml:2:",
    );
    assert!(!x.exists());
}

#[test]
fn two_hundred_thousand_minus_signs_are_too_deep() {
    let dir = tempfile::tempdir().expect("tempdir");
    let src = format!("const N = {}3;\n", "-".repeat(200_000));
    let path = write_file(dir.path().join("minus.snn"), src);
    let out = snn(&["check", s(&path)]);
    assert!(out.2.contains("E0101"), "{}", &out.2);
    assert_located(out, "minus.snn:1:");
}

/// Asserts exit code 1 and an error naming `file` and `limit`.
fn assert_too_large(out: (i32, String, String), file: &str, limit: &str) {
    let (code, _, err) = out;
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains(&format!("{file}: larger than the {limit} limit")),
        "{err}"
    );
}

#[cfg(unix)]
#[test]
fn an_endless_input_stops_at_the_limit() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("out");
    let z = "/dev/zero";
    assert_too_large(snn(&["check", z]), z, "16 MiB");
    assert_too_large(snn(&["inspect", z]), z, "32 MiB");
    assert_too_large(
        common::run(Path::new("examples/reflex.snn"), Path::new(z), &out, &[]),
        z,
        "16 MiB",
    );
    assert_too_large(
        common::run(
            Path::new(z),
            Path::new("examples/experiments/stop_and_go.toml"),
            &out,
            &[],
        ),
        z,
        "16 MiB",
    );
    assert!(!out.exists());
    let x = dir.path().join("x.rolls");
    assert_too_large(
        snn(&[
            "compile",
            "examples/reflex.snn",
            "--profile",
            z,
            "-o",
            s(&x),
        ]),
        z,
        "16 MiB",
    );
    assert_too_large(snn(&["profile", "--chip", "1", "--biases", z]), z, "16 MiB");
}

/// A sparse file of `len` bytes (no disk used).
fn sparse(path: PathBuf, len: u64) -> PathBuf {
    std::fs::File::create(&path)
        .and_then(|f| f.set_len(len))
        .expect("sparse file");
    path
}

#[test]
fn a_file_one_byte_past_the_limit_is_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let src = sparse(dir.path().join("big.snn"), snn::limits::TEXT_LIMIT + 1);
    assert_too_large(snn(&["check", s(&src)]), "big.snn", "16 MiB");
    assert_too_large(snn(&["fmt", "--check", s(&src)]), "big.snn", "16 MiB");
    let img = sparse(dir.path().join("big.rolls"), snn::limits::IMAGE_LIMIT + 1);
    assert_too_large(snn(&["inspect", s(&img)]), "big.rolls", "32 MiB");
    let out = dir.path().join("out");
    let exp = Path::new("examples/experiments/stop_and_go.toml");
    assert_too_large(common::run(&img, exp, &out, &[]), "big.rolls", "32 MiB");
    assert_too_large(common::run(&src, exp, &out, &[]), "big.snn", "16 MiB");
}

#[test]
fn a_folder_as_input_is_an_error() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = s(dir.path());
    for args in [
        vec!["check", d],
        vec!["inspect", d],
        vec!["fmt", "--check", d],
    ] {
        let (code, _, err) = snn(&args);
        assert_eq!(code, 1, "{args:?}: {err}");
        assert!(err.contains("is a folder"), "{args:?}: {err}");
    }
}

#[test]
fn thousands_of_errors_show_the_first_fifty_and_a_count() {
    let dir = tempfile::tempdir().expect("tempdir");
    let src: String = (0..2000).map(|k| format!("const A{k} = X;\n")).collect();
    let path = write_file(dir.path().join("many.snn"), src);
    let (code, _, err) = snn(&["check", s(&path)]);
    assert_eq!(code, 1);
    assert!(err.contains("many.snn:50:"), "{err:.2000}");
    assert!(!err.contains("many.snn:51:"), "{err:.2000}");
    assert!(
        err.contains("many.snn: 1950 more diagnostics not shown"),
        "{err:.2000}"
    );
}
