//! End-to-end tests of `snn suite`: the repeated sweep equals `sweep10.toml`, the per-chip
//! lines and the table agree with `suite.json` and with each run's `summary.json`, the
//! results do not depend on `--jobs`, and bad arguments exit 2 with a message before anything
//! runs.

mod common;

use common::{assert_contains_all, names, s, snn, two_goal_examples, two_goal_experiment};

use std::path::Path;
use std::sync::LazyLock;

use serde_json::Value;
use snn::run_cmds::read_experiment;
use snn::suite_cmd::{parse_chips, repeated_file};
use snn_runtime::Summary;
use snn_runtime::suite::repeat_goal_events;

fn examples() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples")
}

/// The schedule without spans: what the runner acts on.
fn schedule(e: &snn_runtime::Experiment) -> Vec<String> {
    e.events
        .iter()
        .map(|ev| format!("{} {:?}", ev.at.us(), ev.action))
        .collect()
}

#[test]
fn ten_repeated_sweeps_are_sweep10() {
    let sweep = read_experiment(&examples().join("experiments/sweep.toml")).expect("sweep");
    let ten = read_experiment(&examples().join("experiments/sweep10.toml")).expect("sweep10");
    let rep = repeated_file(&sweep, 10).expect("repeat");
    for e in [&repeat_goal_events(&sweep.exp, 10), &rep.exp] {
        assert_eq!(e.duration, ten.exp.duration);
        assert_eq!(
            (e.chip_seed, e.plant_seed, &e.goal),
            (ten.exp.chip_seed, ten.exp.plant_seed, &ten.exp.goal)
        );
        assert_eq!(e.plant, ten.exp.plant);
        assert_eq!(e.metrics, ten.exp.metrics);
        assert_eq!(schedule(e), schedule(&ten.exp));
    }
    // One repetition is the file itself; `learning = false` at 0 s is not repeated.
    assert_eq!(
        schedule(&repeat_goal_events(&sweep.exp, 1)),
        schedule(&sweep.exp)
    );
    let learning = schedule(&rep.exp)
        .iter()
        .filter(|l| l.contains("Learning"))
        .count();
    assert_eq!(learning, 1);
}

#[test]
fn chip_lists_parse_and_bad_ones_are_explained() {
    assert_eq!(
        parse_chips("1..=20").expect("range"),
        (1..=20).collect::<Vec<_>>()
    );
    assert_eq!(parse_chips("5,1,2").expect("list"), [1, 2, 5]);
    assert_eq!(parse_chips("7").expect("one"), [7]);
    assert_eq!(parse_chips(" 1..=3, 9 ").expect("mix"), [1, 2, 3, 9]);
    let err = |t: &str| parse_chips(t).expect_err(t);
    assert!(err("5..=2").contains("empty range"), "{}", err("5..=2"));
    assert!(err("5..2").contains("`A..=B`"), "{}", err("5..2"));
    assert!(err("1,,2").contains("empty item"));
    assert!(err("1..=3,2").contains("chip 2 is listed twice"));
    assert!(err("x").contains("`x` is not a chip number"));
    assert!(err("-1").contains("not a chip number"));
}

#[test]
fn bad_arguments_exit_2_with_a_message_and_write_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("out");
    for (args, needle) in [
        (
            vec!["--chips", "5..=2"],
            "error: --chips: `5..=2` is an empty range",
        ),
        (
            vec!["--chips", "5..2"],
            "error: --chips: `5..2`: write an inclusive range",
        ),
        (
            vec!["--chips", "1,1"],
            "error: --chips: chip 1 is listed twice",
        ),
        (vec!["--sweeps", "0"], "error: --sweeps must be at least 1"),
        (vec!["--jobs", "0"], "error: --jobs must be at least 1"),
    ] {
        let mut a = vec!["suite", "--out", s(&out)];
        a.extend(&args);
        let (code, stdout, err) = snn(&a);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(stdout.is_empty(), "{stdout}");
        assert!(!out.exists(), "{args:?} created the output folder");
    }
    // A missing examples folder is an unreadable file: exit 1, still nothing written.
    let missing = dir.path().join("nowhere");
    let (code, _, err) = snn(&["suite", "--examples", s(&missing), "--out", s(&out)]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("nowhere"), "{err}");
    assert!(!out.exists());
}

fn read_json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).expect("json")
}

fn read_summary(path: &Path) -> Summary {
    serde_json::from_value(read_json(path)).expect("summary.json is a Summary")
}

