//! Random mutations of the shipped experiment files: `Experiment::parse` and `check` against the
//! compiled controller give an error or an experiment whose every number is in its documented
//! range (`docs/experiments.md` §1, §5), never a panic.

use proptest::prelude::*;
use snn_compiler::{MismatchProfile, PlaceConfig, PlaceStrategy};
use snn_rolls::Rolls;
use snn_rolls::{EmitMeta, emit};
use snn_runtime::{Action, Experiment, ImageDescription};
use snn_runtime::{Plant, Time};

fn repo(rel: &str) -> String {
    format!("{}/../{rel}", env!("CARGO_MANIFEST_DIR"))
}

/// The shipped experiment files: (name, text, controller resolution N it is written for).
fn shipped() -> Vec<(String, String, u32)> {
    let mut files: Vec<_> = std::fs::read_dir(repo("examples/experiments"))
        .expect("examples/experiments")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let text = std::fs::read_to_string(&p).expect("read");
            let name = p.display().to_string();
            // `sweep_n7.toml` is written for the controller at N = 7 (docs/results.md).
            let n = match name.rsplit_once("_n") {
                Some((_, rest)) => rest.trim_end_matches(".toml").parse().unwrap_or(5),
                None => 5,
            };
            (name, text, n)
        })
        .collect()
}

/// `examples/controller.snn` at resolution `n` compiled for an ideal chip: the image the files
/// are written for (only the interface matters here, so the motor line stays as it is).
fn controller(n: u32) -> ImageDescription {
    let src = std::fs::read_to_string(repo("examples/controller.snn"))
        .expect("controller")
        .replace("const N = 5;", &format!("const N = {n};"));
    let file = snn_lang::parse(&src).expect("parses");
    let prof = MismatchProfile::ideal("ideal", 256, 100.0);
    let cfg = PlaceConfig {
        seed: 0,
        strategy: PlaceStrategy::Naive,
    };
    let c = snn_compiler::compile(&file, &Rolls::new(), &prof, &cfg).expect("compiles");
    let meta = EmitMeta {
        source: src.clone(),
        profile_chip_id: prof.chip.clone(),
    };
    let img = emit(&c.network, &c.info, &c.placement, &c.quantized, &meta).expect("emits");
    ImageDescription::from_chip_image(&img).expect("usable interface")
}

/// Values a mutation puts in place of a real one: non-finite, negative, zero, huge, wrong
/// types, empty strings, times at and past the limit, names of the image's commands.
const EXTREMES: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "-1",
    "0",
    "0.0",
    "1e300",
    "-1e300",
    "99999999999999999999999",
    "9223372036854775807",
    "1e9",
    "true",
    "\"\"",
    "[]",
    "{}",
    "\"0 s\"",
    "\"16 s\"",
    "\"-5 s\"",
    "\"1e9 s\"",
    "\"nan s\"",
    "\"1 us\"",
    "\"goal_cmd\"",
    "\"freeze_feedback\"",
    "\"drag\"",
];

/// The `(pair, value)` byte ranges of every `key = value` in `text`, in top-level lines and
/// inline tables (a value ends at `,` or `}` outside quotes, a comment or the line's end).
fn pairs(text: &str) -> Vec<(std::ops::Range<usize>, std::ops::Range<usize>)> {
    let mut out = Vec::new();
    let mut line_start = 0;
    for line in text.split_inclusive('\n') {
        let mut from = 0;
        if line.trim_start().starts_with('#') {
            line_start += line.len();
            continue;
        }
        while let Some(eq) = line[from..].find(" = ").map(|i| i + from) {
            let key_start = line[..eq]
                .rfind(['{', ','])
                .map_or(0, |i| i + 1)
                .max(line[..eq].len() - line[..eq].trim_start().len());
            let v0 = eq + 3;
            let mut quoted = false;
            let mut end = line.len();
            for (i, c) in line[v0..].char_indices() {
                match c {
                    '"' => quoted = !quoted,
                    ',' | '}' | '#' | '\n' if !quoted => {
                        end = v0 + i;
                        break;
                    }
                    _ => {}
                }
            }
            let end_trim = v0 + line[v0..end].trim_end().len();
            out.push((
                line_start + key_start..line_start + end_trim,
                line_start + v0..line_start + end_trim,
            ));
            from = end.max(v0);
        }
        line_start += line.len();
    }
    out
}

/// Every `[plant]` key: the shipped files write only a few, so mutations also add them.
const PLANT_KEYS: &[&str] = &[
    "tau_m",
    "dead_zone",
    "saturation",
    "latency",
    "motor_gain",
    "wheel_radius",
    "track_separation",
    "gyro_scale",
    "gyro_bias",
    "sample_period",
    "noise_add",
    "noise_speed",
    "noise_tau",
    "step",
    "hold.drag",
    "hold.stall_drag",
    "hold.ramp",
];

/// The extreme value number `value` (one choice more than the list: a very long string).
fn extreme(value: usize) -> String {
    EXTREMES
        .get(value % (EXTREMES.len() + 1))
        .map_or_else(|| format!("\"{}\"", "x".repeat(10_000)), |v| v.to_string())
}

