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
        if !canonical {
            // The line the tutorial prints, with the hint it gives.
            assert_eq!(
                err,
                format!("{file}: not in canonical formatting (run `snn fmt --write`)\n")
            );
        }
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
    // Step 7 quotes the controller's goal command.
    let controller =
        std::fs::read_to_string(root().join("examples/controller.snn")).expect("controller.snn");
    let goal_cmd = controller
        .lines()
        .find(|l| l.starts_with("command goal_cmd"))
        .expect("examples/controller.snn has a goal command");
    assert!(
        doc.contains(&format!("```\n{goal_cmd}\n```")),
        "docs/tutorial.md step 7 does not quote `{goal_cmd}` as it is"
    );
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

/// What `snn run` left behind: the parsed `summary.json` and the output folder.
struct Run {
    summary: serde_json::Value,
    out: PathBuf,
}

/// `snn run INPUT --experiment EXP --out DIR` (chip from the experiment unless `chip` is given)
/// with the program's biases for the profile, checked for success and for the chip the table
/// names.
fn run(input: &str, exp: &str, chip: Option<&str>, expect_chip: u32, dir: &Path) -> Run {
    run_with(input, exp, chip, expect_chip, dir, "program")
}

/// [`run`] with `--profile-biases BIASES` (`program` or `default`): for a `.snn` input the
/// stderr line the tutorial shows names the chip and the biases it was profiled under.
fn run_with(
    input: &str,
    exp: &str,
    chip: Option<&str>,
    expect_chip: u32,
    dir: &Path,
    biases: &str,
) -> Run {
    let stem = Path::new(input).file_stem().expect("file name");
    let out: PathBuf = dir.join(format!(
        "{}-{}-{biases}",
        stem.to_string_lossy(),
        chip.unwrap_or("exp")
    ));
    let out_s = out.to_str().expect("utf-8 temp path");
    let mut args = vec!["run", input, "--experiment", exp, "--out", out_s];
    if let Some(c) = chip {
        args.extend(["--chip", c]);
    }
    let source = input.ends_with(".snn");
    if source {
        args.extend(["--profile-biases", biases]);
    }
    let (code, table, err) = snn(&args);
    assert_eq!(code, 0, "{input} on {exp}:\n{err}");
    assert!(table.contains("hold") || table.contains("probe"), "{table}");
    assert!(
        table.contains(&format!(" on chip {expect_chip}: ")),
        "{input} on {exp} should run on chip {expect_chip}:\n{table}"
    );
    if source {
        let under = if biases == "default" {
            "the default biases"
        } else {
            "the program's biases"
        };
        let line = err.lines().next().unwrap_or_default();
        assert!(
            line.starts_with(&format!(
                "profiled chip {expect_chip} (rolls-{expect_chip:04}): 256 neurons at 200 Hz"
            )) && line.ends_with(&format!(" under {under}")),
            "the profile line the tutorial shows:\n{err}"
        );
    }
    for name in ["trace.csv", "spikes.csv", "summary.json", "figure.png"] {
        assert!(out.join(name).is_file(), "{input}: {name} not written");
    }
    let text = std::fs::read_to_string(out.join("summary.json")).expect("summary.json");
    let summary = serde_json::from_str(&text).expect("summary.json is JSON");
    Run { summary, out }
}

/// How far the motor command rose during the hold (peak minus the command before it).
fn hold_rise(summary: &serde_json::Value) -> i64 {
    let hold = &summary["hold"];
    let before = hold["command_before"].as_i64().expect("command_before");
    let peak = hold["command_peak"].as_i64().expect("command_peak");
    peak - before
}

/// `reached` of every goal step of a run, in order.
fn reached(summary: &serde_json::Value) -> Vec<bool> {
    summary["steps"]
        .as_array()
        .expect("steps")
        .iter()
        .map(|st| st["reached"] == true)
        .collect()
}

