//! End-to-end tests of `snn check`: exit codes and located diagnostics (`snn fmt`: cli_fmt.rs).

mod common;

use common::{assert_contains_all, s, snn, write_file};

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
    assert_eq!(
        snn(&["check"]).0,
        2,
        "a missing argument is a wrong command line"
    );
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

/// Every `.snn` file in the repository: the examples, the tutorial, the corpus, the fixtures.
fn every_snn_file() -> Vec<std::path::PathBuf> {
    fn walk(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
        for e in std::fs::read_dir(dir).expect("read a test folder") {
            let path = e.expect("entry").path();
            if path.is_dir() {
                walk(&path, out);
            } else if path.extension().is_some_and(|x| x == "snn") {
                out.push(path);
            }
        }
    }
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut v = Vec::new();
    for dir in ["examples", "tests/corpus", "tests/fixtures"] {
        walk(&root.join(dir), &mut v);
    }
    v.sort();
    v
}

/// The `N` of `ok (N neurons)` (check) or `FILE: N neurons, ...` (compile).
fn neurons(text: &str, before: &str) -> Option<u64> {
    let start = text.find(before)? + before.len();
    let digits: String = text[start..]
        .chars()
        .take_while(char::is_ascii_digit)
        .collect();
    digits.parse().ok()
}

#[test]
fn check_and_compile_agree_on_every_file_in_the_repository() {
    let files = every_snn_file();
    assert!(files.len() >= 100, "{} files", files.len());
    let dir = tempfile::tempdir().expect("tempdir");
    let image = dir.path().join("out.rolls");
    let (mut ok, mut rejected) = (0, 0);
    for f in &files {
        let f = s(f);
        let (check, out, check_err) = snn(&["check", f]);
        let (compile, _, compile_err) = snn(&["compile", f, "-o", s(&image)]);
        assert_eq!(
            check, compile,
            "{f}: check exits {check}, compile {compile}\n{check_err}\n{compile_err}"
        );
        if check == 0 {
            let n = neurons(&out, ": ok (");
            assert!(n.is_some(), "{f}: {out}");
            let written = format!("{}: ", image.display());
            assert_eq!(
                n,
                neurons(&compile_err, &written),
                "{f}: {out}\n{compile_err}"
            );
            ok += 1;
        } else {
            assert_eq!(check, 1, "{f}: {check_err}");
            rejected += 1;
        }
    }
    // Both kinds occur, so the agreement is not vacuous.
    assert!(
        ok >= 20 && rejected >= 20,
        "{ok} compile, {rejected} rejected"
    );
}

/// Writes `src` as `name` in a fresh folder and runs `snn check` on it.
fn check_source(name: &str, src: &str) -> (i32, String, String) {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = write_file(dir.path().join(name), src);
    snn(&["check", s(&path)])
}

#[test]
fn check_rejects_what_only_the_compiler_knows() {
    let cases = [
        (
            "big.snn",
            "pop a[300];\n",
            "E1001",
            "big.snn:1:5",
            "needs 300 neurons",
        ),
        (
            "bias.snn",
            "params {\n    tau_membrane = 20 ms;\n}\npop a[3];\n",
            "E2005",
            "bias.snn:2:5",
            "unknown ROLLS param `tau_membrane`",
        ),
        (
            "row.snn",
            "pop goal[2] {\n    tonic 400 Hz row 7;\n}\n",
            "E1015",
            "row.snn:2:5",
            "row 7 does not exist",
        ),
        (
            "pins.snn",
            "pop a[4] {\n    at 10..14;\n}\npop b[4] {\n    at 12..16;\n}\n",
            "E1011",
            "pins.snn:5:5",
            "pins of `b` and `a` overlap",
        ),
    ];
    for (name, src, code, place, message) in cases {
        let (exit, out, err) = check_source(name, src);
        assert_eq!(exit, 1, "{name}: {out}{err}");
        assert!(out.is_empty(), "{name}: {out}");
        assert_contains_all(&err, &[code, place, message, &format!("{name}: 1 error")]);
    }
}

