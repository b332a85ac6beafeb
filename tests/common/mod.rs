//! Shared by the command-line tests: run the built `snn` binary (and `snn run`), name temporary
//! paths, write input files, list output folders, look for several needles in an output.
// Each test file compiles this module on its own and uses only part of it.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// The two-goal network of `tests/fixtures/two_goals.snn` (also used by the runtime's session
/// tests): goal 0 runs the motor on one drive neuron, goal 1 on two.
pub const NET: &str = include_str!("../fixtures/two_goals.snn");

/// Runs the built `snn` binary from the repository root: (exit code, stdout, stderr).
pub fn snn(args: &[&str]) -> (i32, String, String) {
    snn_to(args, Stdio::piped())
}

/// [`snn`] with its standard output sent to `stdout` (then the returned stdout is empty).
pub fn snn_to(args: &[&str], stdout: Stdio) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_snn"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(stdout)
        .output()
        .expect("run snn");
    let text = |b: &[u8]| String::from_utf8_lossy(b).into_owned();
    (
        out.status.code().unwrap_or(-1),
        text(&out.stdout),
        text(&out.stderr),
    )
}

/// A temporary path as a command-line argument.
pub fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 temp path")
}

/// The names in folder `dir`, sorted.
pub fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .expect("output folder")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// `snn run INPUT --experiment EXP --out OUT` followed by `extra` (e.g. `["--chip", "3"]`).
pub fn run(input: &Path, experiment: &Path, out: &Path, extra: &[&str]) -> (i32, String, String) {
    let mut args = vec![
        "run",
        s(input),
        "--experiment",
        s(experiment),
        "--out",
        s(out),
    ];
    args.extend(extra);
    snn(&args)
}

/// Writes `contents` to `path` (a test input) and returns the path.
pub fn write_file(path: PathBuf, contents: impl AsRef<[u8]>) -> PathBuf {
    std::fs::write(&path, contents).expect("write a test input");
    path
}

/// Asserts that `text` (a command's output) contains every one of `needles`.
pub fn assert_contains_all(text: &str, needles: &[&str]) {
    for needle in needles {
        assert!(text.contains(needle), "missing `{needle}` in:\n{text}");
    }
}

/// An experiment of `duration_s` seconds on chip 2 (plant seed 4): goal 0 from 0 s, goal 1
/// from `step_s`.
pub fn two_goal_experiment(duration_s: u32, step_s: u32) -> String {
    format!(
        "duration = \"{duration_s} s\"\nchip_seed = 2\nplant_seed = 4\n\
         [[event]]\nat = \"0 s\"\nset = \"goal\"\nvalue = 0\n\
         [[event]]\nat = \"{step_s} s\"\nset = \"goal\"\nvalue = 1\n"
    )
}

/// An examples folder under `parent` for `snn demo` / `snn suite`: the two-goal [`NET`] as
/// `controller.snn`, and as its three experiments `exp` (a goal change at `step_s`) itself, with
/// a hold of `hold` from `step_s + 1` s, and with a probe of `step_s` s from the goal change.
pub fn two_goal_examples(parent: &Path, exp: &str, step_s: u32, hold: &str) -> PathBuf {
    let ex = parent.join("examples");
    std::fs::create_dir_all(ex.join("experiments")).expect("mkdir");
    write_file(ex.join("controller.snn"), NET);
    let hold = format!(
        "{exp}[[event]]\nat = \"{} s\"\nhold = \"{hold}\"\n",
        step_s + 1
    );
    let at = format!("at = \"{step_s} s\"\nset");
    let probe = exp.replace(
        &at,
        &format!(
            "at = \"{step_s} s\"\nprobe = \"learned_1\"\nlength = \"{step_s} s\"\n[[event]]\n{at}"
        ),
    );
    assert_ne!(probe, exp, "the experiment changes the goal at {step_s} s");
    for (name, text) in [
        ("sweep", exp.to_string()),
        ("stop_and_go", hold),
        ("learning", probe),
    ] {
        write_file(ex.join("experiments").join(format!("{name}.toml")), text);
    }
    ex
}