/// The spike count of every neuron of `population` in `spikes.csv` over `[from, to)` seconds
/// that fired there, by its index as the file writes it (`"f,g"` quoted for a relation array),
/// unquoted.
fn spike_counts(
    spikes: &Path,
    population: &str,
    from: f64,
    to: f64,
) -> std::collections::BTreeMap<String, usize> {
    let text = std::fs::read_to_string(spikes).expect("spikes.csv");
    let mut counts: std::collections::BTreeMap<String, usize> = Default::default();
    for line in text.lines().skip(1) {
        // time_s,neuron,population,index: the index is the rest of the line (it may hold a
        // quoted comma).
        let mut fields = line.splitn(4, ',');
        let t: f64 = fields
            .next()
            .expect("time")
            .parse()
            .expect("time is a number");
        let _neuron = fields.next().expect("neuron");
        if fields.next() != Some(population) || t < from || t >= to {
            continue;
        }
        let index = fields.next().expect("index").trim_matches('"').to_string();
        *counts.entry(index).or_default() += 1;
    }
    counts
}

/// The most active neuron of `population` in `spikes.csv` over `[from, to)` seconds, by its
/// index (see [`spike_counts`]).
fn busiest(spikes: &Path, population: &str, from: f64, to: f64) -> String {
    spike_counts(spikes, population, from, to)
        .into_iter()
        .max_by_key(|(_, n)| *n)
        .map(|(i, _)| i)
        .unwrap_or_else(|| panic!("no spike of {population} in {from}..{to} s"))
}