#[test]
fn check_counts_the_gate_inverter_as_compile_does() {
    // `gate active(ok)` adds one auxiliary tonic neuron: 3 + 1 + 3 + 5 declared, 13 on the chip.
    // (Level currents strong enough for the inverter to obey `ok`, else E1110.)
    let dir = tempfile::tempdir().expect("tempdir");
    let src = write_file(
        dir.path().join("gate.snn"),
        "params { weight_unit = 200 nA; }\npop cue[3];\npop ok[1];\npop out[3];\npop x[5];\n\
         plastic cue -> out one_to_one +2 init high gate active(ok) -2;\n",
    );
    let (code, out, err) = snn(&["check", s(&src)]);
    assert_eq!(code, 0, "{err}");
    assert!(out.ends_with("gate.snn: ok (13 neurons)\n"), "{out}");
    let image = dir.path().join("gate.rolls");
    let (code, _, err) = snn(&["compile", s(&src), "-o", s(&image)]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains(": 13 neurons, "), "{err}");
}

#[test]
fn check_shows_rounding_warnings_as_compile_does() {
    let dir = tempfile::tempdir().expect("tempdir");
    // As in cli_compile.rs: 0.3 can only be realised on level +1, far more than 25 % off.
    let src = write_file(
        dir.path().join("far.snn"),
        "pop a[4];\npop b[4];\n\
         connect a -> b one_to_one +1;\n\
         connect a -> b pairs(0 -> 1) +2;\n\
         connect a -> b pairs(0 -> 2) +3;\n\
         connect a -> b pairs(0 -> 3) +4;\n\
         connect b -> a one_to_one +0.3;\n",
    );
    let (code, out, err) = snn(&["check", s(&src)]);
    assert_eq!(code, 0, "a warning is not an error: {err}");
    assert!(out.contains("far.snn: ok (8 neurons)"), "{out}");
    let image = dir.path().join("far.rolls");
    let (_, _, compile_err) = snn(&["compile", s(&src), "-o", s(&image)]);
    // compile prints the warnings, then one line about the image written.
    let warnings = compile_err
        .trim_end()
        .rsplit_once('\n')
        .map_or("", |(w, _)| w);
    assert!(warnings.contains("W1032"), "{compile_err}");
    assert_eq!(err.trim_end(), warnings.trim_end());
}

#[test]
fn too_many_populations_name_only_the_largest() {
    // One label per population would make this diagnostic thousands of lines long and slow.
    let src: String = (0..300).map(|i| format!("pop p{i}[1];\n")).collect();
    let (code, _, err) = check_source("many.snn", &src);
    assert_eq!(code, 1);
    assert_contains_all(
        &err,
        &[
            "E1001",
            "needs 300 neurons",
            "292 more populations of 292 neurons",
        ],
    );
    assert_eq!(err.matches("`: 1 neurons").count(), 8, "{err}");
    assert!(err.lines().count() < 60, "{err}");
}

/// `snn check` on a file with errors, run by `script` (util-linux) on a pseudo-terminal, where
/// diagnostics are coloured; `no_color` is the value of `NO_COLOR`, if set.
fn check_on_a_terminal(no_color: Option<&str>) -> String {
    let command = format!(
        "'{}' check tests/corpus/check/three_mistakes.snn",
        env!("CARGO_BIN_EXE_snn")
    );
    let mut c = std::process::Command::new("script");
    c.args(["-qec", &command, "/dev/null"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env_remove("NO_COLOR");
    if let Some(v) = no_color {
        c.env("NO_COLOR", v);
    }
    let out = c.output().expect("run `script` (util-linux)");
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
fn no_color_turns_the_diagnostics_colour_off() {
    let coloured = check_on_a_terminal(None);
    assert!(coloured.contains("E0200"), "{coloured}");
    assert!(
        coloured.contains('\u{1b}'),
        "a terminal gets colour:\n{coloured}"
    );
    let plain = check_on_a_terminal(Some("1"));
    assert!(plain.contains("E0200"), "{plain}");
    assert!(
        !plain.contains('\u{1b}'),
        "NO_COLOR=1 still coloured:\n{plain}"
    );
    // no-color.org: an empty NO_COLOR is as if unset.
    assert!(check_on_a_terminal(Some("")).contains('\u{1b}'));
}
