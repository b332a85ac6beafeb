//! The one exit-code rule of docs/cli.md ("Exit codes"), one test per class and command family:
//! 0 success; 1 the inputs are wrong or a check failed; 2 the command line is wrong; 130
//! interrupted (the Ctrl-C tests of `cli_output_safety.rs` and `cli_suite.rs`).

mod common;

use common::{s, snn, write_file};

const BROKEN: &str = "examples/tutorial/01_mistakes.snn";
const MESSY: &str = "examples/tutorial/01_messy.snn";
const GOOD: &str = "examples/reflex.snn";

fn assert_code(args: &[&str], want: i32) {
    let (code, _, err) = snn(args);
    assert_eq!(code, want, "snn {}:\n{err}", args.join(" "));
}

#[test]
fn success_is_0() {
    assert_code(&["version"], 0);
    assert_code(&["--help"], 0);
    assert_code(&["compile", "--help"], 0);
    assert_code(&["check", GOOD], 0);
    assert_code(&["fmt", "--check", "examples/controller.snn"], 0);
    let dir = tempfile::tempdir().expect("tempdir");
    let img = dir.path().join("a.rolls");
    assert_code(&["compile", GOOD, "-o", s(&img)], 0);
    assert_code(&["inspect", s(&img)], 0);
    assert_code(&["diff", s(&img), s(&img)], 0);
}

#[test]
fn wrong_command_lines_are_2_for_every_command_family() {
    // clap's own errors: an unknown subcommand or option, a missing or malformed value.
    assert_code(&["frobnicate"], 2);
    assert_code(&[], 2);
    for cmd in [
        "check", "fmt", "compile", "inspect", "diff", "profile", "run", "demo", "suite", "version",
    ] {
        assert_code(&[cmd, "--no-such-option"], 2);
    }
    assert_code(&["compile"], 2);
    assert_code(&["compile", GOOD, "--emit", "nonsense"], 2);
    assert_code(&["profile", "--chip", "minus-one"], 2);
    assert_code(&["run", GOOD], 2);
    // Values a command refuses before it reads anything.
    assert_code(&["fmt", MESSY, GOOD], 2);
    assert_code(&["fmt", "--check", "--write", MESSY], 2);
    assert_code(&["compile", GOOD, "--emit", "ir", "--listing"], 2);
    assert_code(&["compile", GOOD], 2);
    assert_code(&["compile", BROKEN, "--emit", "aer"], 2);
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("suite");
    assert_code(&["suite", "--jobs", "0", "--out", s(&out)], 2);
    assert!(!out.exists(), "a wrong command line writes nothing");
}

#[test]
fn wrong_inputs_and_failed_checks_are_1_for_source_commands() {
    let dir = tempfile::tempdir().expect("tempdir");
    let missing = dir.path().join("missing.snn");
    assert_code(&["check", BROKEN], 1);
    assert_code(&["check", s(&missing)], 1);
    assert_code(&["check", s(dir.path())], 1);
    assert_code(&["fmt", "--check", MESSY], 1);
    assert_code(&["fmt", s(&missing)], 1);
    let unparsable = write_file(dir.path().join("bad.snn"), "pop a[;\n");
    assert_code(&["fmt", s(&unparsable)], 1);
    assert_code(&["check", s(&unparsable)], 1);
}

#[test]
fn wrong_inputs_and_failed_checks_are_1_for_image_commands() {
    let dir = tempfile::tempdir().expect("tempdir");
    let missing = dir.path().join("missing.rolls");
    let junk = write_file(dir.path().join("junk.rolls"), b"not an image");
    let (a, b) = (dir.path().join("a.rolls"), dir.path().join("b.rolls"));
    assert_code(&["compile", BROKEN, "-o", s(&a)], 1);
    assert_code(
        &["compile", s(&dir.path().join("missing.snn")), "-o", s(&a)],
        1,
    );
    assert_code(&["inspect", s(&junk)], 1);
    assert_code(&["inspect", s(&missing)], 1);
    assert_code(&["compile", GOOD, "-o", s(&a)], 0);
    assert_code(&["compile", "examples/adder.snn", "-o", s(&b)], 0);
    // `diff` found differences: a failed check.
    assert_code(&["diff", s(&a), s(&b)], 1);
    assert_code(&["diff", s(&a), s(&junk)], 1);
}

#[test]
fn wrong_inputs_are_1_for_run_commands() {
    let dir = tempfile::tempdir().expect("tempdir");
    let missing = dir.path().join("missing.toml");
    let bad = write_file(dir.path().join("bad.toml"), "duration = \"long\"\n");
    let out = dir.path().join("out");
    assert_code(
        &["run", GOOD, "--experiment", s(&missing), "--out", s(&out)],
        1,
    );
    assert_code(&["run", GOOD, "--experiment", s(&bad), "--out", s(&out)], 1);
    assert_code(
        &[
            "run",
            BROKEN,
            "--experiment",
            "examples/experiments/sweep.toml",
            "--out",
            s(&out),
        ],
        1,
    );
    assert!(!out.exists(), "a failed run writes nothing");
    assert_code(&["profile", "--chip", "1", "--biases", BROKEN], 1);
    let examples = dir.path().join("nowhere");
    let suite = dir.path().join("suite");
    assert_code(
        &["suite", "--examples", s(&examples), "--out", s(&suite)],
        1,
    );
    assert_code(&["demo", "--examples", s(&examples), "--out", s(&suite)], 1);
}
