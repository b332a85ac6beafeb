//! Open-loop runs (an image without sensor routes): no plant, the schedule drives the
//! commands. The streamed files equal the in-memory reference, the same seed gives the same
//! files, spike counts follow the commands, and a motor tap's output is recorded.

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use snn_compiler::ir::PlaceStrategy;
use snn_compiler::place::PlaceConfig;
use snn_compiler::profile::MismatchProfile;
use snn_rolls::emit::{EmitMeta, emit};
use snn_rolls::image::ChipImage;
use snn_rolls::spec::Rolls;
use snn_runtime::experiment::{Experiment, ImageDescription, Progress, write_outputs};
use snn_runtime::plot::FigureSpec;
use snn_runtime::session::{self, SessionError};

/// A tonic population and one driven by a switch command (the command-line tests' fixture).
const NET: &str = include_str!("../../tests/fixtures/open_loop/tonic_switch.snn");
const EXP: &str = include_str!("../../tests/fixtures/open_loop/tonic_switch.toml");

fn image(src: &str) -> ChipImage {
    let file = snn_lang::parse(src).expect("parses");
    let profile = MismatchProfile::ideal("ideal", 256, 100.0);
    let cfg = PlaceConfig {
        seed: 0,
        strategy: PlaceStrategy::Mismatch,
    };
    let c = snn_compiler::compile(&file, &Rolls::new(), &profile, &cfg).expect("compiles");
    let meta = EmitMeta {
        source: src.to_string(),
        profile_chip_id: profile.chip.clone(),
    };
    emit(&c.network, &c.info, &c.placement, &c.quantized, &meta).expect("emits")
}

fn out_dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("open_loop")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn without_wall(json: &str) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_str(json).unwrap();
    let o = v.as_object_mut().unwrap();
    o.remove("wall_s");
    o.remove("real_time_factor");
    v
}

