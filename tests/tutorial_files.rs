//! The files of `docs/tutorial.md` (in `examples/tutorial/`) are real: every `.snn` file checks
//! (the deliberately broken one fails with the located errors the tutorial shows), the files
//! the reader types are in canonical formatting, `snn fmt` turns the messy one into the clean
//! one, and the experiments run with the outcomes the tutorial prints. If one of these tests
//! fails, the tutorial's pasted output is stale: re-run its commands and update both.

mod common;

use common::{assert_contains_all, snn};

use std::path::{Path, PathBuf};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The tutorial's files with the given extension, sorted, as paths relative to the root.
fn tutorial_files(ext: &str) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(root().join("examples/tutorial"))
        .expect("examples/tutorial exists")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(ext))
        .map(|n| format!("examples/tutorial/{n}"))
        .collect();
    v.sort();
    v
}

/// The deliberately broken file of step 1 and what `snn check` must say about it.
const BROKEN: &str = "examples/tutorial/01_mistakes.snn";
const BROKEN_DIAGNOSTICS: [&str; 5] = [
    "E0500",
    "01_mistakes.snn:5:11",
    "E0200",
    "01_mistakes.snn:8:9",
    "did you mean `drive`?",
];

/// The valid files and the neuron counts the tutorial shows for them.
const VALID: [(&str, usize); 6] = [
    ("examples/tutorial/01_drive.snn", 5),
    ("examples/tutorial/01_messy.snn", 5),
    ("examples/tutorial/02_open_loop.snn", 15),
    ("examples/tutorial/03_delta.snn", 54),
    ("examples/tutorial/04_learn.snn", 60),
    ("examples/tutorial/04_weak_gate.snn", 60),
];

#[test]
fn every_tutorial_file_checks_and_the_broken_one_fails_located() {
    let files = tutorial_files(".snn");
    let mut known: Vec<&str> = VALID.iter().map(|(f, _)| *f).collect();
    known.push(BROKEN);
    known.sort();
    assert_eq!(
        files, known,
        "a tutorial file was added or removed: list it here and in docs/tutorial.md"
    );
    for (file, neurons) in VALID {
        let (code, out, err) = snn(&["check", file]);
        assert_eq!(code, 0, "{file}:\n{err}");
        assert_eq!(out, format!("{file}: ok ({neurons} neurons)\n"));
    }
    let (code, out, err) = snn(&["check", BROKEN]);
    assert_eq!(code, 1, "{BROKEN} must fail");
    assert!(out.is_empty(), "{out}");
    assert_contains_all(&err, &BROKEN_DIAGNOSTICS);
    assert!(
        err.ends_with(&format!("{BROKEN}: 2 errors\n")),
        "exactly the two mistakes:\n{err}"
    );
}

#[test]
fn tutorial_files_are_canonical_and_fmt_cleans_the_messy_one() {
    for (file, _) in VALID {
        let (code, _, err) = snn(&["fmt", "--check", file]);
        let canonical = !file.ends_with("01_messy.snn");
        assert_eq!(code == 0, canonical, "{file}: {err}");
    }
    let (code, out, _) = snn(&["fmt", "examples/tutorial/01_messy.snn"]);
    assert_eq!(code, 0);
    let clean =
        std::fs::read_to_string(root().join("examples/tutorial/01_drive.snn")).expect("read");
    assert_eq!(out, clean, "`snn fmt 01_messy.snn` prints 01_drive.snn");
}

/// The files whose whole text the tutorial shows (the reader types them from the page).
const SHOWN: [&str; 7] = [
    "01_drive.snn",
    "01_messy.snn",
    "01_mistakes.snn",
    "02_open_loop.snn",
    "03_delta.snn",
    "04_learn.snn",
    "steps.toml",
];

#[test]
fn the_tutorial_names_every_file_of_examples_tutorial() {
    let doc = std::fs::read_to_string(root().join("docs/tutorial.md")).expect("docs/tutorial.md");
    for name in SHOWN {
        let text =
            std::fs::read_to_string(root().join("examples/tutorial").join(name)).expect("read");
        assert!(
            doc.contains(&text),
            "docs/tutorial.md does not show examples/tutorial/{name} as it is"
        );
    }
    for file in tutorial_files(".snn")
        .into_iter()
        .chain(tutorial_files(".toml"))
    {
        assert!(
            doc.contains(&file),
            "docs/tutorial.md does not mention {file}"
        );
    }
}

