//! The streamed outputs of a run (`session::run_experiment_to`: CSVs written as the run goes,
//! metrics computed incrementally, figures from bounded data) are the files the in-memory
//! reference writes from the whole trace (`Runner::run` + `write_outputs`), byte for byte,
//! for the shipped experiments (cut short) and for a compressed schedule with every kind of
//! event; an interrupted run writes complete files marked interrupted; and the incremental
//! metrics equal `summarize` on arbitrary traces.

mod common;

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use proptest::prelude::*;
use snn_rolls::ChipImage;
use snn_runtime::FigureSpec;
use snn_runtime::Time;
use snn_runtime::session;
use snn_runtime::{Experiment, ImageDescription, write_outputs};
use snn_runtime::{MetricsConfig, MetricsStream, Summary, summarize};
use snn_runtime::{PopulationMap, ProbeWindow, Trace, TraceRow};

fn controller() -> ChipImage {
    common::ideal_image(include_str!("../../examples/controller.snn"))
}

fn out_dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("streamed_outputs")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// `summary.json` without its wall-clock fields.
fn without_wall(json: &str) -> String {
    json.lines()
        .filter(|l| !l.contains("\"wall_s\"") && !l.contains("\"real_time_factor\""))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Runs `exp` both ways (stopping after `stop_us` simulated, if given) and compares every file.
fn same_files(name: &str, img: &ChipImage, exp: &Experiment, stop_us: Option<u64>) -> Summary {
    let desc = ImageDescription::from_chip_image(img).unwrap();
    let spec = FigureSpec::paper(name);
    let stop = |p: &snn_runtime::Progress| {
        if stop_us.is_some_and(|s| p.t_us >= s) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    };
    // The reference: the whole trace in memory, then the files from it.
    let reference = out_dir(&format!("{name}-reference"));
    let out = session::run_experiment(img, 1, exp, stop).unwrap();
    let ref_summary = write_outputs(&reference, &out, exp, &desc, &spec).unwrap();
    let shaped = PopulationMap::with_shapes(
        img.meta
            .populations
            .iter()
            .map(|p| (p.name.as_str(), p.phys.as_slice(), Some(p.shape))),
    );
    std::fs::write(reference.join("spikes.csv"), out.trace.spikes_csv(&shaped)).unwrap();
    // Streamed.
    let streamed = out_dir(&format!("{name}-streamed"));
    let summary = session::run_experiment_to(&streamed, img, 1, exp, &spec, stop).unwrap();
    for f in [
        "trace.csv",
        "spikes.csv",
        "weights.csv",
        "figure.png",
        "figure.svg",
        "settling.png",
        "settling.svg",
    ] {
        let (a, b) = (
            std::fs::read(reference.join(f)).unwrap(),
            std::fs::read(streamed.join(f)).unwrap(),
        );
        assert!(
            a == b,
            "{name}: {f} differs ({} vs {} bytes)",
            a.len(),
            b.len()
        );
    }
    let read = |d: &Path| std::fs::read_to_string(d.join("summary.json")).unwrap();
    assert_eq!(
        without_wall(&read(&reference)),
        without_wall(&read(&streamed)),
        "{name}"
    );
    assert_eq!(summary.steps, ref_summary.steps);
    assert_eq!(
        summary.interrupted,
        stop_us.is_some_and(|s| s < exp.duration.us())
    );
    summary
}

/// Each shipped experiment's first seconds.
#[test]
fn shipped_experiments_stream_the_reference_files() {
    let img = controller();
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/experiments");
    for (file, secs) in [
        ("sweep.toml", 12),
        ("stop_and_go.toml", 20),
        ("learning.toml", 14),
    ] {
        let src = std::fs::read_to_string(dir.join(file)).unwrap();
        let mut exp = Experiment::parse(&src).unwrap();
        exp.duration = Time::from_ms(secs * 1000);
        same_files(file, &img, &exp, None);
    }
}

/// Goal steps, a goal switched off, learning on and off, a hold and two probes, at times off
/// the 5 ms tick.
const MIXED: &str = r#"
duration = "9 s"
plant_seed = 5
goal = "goal_cmd"
[metrics]
settle_hold = "300 ms"
[[event]]
at = "0 s"
set = "goal_cmd"
value = 1
[[event]]
at = "502 ms"
learning = true
[[event]]
at = "1.5 s"
set = "goal_cmd"
value = 2
[[event]]
at = "3003 ms"
hold = "1 s"
[[event]]
at = "4.5 s"
off = "goal_cmd"
[[event]]
at = "4.5 s"
probe = "p1"
length = "1.5 s"
[[event]]
at = "4.8 s"
set = "goal_cmd"
value = 0
[[event]]
at = "5.5 s"
learning = false
[[event]]
at = "6 s"
set = "goal_cmd"
value = 3
[[event]]
at = "7.2 s"
probe = "p2"
length = "1.8 s"
[[event]]
at = "7.7 s"
set = "goal_cmd"
value = 1
"#;

#[test]
fn every_kind_of_event_streams_the_reference_files() {
    let img = controller();
    let exp = Experiment::parse(MIXED).unwrap();
    let s = same_files("mixed", &img, &exp, None);
    assert_eq!((s.holds.len(), s.probes.len()), (1, 2));
    assert!(s.steps.len() >= 3);
}

#[test]
fn an_interrupted_run_writes_what_it_simulated() {
    let img = controller();
    let exp = Experiment::parse(MIXED).unwrap();
    let s = same_files("interrupted", &img, &exp, Some(5_000_000));
    assert!(s.interrupted);
    assert_eq!(s.duration_s, 5.0);
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("streamed_outputs/interrupted-streamed");
    let json = std::fs::read_to_string(d.join("summary.json")).unwrap();
    assert!(json.contains("\"interrupted\": true"));
    let trace = std::fs::read_to_string(d.join("trace.csv")).unwrap();
    assert_eq!(
        trace.lines().last().unwrap().split(',').next(),
        Some("5.000")
    );
    // Nothing is left half-written.
    for e in std::fs::read_dir(&d).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.starts_with('.'), "leftover {name}");
    }
}