fn read(d: &Path, f: &str) -> Vec<u8> {
    std::fs::read(d.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"))
}

const FILES: [&str; 4] = ["trace.csv", "spikes.csv", "figure.png", "figure.svg"];

/// Runs `exp` streamed into `dir` and returns the summary's JSON without wall times.
fn streamed(dir: &Path, img: &ChipImage, exp: &Experiment, stop_us: Option<u64>) -> String {
    let stop = |p: &Progress| {
        if stop_us.is_some_and(|s| p.t_us >= s) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    };
    session::run_experiment_to(dir, img, 1, exp, &FigureSpec::paper("open"), stop).unwrap();
    std::fs::read_to_string(dir.join("summary.json")).unwrap()
}

#[test]
fn streamed_open_loop_files_equal_the_reference_and_repeat() {
    let img = image(NET);
    let exp = Experiment::parse(EXP).unwrap();
    let spec = FigureSpec::paper("open");
    for stop_us in [None, Some(1_200_000)] {
        let tag = stop_us.map_or("full".to_string(), |s| s.to_string());
        let reference = out_dir(&format!("{tag}-reference"));
        let out = session::run_experiment(&img, 1, &exp, |p| {
            if stop_us.is_some_and(|s| p.t_us >= s) {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        })
        .unwrap();
        assert!(out.trace.rows.is_empty(), "open loop has no gyro rows");
        let desc = ImageDescription::from_chip_image(&img).unwrap();
        let ref_summary = write_outputs(&reference, &out, &exp, &desc, &spec).unwrap();
        let (a, b) = (out_dir(&format!("{tag}-a")), out_dir(&format!("{tag}-b")));
        let sa = streamed(&a, &img, &exp, stop_us);
        let sb = streamed(&b, &img, &exp, stop_us);
        for f in FILES {
            assert!(
                read(&reference, f) == read(&a, f),
                "{tag}: {f} differs from the reference"
            );
            assert!(
                read(&a, f) == read(&b, f),
                "{tag}: {f} differs between two runs"
            );
        }
        assert!(
            !a.join("settling.png").exists(),
            "no settling plot in open loop"
        );
        let ref_json = std::fs::read_to_string(reference.join("summary.json")).unwrap();
        assert_eq!(without_wall(&ref_json), without_wall(&sa), "{tag}");
        assert_eq!(without_wall(&sa), without_wall(&sb), "{tag}");
        assert_eq!(ref_summary.interrupted, stop_us.is_some(), "{tag}");
        let open = ref_summary.open_loop.expect("an open-loop summary");
        let total: u64 = open.populations.iter().map(|p| p.spikes).sum();
        assert_eq!(total, ref_summary.spikes as u64, "{tag}");
        let duration = if stop_us.is_some() { 1.2 } else { 2.0 };
        assert_eq!(ref_summary.duration_s, duration);
        // The probe window 1.0..1.5 s, cut at the run's end when interrupted.
        let probe = &open.probes[0];
        let length = if stop_us.is_some() { 0.2 } else { 0.5 };
        assert!((probe.length_s - length).abs() < 1e-12, "{probe:?}");
        let driven = &probe.populations[1];
        assert_eq!(driven.name, "driven");
        assert!(
            driven.rate_hz > 50.0,
            "{tag}: the switched-on population fires: {driven:?}"
        );
    }
}

#[test]
fn spike_counts_follow_the_switch_and_a_motor_tap_is_recorded() {
    let src = format!("{NET}\nmotor wheel = count(driven, 100 ms) * 1 clamp 0 .. 100;\n");
    let img = image(&src);
    let exp = Experiment::parse(EXP).unwrap();
    let out = session::run_experiment_quiet(&img, 2, &exp).unwrap();
    let open = out.trace.open.as_ref().expect("open-loop rows");
    assert_eq!(open.columns.commands, ["drive_on", "tonic"]);
    assert_eq!(open.columns.motors, ["wheel"]);
    let header = out.trace.trace_csv().lines().next().unwrap().to_string();
    assert_eq!(header, "time_s,drive_on,tonic,motor.wheel");
    let at = |t_us: u64| open.rows.iter().find(|r| r.t_us == t_us).unwrap();
    assert_eq!(at(400_000).motors, [0], "silent before the switch");
    assert!(
        at(1_000_000).motors[0] > 0,
        "the tap counts the driven spikes"
    );
    assert_eq!(at(1_000_000).commands, [Some(0), Some(0)]);
    assert_eq!(at(1_900_000).commands, [None, Some(0)]);
    assert_eq!(
        at(1_900_000).motors,
        [0],
        "silent again after the switch-off"
    );
    // The motor decoder's first tap goes to the trace's motor updates too.
    assert_eq!(out.trace.motor.len(), 20);
    // The driven population (its neurons) fires only while the switch is on.
    let driven = &img
        .meta
        .populations
        .iter()
        .find(|p| p.name == "driven")
        .unwrap()
        .phys;
    let fired = |a: u64, b: u64| {
        out.trace
            .spikes
            .iter()
            .filter(|(t, n)| *t >= a && *t < b && driven.contains(n))
            .count()
    };
    assert_eq!(fired(0, 500_000), 0);
    assert!(fired(600_000, 1_500_000) > 60);
    assert_eq!(fired(1_600_000, 2_000_000), 0);
}

#[test]
fn a_sensor_without_a_motor_tap_is_refused_before_running() {
    let src = format!("{NET}\nsensor imu: gyro bins(3, 0 .. 2000) -> driven at 100 Hz;\n");
    let img = image(&src);
    let exp = Experiment::parse(EXP).unwrap();
    match session::run_experiment_quiet(&img, 1, &exp) {
        Err(SessionError::Experiment(e)) => {
            let text = e.to_string();
            assert!(
                text.contains("sensor route `imu` but no motor tap"),
                "{text}"
            );
        }
        other => panic!("expected an experiment error, got {other:?}"),
    }
}