/// Recomputes the numbers of one `suite.json` result from the run folder's `summary.json`
/// files and checks the criteria flags against the limits written in docs/cli.md.
fn check_result(r: &Value, out: &Path) {
    let folder = format!(
        "{}-{}",
        r["placement"].as_str().expect("placement"),
        r["chip"]
    );
    let d = out.join(&folder);
    assert_eq!(r["outputs"], d.display().to_string());
    let sweep = read_summary(&d.join("sweep/summary.json"));
    let hold = read_summary(&d.join("stop_and_go/summary.json"));
    let learning = read_summary(&d.join("learning/summary.json"));
    let c = &r["criteria"];
    let reached = sweep.steps.iter().filter(|s| s.reached).count();
    assert_eq!(c["S"]["reached"], reached);
    assert_eq!(c["S"]["steps"], sweep.steps.len());
    assert_eq!(c["S"]["pass"], reached == sweep.steps.len());
    let pooled = sweep.pooled_fluctuation(800.0, 1200.0);
    assert_eq!(c["D"]["pooled_std"].as_f64(), pooled.map(|f| f.std));
    assert_eq!(
        c["D"]["pass"],
        pooled.is_some_and(|f| f.std <= 1.1 * f.plant_std)
    );
    let h = hold.hold.as_ref();
    assert_eq!(c["H"]["recovery_s"].as_f64(), h.and_then(|h| h.recovery_s));
    assert_eq!(
        c["H"]["pass"],
        h.is_some_and(|h| h.reached
            && h.recovery_s.is_some_and(|x| x <= 5.0)
            && h.command_peak > h.command_before)
    );
    let within = learning
        .probes
        .iter()
        .filter(|p| p.reached && p.time_s.is_some_and(|t| t <= 1.0))
        .count();
    assert_eq!(c["L"]["within_1s"], within);
    assert_eq!(c["L"]["probes"], learning.probes.len());
    for side in ["rising", "falling"] {
        let mut v: Vec<f64> = sweep
            .steps
            .iter()
            .filter(|s| s.reached && s.rising == (side == "rising") && s.from.is_some())
            .filter_map(|s| s.settling_s)
            .collect();
        v.sort_by(f64::total_cmp);
        assert_eq!(c["M"][format!("{side}_steps")], v.len());
        let median = match v.len() {
            0 => None,
            n if n % 2 == 1 => Some(v[n / 2]),
            n => Some((v[n / 2 - 1] + v[n / 2]) / 2.0),
        };
        assert_eq!(c["M"][format!("{side}_median_s")].as_f64(), median);
    }
    let flags: Vec<bool> = ["S", "M", "D", "H", "L"]
        .iter()
        .map(|l| c[*l]["pass"].as_bool().expect("flag"))
        .collect();
    assert_eq!(r["pass"], flags.iter().all(|&f| f));
}

/// The per-chip line `suite.json`'s result calls for.
fn expected_line(r: &Value) -> String {
    let head = format!(
        "{} chip {:>2}: ",
        r["placement"].as_str().expect("placement"),
        r["chip"].as_u64().expect("chip")
    );
    let failed: Vec<&str> = r["failed"]
        .as_array()
        .expect("failed")
        .iter()
        .map(|f| f.as_str().expect("letter"))
        .collect();
    if failed.is_empty() {
        format!("{head}pass")
    } else {
        format!("{head}fail {} (", failed.join(" "))
    }
}

const HEADER: &str = "| placement | S | M | D | H | L | whole suite | probes <= 1 s | pooled std / plant |\n|---|---|---|---|---|---|---|---|---|\n";