/// `snn run FILE --experiment EXP --out DIR` (chip from the experiment unless `chip` is given),
/// checked for success; returns the parsed `summary.json`.
fn run(file: &str, exp: &str, chip: Option<&str>, dir: &Path) -> serde_json::Value {
    let stem = Path::new(file).file_stem().expect("file name");
    let out: PathBuf = dir.join(format!(
        "{}-{}",
        stem.to_string_lossy(),
        chip.unwrap_or("exp")
    ));
    let out_s = out.to_str().expect("utf-8 temp path");
    let mut args = vec!["run", file, "--experiment", exp, "--out", out_s];
    if let Some(c) = chip {
        args.extend(["--chip", c]);
    }
    let (code, table, err) = snn(&args);
    assert_eq!(code, 0, "{file} on {exp}:\n{err}");
    assert!(table.contains("hold") || table.contains("probe"), "{table}");
    for name in ["trace.csv", "spikes.csv", "summary.json", "figure.png"] {
        assert!(out.join(name).is_file(), "{file}: {name} not written");
    }
    let text = std::fs::read_to_string(out.join("summary.json")).expect("summary.json");
    serde_json::from_str(&text).expect("summary.json is JSON")
}

fn hold_rise(summary: &serde_json::Value) -> i64 {
    let hold = &summary["hold"];
    let before = hold["command_before"].as_i64().expect("command_before");
    let peak = hold["command_peak"].as_i64().expect("command_peak");
    peak - before
}

#[test]
fn step_6_an_experiment_that_does_not_fit_the_image_runs_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("drive");
    let (code, _, err) = common::run(
        Path::new("examples/tutorial/01_drive.snn"),
        Path::new("examples/tutorial/steps.toml"),
        &out,
        &[],
    );
    assert_eq!(code, 1, "{err}");
    assert_contains_all(
        &err,
        &[
            "E4002",
            "the image has no sensor route",
            "steps.toml:8:8",
            "examples/tutorial/steps.toml: 7 errors",
        ],
    );
    assert!(
        !out.exists(),
        "no output folder for a run that did not start"
    );
}

#[test]
fn step_6_open_loop_holds_still_and_the_feedback_pushes_back() {
    let dir = tempfile::tempdir().expect("tempdir");
    let exp = "examples/tutorial/steps.toml";
    let open = run("examples/tutorial/02_open_loop.snn", exp, None, dir.path());
    let closed = run("examples/tutorial/03_delta.snn", exp, None, dir.path());
    for s in [&open, &closed] {
        let steps = s["steps"].as_array().expect("steps");
        assert_eq!(steps.len(), 4, "four goal steps");
        assert!(
            steps.iter().all(|st| st["reached"] == true),
            "the tutorial shows every step reached on chip 3: {steps:?}"
        );
    }
    // The tutorial: open loop the command does not move during the hold (30 -> 32); with the
    // delta array's correction it is driven up (28 -> 42).
    assert!(hold_rise(&open) <= 3, "open loop: {}", open["hold"]);
    assert!(hold_rise(&closed) >= 8, "feedback: {}", closed["hold"]);
}

/// (probe name, reached) of a run's `summary.json`.
fn probes(summary: &serde_json::Value) -> Vec<(String, bool)> {
    summary["probes"]
        .as_array()
        .expect("probes")
        .iter()
        .map(|p| {
            (
                p["name"].as_str().expect("name").to_string(),
                p["reached"] == true,
            )
        })
        .collect()
}

#[test]
fn step_4_learned_commands_alone_drive_the_robot() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (file, exp) = (
        "examples/tutorial/04_learn.snn",
        "examples/tutorial/learn.toml",
    );
    let probe = |name: &str, reached: bool| (name.to_string(), reached);
    // The outcomes the tutorial prints: on chip 3 (the experiment's) learned_3 ends just under
    // its bin, on chip 2 both learned commands reach their goal.
    assert_eq!(
        probes(&run(file, exp, None, dir.path())),
        vec![probe("learned_1", true), probe("learned_3", false)],
        "chip 3: update docs/tutorial.md step 4 if this changed"
    );
    assert_eq!(
        probes(&run(file, exp, Some("2"), dir.path())),
        vec![probe("learned_1", true), probe("learned_3", true)],
        "chip 2: update docs/tutorial.md step 4 if this changed"
    );
}