/// Applies one mutation chosen by `(op, at, value)`: replace a value, drop a key, add a plant
/// key, or duplicate a line (a table header gives a duplicate table, `[[event]]` an extra event).
fn mutate(text: &str, op: u8, at: usize, value: usize) -> String {
    let ps = pairs(text);
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    // Mostly replacements and added plant keys: a duplicated key line is always refused.
    match op % 8 {
        0..=3 if !ps.is_empty() => {
            let (_, val) = ps[at % ps.len()].clone();
            let mut t = text.to_string();
            t.replace_range(val, &extreme(value));
            t
        }
        4 if !ps.is_empty() => {
            let (pair, _) = ps[at % ps.len()].clone();
            let mut t = text.to_string();
            t.replace_range(pair, "");
            t
        }
        0..=5 => {
            // A dotted key right under `[plant]`, or under a new `[plant]` table at the end.
            let key = PLANT_KEYS[at % PLANT_KEYS.len()];
            let line = format!("{key} = {}\n", extreme(value));
            match text.find("[plant]\n") {
                Some(i) => {
                    let mut t = text.to_string();
                    t.insert_str(i + "[plant]\n".len(), &line);
                    t
                }
                None => format!("{text}\n[plant]\n{line}"),
            }
        }
        _ => {
            let i = at % lines.len().max(1);
            let mut t = lines.clone();
            if let Some(l) = lines.get(i) {
                t.insert(i, l);
            }
            t.concat()
        }
    }
}

/// Every number of an accepted experiment is finite and in its documented range.
fn assert_in_range(e: &Experiment, text: &str) {
    let d = e.duration.us();
    assert!(d > 0 && d < Time::MAX_US, "duration {d} µs\n{text}");
    let p = &e.plant;
    assert!(p.problems().is_empty(), "{:?}\n{text}", p.problems());
    for v in [
        p.dead_zone,
        p.motor_gain,
        p.wheel_radius,
        p.track_separation,
        p.gyro_scale,
        p.gyro_bias,
        p.noise_add,
        p.noise_speed,
        p.hold.drag,
        p.hold.stall_drag,
        p.units_per_step(),
        p.steady_gyro(p.saturation),
        p.noise_std(32767.0),
    ] {
        assert!(v.is_finite(), "{v}\n{text}");
    }
    assert!(p.sample_period.us() <= d, "{text}");
    let mut last = 0;
    for ev in &e.events {
        assert!(ev.at.us() >= last && ev.at.us() < d, "{text}");
        last = ev.at.us();
        if let Action::Hold { length } | Action::Probe { length, .. } = &ev.action {
            assert!(length.us() > 0 && ev.at.us() + length.us() <= d, "{text}");
        }
    }
    // The canonical text reads back to the same experiment.
    let back = Experiment::parse(&e.to_toml()).unwrap_or_else(|err| panic!("{err}\n{text}"));
    assert_eq!((&back.plant, back.duration), (&e.plant, e.duration));
    // The plant runs with it: every reading inside the gyro's 16-bit register.
    let mut plant = Plant::new(p, e.plant_seed).expect("a checked plant");
    plant.command(p.saturation);
    for s in plant.advance(d.min(20_000)) {
        assert!(s.xyz.iter().all(|v| (-32768..=32767).contains(v)), "{text}");
    }
}

#[test]
fn the_shipped_files_fit_the_compiled_controller() {
    for (name, text, n) in shipped() {
        let e = Experiment::parse(&text).unwrap_or_else(|err| panic!("{name}: {err}"));
        e.check(&controller(n))
            .unwrap_or_else(|err| panic!("{name}: {err}"));
        assert_in_range(&e, &text);
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 128,
        rng_seed: proptest::test_runner::RngSeed::Fixed(12),
        ..ProptestConfig::default()
    })]

    #[test]
    fn mutated_experiments_are_refused_or_in_range(
        file in any::<usize>(),
        ops in prop::collection::vec((any::<u8>(), any::<usize>(), any::<usize>()), 1..3),
    ) {
        thread_local! {
            static FIXTURE: Vec<(String, ImageDescription)> = shipped()
                .into_iter()
                .map(|(_, text, n)| (text, controller(n)))
                .collect();
        }
        FIXTURE.with(|files| {
            let (text, desc) = &files[file % files.len()];
            let mut text = text.clone();
            for &(op, at, value) in &ops {
                text = mutate(&text, op, at, value);
            }
            if let Ok(e) = Experiment::parse(&text) {
                assert_in_range(&e, &text);
                if e.check(desc).is_ok() {
                    let goal = desc.command(&e.goal).expect("checked goal command");
                    assert_eq!(goal.values.len(), desc.sensors[0].bins());
                    for ev in &e.events {
                        if let Action::Set { command, value } = &ev.action {
                            assert!(*value < desc.command(command).expect("checked").values.len());
                        }
                    }
                }
            }
        });
    }
}

#[test]
fn the_mutator_finds_every_value() {
    let text = "a = 1\n# x = 2\nb = \"x, y\" # c\n[[event]]\nat = \"1 s\"\n";
    let vals: Vec<&str> = pairs(text).into_iter().map(|(_, v)| &text[v]).collect();
    assert_eq!(vals, ["1", "\"x, y\"", "\"1 s\""]);
    assert_eq!(
        mutate(text, 4, 0, 0),
        "\n# x = 2\nb = \"x, y\" # c\n[[event]]\nat = \"1 s\"\n"
    );
    assert_eq!(
        mutate(text, 6, 3, 0),
        "a = 1\n# x = 2\nb = \"x, y\" # c\n[[event]]\n[[event]]\nat = \"1 s\"\n"
    );
}