/// The mean raw gyro of `trace.csv` over `[from, to)` seconds: the tutorial's `awk` check.
fn mean_gyro(trace: &Path, from: f64, to: f64) -> f64 {
    let text = std::fs::read_to_string(trace).expect("trace.csv");
    let (mut sum, mut n) = (0.0, 0usize);
    for line in text.lines().skip(1) {
        let mut fields = line.split(',');
        let t: f64 = fields
            .next()
            .expect("time")
            .parse()
            .expect("time is a number");
        let gyro: f64 = fields
            .next()
            .expect("gyro")
            .parse()
            .expect("gyro is a number");
        if t >= from && t < to {
            sum += gyro;
            n += 1;
        }
    }
    assert!(n > 0, "no gyro sample in {from}..{to} s");
    sum / n as f64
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
            "`plant_seed` seeds the robot's noise, but the image has no sensor route",
            "steps.toml:7:1",
            "steps.toml:31:8",
            "unknown command `goal_cmd` (the image has `tonic`)",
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
    let (open_file, delta_file) = (
        "examples/tutorial/02_open_loop.snn",
        "examples/tutorial/03_delta.snn",
    );
    // On the experiment's chip 6 both files reach all four goals; open loop the command does
    // not move during the hold (28 -> 30), with the delta array's correction it is driven up
    // (28 -> 42).
    let open = run(open_file, exp, None, 6, dir.path()).summary;
    let closed = run(delta_file, exp, None, 6, dir.path());
    for s in [&open, &closed.summary] {
        assert_eq!(
            reached(s),
            [true; 4],
            "the tutorial shows every step reached on chip 6: {}",
            s["steps"]
        );
    }
    assert!(hold_rise(&open) <= 3, "open loop: {}", open["hold"]);
    assert!(
        hold_rise(&closed.summary) >= 8,
        "feedback: {}",
        closed.summary["hold"]
    );
    // The `rates` reading of the delta run: converged at goal 2 (gyro bin 2) delta[2,2] fires,
    // held back (bin 0) delta[0,2], and dplus reports no error, then two bins.
    let spikes = closed.out.join("spikes.csv");
    assert_eq!(busiest(&spikes, "delta", 13.0, 16.0), "2,2");
    assert_eq!(busiest(&spikes, "delta", 17.0, 20.0), "0,2");
    assert_eq!(busiest(&spikes, "dplus", 13.0, 16.0), "0");
    assert_eq!(busiest(&spikes, "dplus", 17.0, 20.0), "2");

    // On chip 3 each file misses one goal (open loop 3 -> 2, the delta file 1 -> 3: both too
    // fast), and the hold still shows the difference (35 -> 36 against 33 -> 40).
    let open3 = run(open_file, exp, Some("3"), 3, dir.path()).summary;
    let closed3 = run(delta_file, exp, Some("3"), 3, dir.path());
    assert_eq!(
        reached(&open3),
        [true, true, false, true],
        "chip 3, open loop: update docs/tutorial.md step 6 if this changed: {}",
        open3["steps"]
    );
    assert_eq!(
        reached(&closed3.summary),
        [true, false, true, true],
        "chip 3, delta: update docs/tutorial.md step 6 if this changed: {}",
        closed3.summary["steps"]
    );
    assert!(
        hold_rise(&open3) <= 3,
        "chip 3, open loop: {}",
        open3["hold"]
    );
    assert!(
        hold_rise(&closed3.summary) >= 5,
        "chip 3, feedback: {}",
        closed3.summary["hold"]
    );
    // These files set only weight currents, so the profile under the chip's default biases
    // gives the same placement: `snn diff` of the two images says "images are identical".
    let default3 = run_with(delta_file, exp, Some("3"), 3, dir.path(), "default");
    let (code, out, err) = snn(&[
        "diff",
        common::s(&closed3.out.join("image.rolls")),
        common::s(&default3.out.join("image.rolls")),
    ]);
    assert_eq!(
        (code, out.as_str()),
        (0, "images are identical\n"),
        "--profile-biases default on chip 3: update docs/tutorial.md step 6 if this changed: {err}"
    );
    assert_eq!(reached(&default3.summary), reached(&closed3.summary));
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
    // The outcomes the tutorial prints: on chip 3 (the experiment's) both learned commands reach
    // their goal; on chip 2 both run a little fast and neither is reached.
    let both = vec![probe("learned_1", true), probe("learned_3", true)];
    let chip3 = run(file, exp, None, 3, dir.path());
    assert_eq!(
        probes(&chip3.summary),
        both,
        "chip 3: update docs/tutorial.md step 6 if this changed"
    );
    let (spikes3, trace3) = (chip3.out.join("spikes.csv"), chip3.out.join("trace.csv"));
    // Why on chip 3 (the `rates` checks of step 6): at goal 1 (0.5-10 s) dplus[1..] -> mr
    // corrects the error of one bin, the loop converges (dplus[0] the busiest error neuron), the
    // gate opens and learn[1] fires, while the robot runs in or above bin 1.
    assert_eq!(busiest(&spikes3, "dplus", 0.5, 10.0), "0");
    assert_eq!(busiest(&spikes3, "learn", 0.5, 10.0), "1");
    let gyro = mean_gyro(&trace3, 0.5, 10.0);
    assert!(
        gyro >= 400.0,
        "chip 3 at goal 1 should run in bin 1 or above while learning: {gyro:.0}"
    );
    // ... so in the goal-1 probe learn[1] drives mr[0] and mr[1] only, and the gyro is in bin 1.
    assert_eq!(busiest(&spikes3, "learn", 23.5, 30.0), "1");
    let mr = spike_counts(&spikes3, "mr", 23.5, 30.0);
    assert_eq!(
        mr.keys().map(String::as_str).collect::<Vec<_>>(),
        ["0", "1"],
        "chip 3, goal-1 probe: {mr:?}"
    );
    let gyro = mean_gyro(&trace3, 23.5, 30.0);
    assert!(
        (400.0..800.0).contains(&gyro),
        "chip 3, goal-1 probe: {gyro:.0}"
    );
    // The learned goal-3 command: mr[0..=3] fire (mr[4] does not) and the gyro is in bin 3.
    let mr = spike_counts(&spikes3, "mr", 33.5, 40.0);
    assert_eq!(
        mr.keys().map(String::as_str).collect::<Vec<_>>(),
        ["0", "1", "2", "3"],
        "chip 3, goal-3 probe: {mr:?}"
    );
    let gyro = mean_gyro(&trace3, 33.5, 40.0);
    assert!(
        (1200.0..1600.0).contains(&gyro),
        "chip 3, goal-3 probe: {gyro:.0}"
    );

    // On chip 2 the loop converges at goal 1 while learning (dplus[0] fires, so does learn[1]),
    // but both learned commands are too strong: the gyro at the top of bin 1 (793) and above
    // bin 3 (1671).
    let chip2 = run(file, exp, Some("2"), 2, dir.path());
    assert_eq!(
        probes(&chip2.summary),
        vec![probe("learned_1", false), probe("learned_3", false)],
        "chip 2: update docs/tutorial.md step 6 if this changed"
    );
    let (spikes2, trace2) = (chip2.out.join("spikes.csv"), chip2.out.join("trace.csv"));
    assert_eq!(busiest(&spikes2, "dplus", 0.5, 10.0), "0");
    assert_eq!(busiest(&spikes2, "learn", 0.5, 10.0), "1");
    let gyro = mean_gyro(&trace2, 23.5, 30.0);
    assert!(
        (700.0..800.0).contains(&gyro),
        "chip 2, goal-1 probe: {gyro:.0}"
    );
    let gyro = mean_gyro(&trace2, 33.5, 40.0);
    assert!(gyro >= 1600.0, "chip 2, goal-3 probe: {gyro:.0}");
    // Step 5's profile, under the file's biases: the one `snn run` made above.
    let profile = dir.path().join("chip3.toml");
    let (code, out, err) = snn(&[
        "profile",
        "--chip",
        "3",
        "--biases",
        file,
        "-o",
        common::s(&profile),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.starts_with("chip 3 (rolls-0003): 256 neurons at 200 Hz for 2 s: mean ")
            && out.contains(&format!("; biases of {file}\n")),
        "{out}"
    );
    let text = |p: &Path| std::fs::read_to_string(p).expect("profile TOML");
    assert_eq!(
        text(&profile),
        text(&chip3.out.join("profile.toml")),
        "step 6: the image of step 5 is what `snn run` of the source uses"
    );
    // The file sets only weight currents, so without `--biases` the rates are the same (only
    // the bias hash differs): what step 5 says.
    let default_profile = dir.path().join("chip3-default.toml");
    let (code, _, err) = snn(&["profile", "--chip", "3", "-o", common::s(&default_profile)]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        rates(&text(&profile)),
        rates(&text(&default_profile)),
        "step 5 says the profile under 04_learn.snn's biases has the default rates"
    );
    // ... and `snn compile` with that profile notes on stderr that it was measured under other
    // biases (step 5 says so).
    let (code, _, err) = snn(&[
        "compile",
        file,
        "--profile",
        common::s(&default_profile),
        "-o",
        common::s(&dir.path().join("learn-default-profile.rolls")),
    ]);
    assert_eq!(code, 0, "{err}");
    assert_contains_all(
        &err,
        &[
            "note: ",
            "was measured under other biases than",
            "snn profile --chip 3 --biases examples/tutorial/04_learn.snn",
        ],
    );
    // Step 5's naive image for chip 3, run on chip 3: it reaches both probes too.
    let naive = dir.path().join("learn-naive.rolls");
    let (code, _, err) = snn(&[
        "compile",
        file,
        "--profile",
        common::s(&profile),
        "--placement",
        "naive",
        "-o",
        common::s(&naive),
    ]);
    assert_eq!(code, 0, "{err}");
    let naive3 = run(common::s(&naive), exp, None, 3, dir.path());
    assert_eq!(
        probes(&naive3.summary),
        both,
        "the naive image on chip 3: update docs/tutorial.md step 6 if this changed"
    );
    // Its faster feedforward runs the robot further above bin 1 while learning (817 against
    // 750 on average), yet the loop still passes through convergence, so learn[1] fires.
    let naive_spikes = naive3.out.join("spikes.csv");
    assert_eq!(busiest(&naive_spikes, "learn", 0.5, 10.0), "1");
    assert_eq!(busiest(&naive_spikes, "want", 0.5, 10.0), "1");
    let (naive_want, want) = (
        spike_counts(&naive_spikes, "want", 0.5, 10.0)["1"],
        spike_counts(&spikes3, "want", 0.5, 10.0)["1"],
    );
    assert!(
        naive_want > want,
        "the naive image's want[1] should fire faster at goal 1: {naive_want} against {want}"
    );
}

/// The `(id, rate_hz)` entries of a profile TOML, in file order (the lines
/// `  { id = 0, rate_hz = 116.0 },` of `docs/placement.md`'s format).
fn rates(profile: &str) -> Vec<(u32, f64)> {
    let v: Vec<(u32, f64)> = profile
        .lines()
        .filter_map(|l| {
            let l = l.trim().strip_prefix("{ id = ")?;
            let (id, rest) = l.split_once(", rate_hz = ")?;
            let rate = rest.trim_end_matches(['}', ',', ' ']);
            Some((id.parse().ok()?, rate.parse().ok()?))
        })
        .collect();
    assert_eq!(v.len(), 256, "a profile of the whole chip:\n{profile}");
    v
}

/// Population standard deviation, in `b`'s rates, of the `k` neurons whose rates in `a` are
/// nearest `a`'s median: how alike the neurons a profile `a` calls typical are at the
/// operating point `b` was measured at.
fn spread_of_typical(a: &[(u32, f64)], b: &[(u32, f64)], k: usize) -> f64 {
    let mut sorted: Vec<f64> = a.iter().map(|&(_, r)| r).collect();
    sorted.sort_by(f64::total_cmp);
    let median = (sorted[(sorted.len() - 1) / 2] + sorted[sorted.len() / 2]) / 2.0;
    let mut by_distance: Vec<(f64, u32)> =
        a.iter().map(|&(id, r)| ((r - median).abs(), id)).collect();
    by_distance.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
    let picked: Vec<f64> = by_distance[..k]
        .iter()
        .map(|&(_, id)| b.iter().find(|&&(j, _)| j == id).expect("same neurons").1)
        .collect();
    let mean = picked.iter().sum::<f64>() / k as f64;
    (picked.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / k as f64).sqrt()
}

#[test]
fn step_7_the_controllers_biases_make_chip_1_a_different_chip() {
    let dir = tempfile::tempdir().expect("tempdir");
    let profile = |name: &str, biases: Option<&str>| {
        let path = dir.path().join(name);
        let mut args = vec!["profile", "--chip", "1", "-o", common::s(&path)];
        args.extend(biases.map(|b| ["--biases", b]).into_iter().flatten());
        let (code, out, err) = snn(&args);
        assert_eq!(code, 0, "{err}");
        let text = std::fs::read_to_string(&path).expect("profile TOML");
        let line = out.lines().next().unwrap_or_default().to_string();
        (line, rates(&text))
    };
    let (default_line, default) = profile("chip1-default.toml", None);
    let (program_line, program) = profile("chip1.toml", Some("examples/controller.snn"));
    // The two lines step 7 shows (means 94.52 and 60.09 Hz, stds 12.17 and 5.34 Hz).
    let mean_std = |line: &str| -> (f64, f64) {
        let num = |key: &str| -> f64 {
            let rest = line.split(key).nth(1).expect("key in the line");
            rest.split(' ')
                .next()
                .expect("number")
                .parse()
                .expect("a number")
        };
        (num("mean "), num("std "))
    };
    let (dm, ds) = mean_std(&default_line);
    let (pm, ps) = mean_std(&program_line);
    assert!(
        (90.0..100.0).contains(&dm) && (10.0..14.0).contains(&ds),
        "{default_line}"
    );
    assert!(
        (55.0..65.0).contains(&pm) && (4.0..7.0).contains(&ps),
        "{program_line}"
    );
    assert!(
        program_line.ends_with("; biases of examples/controller.snn"),
        "{program_line}"
    );
    // The typical neurons of each profile, judged at the controller's operating point: the
    // tutorial shows 1.82 Hz for the default profile's 25 and 0.43 Hz for the profile's own.
    let from_default = spread_of_typical(&default, &program, 25);
    let from_program = spread_of_typical(&program, &program, 25);
    assert!(
        from_program < 0.6 && from_default > 1.2 && from_default > 2.0 * from_program,
        "step 7: 25 typical neurons of the default profile spread {from_default:.2} Hz under the \
         controller's biases, those of the profile under them {from_program:.2} Hz"
    );
}