/// A synthetic trace: rows every `dt` µs with a gyro walk, goal changes, holds and probes.
fn synthetic(
    dt: u64,
    gyro: &[i32],
    goals: &[(usize, Option<usize>)],
    holds: &[(u64, u64)],
    probes: &[(u64, u64)],
) -> Trace {
    let mut goal = None;
    let mut gi = 0;
    let rows: Vec<TraceRow> = gyro
        .iter()
        .enumerate()
        .map(|(i, &g)| {
            while gi < goals.len() && goals[gi].0 <= i {
                goal = goals[gi].1;
                gi += 1;
            }
            TraceRow {
                t_us: (i as u64 + 1) * dt,
                gyro: g,
                bin: 0,
                goal,
                command: g / 7,
                perturbation: 0.0,
            }
        })
        .collect();
    let end = rows.last().map_or(0, |r| r.t_us) + dt / 2;
    let mut holds: Vec<(u64, u64)> = holds.iter().map(|&(a, l)| (a, a + l)).collect();
    holds.sort();
    let mut probes: Vec<ProbeWindow> = probes
        .iter()
        .enumerate()
        .map(|(i, &(a, l))| ProbeWindow {
            name: format!("p{i}"),
            start_us: a,
            length_us: l,
        })
        .collect();
    probes.sort_by_key(|p| p.start_us);
    Trace {
        duration_us: end,
        rows,
        spikes: vec![(10, 1); 3],
        motor: Vec::new(),
        holds,
        probes,
        learning: Vec::new(),
        bins: vec![
            (-1e9, 400.0),
            (400.0, 800.0),
            (800.0, 1200.0),
            (1200.0, 1e9),
        ],
        open: None,
    }
}

fn streamed(trace: &Trace, cfg: &MetricsConfig, interrupted: bool) -> Summary {
    let mut m = MetricsStream::new(cfg, &[]);
    trace.replay(&mut m).unwrap();
    m.finish(7, 1.5, interrupted)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]

    /// The incremental metrics are `summarize`'s, field for field (the same floats).
    #[test]
    fn incremental_metrics_equal_summarize(
        dt in prop::sample::select(vec![1_000u64, 5_000, 7_000, 40_000, 150_000]),
        walk in prop::collection::vec(-300i32..300, 20..600),
        goals in prop::collection::vec((0usize..600, prop::option::weighted(0.85, 0usize..4)), 0..8),
        holds in prop::collection::vec((0u64..600, 1u64..150, any::<bool>()), 0..3),
        probes in prop::collection::vec((0u64..600, 1u64..250, any::<bool>()), 0..3),
        smoothing in prop::sample::select(vec![1u64, 20, 100, 250]),
        settle in prop::sample::select(vec![0u64, 100, 300, 1000]),
        interrupted in any::<bool>(),
    ) {
        let mut goals = goals;
        // Some holds end on the sample where the goal changes.
        for (k, h) in holds.iter().enumerate() {
            if !h.2 && k % 2 == 0 {
                goals.push(((h.0 + h.1) as usize - 1, Some(k % 4)));
            }
        }
        goals.sort_by_key(|g| g.0);
        let mut g = 900i32;
        let gyro: Vec<i32> = walk.iter().map(|d| { g = (g + d).clamp(-500, 2000); g }).collect();
        // Event times on a sample, or between two; lengths in whole samples.
        let at = |&(i, l, off): &(u64, u64, bool)| (i * dt + if off { dt / 3 } else { 0 }, l * dt);
        let holds: Vec<(u64, u64)> = holds.iter().map(at).collect();
        let probes: Vec<(u64, u64)> = probes.iter().map(at).collect();
        let trace = synthetic(dt, &gyro, &goals, &holds, &probes);
        let cfg = MetricsConfig {
            settle_hold: Time::from_ms(settle),
            smoothing: Time::from_ms(smoothing),
        };
        let reference = summarize(&trace, &cfg, 7, 1.5, interrupted);
        prop_assert_eq!(streamed(&trace, &cfg, interrupted), reference);
    }
}
