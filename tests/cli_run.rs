//! End-to-end tests of `snn profile`, `snn run` and `snn demo`: files written, determinism,
//! and bad input rejected with a located error, exit 1 and no output files.

mod common;

use common::{NET, names, run, s, snn, two_goal_examples, two_goal_experiment, write_file};

use std::path::Path;
use std::sync::LazyLock;

/// Goal 0, then goal 1 (the experiment's text, as written to a file).
static EXP: LazyLock<String> = LazyLock::new(|| two_goal_experiment(8, 4));

const OUTPUTS: [&str; 8] = [
    "figure.png",
    "figure.svg",
    "settling.png",
    "settling.svg",
    "spikes.csv",
    "summary.json",
    "trace.csv",
    "weights.csv",
];

#[test]
fn profile_writes_a_profile_the_compiler_reads() {
    let dir = tempfile::tempdir().expect("tempdir");
    // Into folders that do not exist yet: they are created.
    let path = dir.path().join("profiles/chips/chip2.toml");
    let (code, out, err) = snn(&["profile", "--chip", "2", "-o", s(&path)]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.starts_with("chip 2 (rolls-0002): 256 neurons at 200 Hz for 2 s: mean "),
        "{out}"
    );
    assert!(
        out.ends_with(&format!("\nwrote {}\n", path.display())),
        "{out}"
    );
    let text = std::fs::read_to_string(&path).expect("profile written");
    let p = snn_compiler::MismatchProfile::from_toml(&text).expect("parses");
    assert_eq!(p.chip, "rolls-0002");
    assert_eq!(p.neurons.len(), 256);
    // The JSON summary agrees with the file: mean and std over the usable neurons.
    let (code, json, _) = snn(&["profile", "--chip", "2", "--json"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&json).expect("JSON");
    let rates: Vec<f64> = p
        .neurons
        .iter()
        .filter(|n| n.usable())
        .map(|n| n.rate_hz)
        .collect();
    let mean = rates.iter().sum::<f64>() / rates.len() as f64;
    let std = (rates.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / rates.len() as f64).sqrt();
    assert!((v["mean_hz"].as_f64().expect("mean") - mean).abs() < 1e-9);
    assert!((v["std_hz"].as_f64().expect("std") - std).abs() < 1e-9);
    assert_eq!(v["chip"], "rolls-0002");
    assert_eq!(
        v["hot"].as_array().map(Vec::len),
        Some(p.neurons.iter().filter(|n| n.hot).count())
    );
    // The same chip measures the same: the file is byte-identical on a second run.
    let again = dir.path().join("again.toml");
    assert_eq!(snn(&["profile", "--chip", "2", "-o", s(&again)]).0, 0);
    assert_eq!(std::fs::read_to_string(&again).expect("written"), text);
}

#[test]
fn profile_under_a_programs_biases() {
    let dir = tempfile::tempdir().expect("tempdir");
    // A long refractory period changes every neuron's rate.
    let program = NET.replace(
        "tau_mem = 20 ms;",
        "tau_mem = 20 ms;\n    refractory = 8 ms;",
    );
    assert_ne!(program, NET);
    let src = write_file(dir.path().join("two.snn"), &program);
    let default = dir.path().join("default.toml");
    let under = dir.path().join("under.toml");
    assert_eq!(snn(&["profile", "--chip", "2", "-o", s(&default)]).0, 0);
    let (code, out, err) = snn(&[
        "profile",
        "--chip",
        "2",
        "--biases",
        s(&src),
        "-o",
        s(&under),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains(&format!("; biases of {}\n", src.display())),
        "{out}"
    );
    let read = |p: &std::path::Path| {
        let text = std::fs::read_to_string(p).expect("profile written");
        snn_compiler::MismatchProfile::from_toml(&text).expect("parses")
    };
    let (d, u) = (read(&default), read(&under));
    // The same protocol at another operating point: other rates, another bias hash.
    assert_eq!(u.protocol.input_rate_hz, d.protocol.input_rate_hz);
    assert_ne!(u.protocol.bias_hash, d.protocol.bias_hash);
    let max =
        |p: &snn_compiler::MismatchProfile| p.neurons.iter().map(|n| n.rate_hz).fold(0.0, f64::max);
    // At most 1 / 8 ms under the program's refractory period; far faster neurons at the defaults.
    assert!(
        max(&u) < 125.0 && max(&d) > 125.0,
        "{} {}",
        max(&u),
        max(&d)
    );
    // The program's image gives the same profile as its source.
    let img = dir.path().join("two.rolls");
    assert_eq!(snn(&["compile", s(&src), "-o", s(&img)]).0, 0);
    let (code, json, err) = snn(&["profile", "--chip", "2", "--biases", s(&img), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&json).expect("JSON");
    assert_eq!(v["bias_hash"].as_str(), Some(u.protocol.bias_hash.as_str()));
    assert_eq!(v["biases"].as_str(), Some(s(&img)));
    // A program with an error is reported, located, and nothing is written.
    let bad = write_file(
        dir.path().join("bad.snn"),
        "pop a[2];\nconnect a -> b all +1;\n",
    );
    let none = dir.path().join("none.toml");
    let (code, _, err) = snn(&[
        "profile",
        "--chip",
        "2",
        "--biases",
        s(&bad),
        "-o",
        s(&none),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("bad.snn:2:"), "{err}");
    assert!(!none.exists());
}

#[test]
fn run_profiles_under_the_programs_biases_unless_told_otherwise() {
    let dir = tempfile::tempdir().expect("tempdir");
    let src = write_file(dir.path().join("two.snn"), NET);
    let exp = write_file(dir.path().join("steps.toml"), &*EXP);
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let (code, _, err) = run(&src, &exp, &a, &[]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("under the program's biases"), "{err}");
    let (code, _, err) = run(&src, &exp, &b, &["--profile-biases", "default"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("under the default biases"), "{err}");
    let hash = |dir: &std::path::Path| {
        let text = std::fs::read_to_string(dir.join("profile.toml")).expect("profile");
        let p = snn_compiler::MismatchProfile::from_toml(&text).expect("parses");
        p.protocol.bias_hash
    };
    let paper = dir.path().join("paper.toml");
    assert_eq!(snn(&["profile", "--chip", "2", "-o", s(&paper)]).0, 0);
    let paper_text = std::fs::read_to_string(&paper).expect("profile");
    let paper = snn_compiler::MismatchProfile::from_toml(&paper_text).expect("parses");
    assert_eq!(hash(&b), paper.protocol.bias_hash);
    assert_ne!(hash(&a), paper.protocol.bias_hash);
}

#[test]
fn plant_seed_replaces_the_experiments_own() {
    let dir = tempfile::tempdir().expect("tempdir");
    let src = write_file(dir.path().join("two.snn"), NET);
    let exp = write_file(dir.path().join("steps.toml"), &*EXP);
    let trace = |out: &Path, extra: &[&str]| {
        let (code, _, err) = run(&src, &exp, out, extra);
        assert_eq!(code, 0, "{err}");
        std::fs::read_to_string(out.join("trace.csv")).expect("trace")
    };
    let own = trace(&dir.path().join("own"), &[]);
    assert!(EXP.contains("plant_seed = 4"));
    assert_eq!(trace(&dir.path().join("same"), &["--plant-seed", "4"]), own);
    assert_ne!(
        trace(&dir.path().join("other"), &["--plant-seed", "5"]),
        own
    );
}

#[test]
fn run_a_source_then_its_image_gives_the_same_trace() {
    let dir = tempfile::tempdir().expect("tempdir");
    let src = write_file(dir.path().join("two.snn"), NET);
    let exp = write_file(dir.path().join("steps.toml"), &*EXP);
    let out1 = dir.path().join("a");
    let (code, table, err) = run(&src, &exp, &out1, &[]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("profiled chip 2 (rolls-0002)"),
        "the experiment's chip: {err}"
    );
    let mut expected: Vec<String> = OUTPUTS.iter().map(|n| n.to_string()).collect();
    expected.extend(["image.rolls".into(), "profile.toml".into()]);
    expected.sort();
    assert_eq!(names(&out1), expected);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out1.join("summary.json")).expect("summary"))
            .expect("JSON");
    let steps = summary["steps"].as_array().expect("steps");
    assert_eq!(steps.len(), 2);
    assert!(steps.iter().all(|st| st["reached"] == true), "{summary}");
    assert_eq!(summary["neurons_used"], 6);
    // No plastic synapse: an empty weights.csv and zero counts.
    assert_eq!(
        summary["plastic"],
        serde_json::json!({"high": 0, "low": 0, "changed": 0})
    );
    assert_eq!(
        std::fs::read_to_string(out1.join("weights.csv")).expect("weights"),
        "pre,pre_neuron,post,post_neuron,initial,final\n"
    );
    // Goals are numbered by their value everywhere: the experiment file (0 then 1),
    // summary.json, the table below and the settling plot's legend (with the paper's number).
    let goals: Vec<u64> = steps
        .iter()
        .map(|st| st["goal"].as_u64().expect("goal"))
        .collect();
    assert_eq!(goals, [0, 1]);
    let svg = std::fs::read_to_string(out1.join("settling.svg")).expect("settling.svg");
    let mut legend: Vec<&str> = svg.lines().filter(|l| l.starts_with("goal ")).collect();
    legend.sort();
    assert_eq!(
        legend,
        [
            "goal 0 (goal 1 in the paper)",
            "goal 1 (goal 2 in the paper)"
        ]
    );
    // The table: a title line, a header, one line per step with `yes`.
    let lines: Vec<&str> = table.lines().collect();
    assert!(
        lines[0].starts_with("steps on chip 2: 8.0 s simulated in "),
        "{table}"
    );
    assert!(
        lines[2].contains("- -> 0") && lines[2].contains("yes"),
        "{table}"
    );
    assert!(
        lines[3].contains("0 -> 1") && lines[3].contains("yes"),
        "{table}"
    );
    // The written image on the same chip reproduces the run exactly.
    let out2 = dir.path().join("b");
    let image = out1.join("image.rolls");
    let (code, _, err) = run(&image, &exp, &out2, &["--chip", "2"]);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("note:"), "placed for this chip: {err}");
    assert_eq!(names(&out2), OUTPUTS);
    for f in ["trace.csv", "spikes.csv"] {
        let a = std::fs::read(out1.join(f)).expect("read");
        assert!(
            a == std::fs::read(out2.join(f)).expect("read"),
            "{f} differs"
        );
    }
    // On another chip the image runs with a note that it was placed for chip 2.
    let out3 = dir.path().join("c");
    let (code, _, err) = run(&image, &exp, &out3, &["--chip", "3"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("placed for `rolls-0002` and runs on rolls-0003"),
        "{err}"
    );
}

#[test]
fn bad_experiments_are_located_and_write_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let src = write_file(dir.path().join("two.snn"), NET);
    let out = dir.path().join("out");
    let cases = [
        // An unknown key, on its own (E4001).
        (
            EXP.replace("plant_seed = 4", "plant_seed = 4\nspeed = 3"),
            "bad.toml:4:1",
            "E4001",
        ),
        // A time without a unit.
        (EXP.replace("\"4 s\"", "\"4\""), "bad.toml:9:6", "E4001"),
        // A command the image does not have (E4002, after compiling).
        (
            EXP.replace("set = \"goal\"\nvalue = 1", "set = \"speed\"\nvalue = 1"),
            "bad.toml:10:7",
            "E4002",
        ),
        // A value out of range.
        (
            EXP.replace("value = 1", "value = 2"),
            "bad.toml:11:9",
            "E4002",
        ),
    ];
    for (text, place, code_name) in cases {
        let exp = write_file(dir.path().join("bad.toml"), &text);
        let (code, stdout, err) = run(&src, &exp, &out, &[]);
        assert_eq!(code, 1, "{err}");
        assert!(
            err.contains(place) && err.contains(code_name),
            "{place}:\n{err}"
        );
        assert!(stdout.is_empty(), "{stdout}");
        assert!(!out.exists(), "no output for {place}");
    }
    // Unreadable files are exit 2; an input that is neither an image nor UTF-8 text is 1.
    let exp = write_file(dir.path().join("ok.toml"), &*EXP);
    let missing = dir.path().join("missing.toml");
    assert_eq!(run(&src, &missing, &out, &[]).0, 1);
    let junk = write_file(dir.path().join("junk.rolls"), b"ROLLSIMG\x00\x01");
    let (code, _, err) = run(&junk, &exp, &out, &[]);
    assert_eq!(code, 1);
    assert!(err.contains("not a valid ROLLS image"), "{err}");
    assert!(!out.exists());
}

#[test]
fn demo_runs_three_experiments_and_prints_the_paper_next_to_ours() {
    let dir = tempfile::tempdir().expect("tempdir");
    let ex = two_goal_examples(dir.path(), &EXP, 4, "1 s");
    let demo = |out: &Path| snn(&["demo", "--chip", "2", "--examples", s(&ex), "--out", s(out)]);
    let out = dir.path().join("out");
    let (code, table, err) = demo(&out);
    assert_eq!(code, 0, "{err}");
    assert!(table.contains("on chip 2, 3 experiments;"), "{table}");
    let row = |what: &str| {
        table
            .lines()
            .find(|l| l.starts_with(what))
            .unwrap_or_else(|| panic!("no row `{what}`:\n{table}"))
    };
    assert!(row("mismatch").contains("94.7 ± 11.9 Hz"));
    assert!(row("neurons used").ends_with(" 6"));
    assert!(row("sweep: goals reached").ends_with("2 of 2"), "{table}");
    assert!(
        row("learning: learned commands alone reach").contains("1 of 1 goals ("),
        "{table}"
    );
    let mut top = names(&out);
    top.sort();
    assert_eq!(
        top,
        [
            "controller.rolls",
            "learning",
            "manifest.json",
            "profile.toml",
            "stop_and_go",
            "sweep"
        ]
    );
    for n in ["sweep", "stop_and_go", "learning"] {
        assert_eq!(names(&out.join(n)), OUTPUTS, "{n}");
    }
    // Deterministic: a second demo gives the same traces.
    let out2 = dir.path().join("out2");
    assert_eq!(demo(&out2).0, 0);
    for n in ["sweep", "stop_and_go", "learning"] {
        let a = std::fs::read(out.join(n).join("trace.csv")).expect("read");
        assert!(
            a == std::fs::read(out2.join(n).join("trace.csv")).expect("read"),
            "{n}"
        );
    }
}

/// Splits one `spikes.csv` line into its four fields, honouring the quotes of a 2-D index.
fn csv_fields(line: &str) -> Vec<String> {
    let mut fields = vec![String::new()];
    let mut quoted = false;
    for ch in line.chars() {
        match ch {
            '"' => quoted = !quoted,
            ',' if !quoted => fields.push(String::new()),
            c => fields.last_mut().expect("a field").push(c),
        }
    }
    fields
}

#[test]
fn spikes_name_relation_neurons_by_row_and_column() {
    let dir = tempfile::tempdir().expect("tempdir");
    let exp = write_file(
        dir.path().join("two.toml"),
        "duration = \"3 s\"\nchip_seed = 3\nplant_seed = 1\ngoal = \"goal_cmd\"\n\
         [[event]]\nat = \"0 s\"\nlearning = false\n\
         [[event]]\nat = \"0 s\"\nset = \"goal_cmd\"\nvalue = 2\n",
    );
    let out = dir.path().join("out");
    let (code, _, err) = run(Path::new("examples/tutorial/03_delta.snn"), &exp, &out, &[]);
    assert_eq!(code, 0, "{err}");
    let image = snn_rolls::binary::decode(&std::fs::read(out.join("image.rolls")).expect("image"))
        .expect("decodes");
    let delta = image
        .meta
        .populations
        .iter()
        .find(|p| p.name == "delta")
        .expect("delta");
    assert_eq!(delta.shape, snn_rolls::PopShape::D2(5, 5));
    let csv = std::fs::read_to_string(out.join("spikes.csv")).expect("spikes.csv");
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("time_s,neuron,population,index"));
    let (mut in_delta, mut in_1d) = (0, 0);
    for line in lines {
        let f = csv_fields(line);
        assert_eq!(f.len(), 4, "{line}");
        let neuron: u8 = f[1].parse().expect("neuron");
        if f[2] == "delta" {
            // `delta[r,c]` is the neuron at row-major index 5 r + c of the image's map.
            let (r, c) = f[3].split_once(',').expect("row,col");
            let (r, c): (usize, usize) = (r.parse().expect("row"), c.parse().expect("col"));
            assert!(r < 5 && c < 5, "{line}");
            assert_eq!(delta.phys[5 * r + c], neuron, "{line}");
            assert!(
                line.ends_with(&format!(",delta,\"{r},{c}\"")),
                "quoted: {line}"
            );
            in_delta += 1;
        } else if !f[2].is_empty() {
            assert!(f[3].parse::<usize>().is_ok(), "1-D index: {line}");
            in_1d += 1;
        }
    }
    assert!(
        in_delta > 0 && in_1d > 0,
        "{in_delta} delta spikes, {in_1d} others"
    );
}