#[test]
fn one_chip_with_the_real_controller_agrees_with_its_summaries() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("suite");
    let (code, stdout, err) = snn(&[
        "suite",
        "--chips",
        "1",
        "--placement",
        "mismatch",
        "--sweeps",
        "1",
        "--out",
        s(&out),
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(names(&out), ["mismatch-1", "suite.json"]);
    assert_eq!(
        names(&out.join("mismatch-1")),
        [
            "controller.rolls",
            "learning",
            "profile.toml",
            "stop_and_go",
            "sweep"
        ]
    );
    assert_eq!(
        names(&out.join("mismatch-1/sweep")),
        ["experiment.toml", "summary.json"]
    );
    let doc = read_json(&out.join("suite.json"));
    assert_eq!(doc["chips"], serde_json::json!([1]));
    assert_eq!(doc["sweeps"], 1);
    assert_eq!(doc["profile_biases"], "program");
    assert_eq!(doc["plant_seed"], serde_json::Value::Null);
    let r = &doc["results"][0];
    check_result(r, &out);
    // One sweep of sweep.toml: 13 goal steps.
    assert_eq!(r["criteria"]["S"]["steps"], 13);
    let lines: Vec<&str> = stdout.lines().collect();
    assert!(lines[0].starts_with(&expected_line(r)), "{stdout}");
    assert_eq!(lines[1], "");
    assert!(stdout.contains(HEADER), "{stdout}");
    let t = &doc["table"][0];
    let ratio = match (
        t["pooled_ratio_min"].as_f64(),
        t["pooled_ratio_max"].as_f64(),
    ) {
        (Some(a), Some(b)) => format!("{a:.2}-{b:.2}"),
        _ => "none".into(),
    };
    let n = |l: &str| u64::from(r["criteria"][l]["pass"] == true);
    let row = format!(
        "| mismatch-aware | {} | {} | {} | {} | {} | {} | {} of 5 | {ratio} |",
        n("S"),
        n("M"),
        n("D"),
        n("H"),
        n("L"),
        u64::from(r["pass"] == true),
        r["criteria"]["L"]["within_1s"]
    );
    assert_eq!(lines[4], row, "{stdout}");
    // The repeated sweep written next to its summary is a file `snn run` reads.
    let again = read_experiment(&out.join("mismatch-1/sweep/experiment.toml")).expect("reads");
    assert_eq!(again.exp.duration.us(), 130_000_000);
}

/// Goal 0, then goal 1 (the experiment's text, as written to a file).
static EXP: LazyLock<String> = LazyLock::new(|| two_goal_experiment(4, 2));

#[test]
fn results_do_not_depend_on_the_number_of_jobs() {
    let dir = tempfile::tempdir().expect("tempdir");
    let ex = two_goal_examples(dir.path(), &EXP, 2, "500 ms");
    let out = dir.path().join("out");
    let suite = |jobs: &str| {
        let (code, stdout, err) = snn(&[
            "suite",
            "--chips",
            "1,2",
            "--sweeps",
            "2",
            "--examples",
            s(&ex),
            "--out",
            s(&out),
            "--jobs",
            jobs,
        ]);
        assert_eq!(code, 0, "{err}");
        (
            stdout,
            std::fs::read_to_string(out.join("suite.json")).expect("suite.json"),
        )
    };
    let (one, json_one) = suite("1");
    let (three, json_three) = suite("3");
    assert_eq!(one, three);
    // The manifest checksums the summaries, whose wall times differ: compare its paths only.
    let without_manifest = |text: &str| {
        let mut doc: Value = serde_json::from_str(text).expect("json");
        let manifest = doc["manifest"].take();
        let paths: Vec<Value> = manifest
            .as_array()
            .expect("a manifest")
            .iter()
            .map(|e| e["path"].clone())
            .collect();
        (doc, paths)
    };
    assert_eq!(without_manifest(&json_one), without_manifest(&json_three));
    let doc: Value = serde_json::from_str(&json_one).expect("json");
    let results = doc["results"].as_array().expect("results");
    // Placement first, chips in order.
    let order: Vec<String> = results
        .iter()
        .map(|r| format!("{}-{}", r["placement"].as_str().expect("p"), r["chip"]))
        .collect();
    assert_eq!(order, ["mismatch-1", "mismatch-2", "naive-1", "naive-2"]);
    let lines: Vec<&str> = one.lines().collect();
    for (r, line) in results.iter().zip(&lines) {
        check_result(r, &out);
        assert!(line.starts_with(&expected_line(r)), "{one}");
        // Two sweeps of goals 0, 1: steps 0, 1, 0, 1.
        assert_eq!(r["criteria"]["S"]["steps"], 4);
    }
    assert_contains_all(&one, &[HEADER]);
    // One probe in the learning file, two chips per placement.
    assert!(lines[7].starts_with("| mismatch-aware | "), "{one}");
    assert!(lines[8].starts_with("| naive | "), "{one}");
    for l in &lines[7..9] {
        assert!(l.contains(" of 2 | "), "{one}");
    }
}

#[test]
fn criteria_bounds_and_the_failure_details() {
    use snn_runtime::suite::{Tally, Verdict};
    let pass = Verdict {
        reached: (121, 121),
        rising: (Some(5.0), 60),
        falling: (Some(3.0), 60),
        pooled: Some((110.0, 100.0, 40)),
        worst_step_ratio: Some(1.3),
        hold: Some((true, Some(5.0), 21, 22)),
        probes: (5, 5),
    };
    // Every bound is inclusive; the worst single step is information only.
    assert!(pass.pass(), "{}", pass.details());
    assert_eq!(pass.details(), "");
    let fail = Verdict {
        reached: (115, 121),
        rising: (Some(5.05), 60),
        falling: (None, 0),
        pooled: Some((111.0, 100.0, 40)),
        hold: Some((true, Some(1.9), 21, 21)),
        probes: (4, 5),
        ..pass.clone()
    };
    assert_eq!(fail.failed(), ["S", "M", "D", "H", "L"]);
    assert_eq!(
        fail.details(),
        "sweep 115/121 reached; median settling rising 5.05 s / falling none; \
         pooled std/plant 1.11; stop-and-go: recovered in 1.90 s, command 21 -> 21; probes 4/5"
    );
    let no_hold = Verdict {
        hold: None,
        pooled: None,
        ..pass.clone()
    };
    assert_eq!(no_hold.failed(), ["D", "H"]);
    assert_eq!(
        no_hold.details(),
        "no settled step in 800..1200; stop-and-go: no hold"
    );
    let slow = Verdict {
        hold: Some((true, Some(5.1), 21, 60)),
        ..pass.clone()
    };
    assert_eq!(slow.failed(), ["H"]);
    let t = Tally::of(&[&pass, &fail, &no_hold], 5);
    assert_eq!(t.counts, [2, 2, 1, 1, 2]);
    assert_eq!(
        t.row("naive"),
        "| naive | 2 | 2 | 1 | 1 | 2 | 1 | 14 of 15 | 1.10-1.11 |"
    );
}
