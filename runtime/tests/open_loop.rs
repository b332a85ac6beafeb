//! Open-loop runs (an image without sensor routes): no plant, the schedule drives the
//! commands. The streamed files equal the in-memory reference, the same seed gives the same
//! files, spike counts follow the commands, and a motor tap's output is recorded.

mod common;

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use snn_rolls::ChipImage;
use snn_runtime::FigureSpec;
use snn_runtime::session::{self, SessionError};
use snn_runtime::{Experiment, ImageDescription, Progress, write_outputs};

/// A tonic population and one driven by a switch command (the command-line tests' fixture).
const NET: &str = include_str!("../../tests/fixtures/open_loop/tonic_switch.snn");
const EXP: &str = include_str!("../../tests/fixtures/open_loop/tonic_switch.toml");

fn image(src: &str) -> ChipImage {
    common::ideal_image(src)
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

mod generated {
    use proptest::prelude::*;
    use snn_runtime::{
        Action, Experiment, ImageDescription, OPEN_LOOP_TICK_US, PopulationDesc, Runner,
    };
    use snn_runtime::{CommandBinding, RateChip, stimulus_address};

    /// An open-loop image: `a` (three values, one neuron each) and the switch `s`.
    fn image() -> ImageDescription {
        let cmd = |name: &str, values: Vec<Vec<u32>>| CommandBinding {
            name: name.into(),
            values,
            rate_hz: 400.0,
            initial: None,
        };
        ImageDescription {
            populations: vec![
                PopulationDesc {
                    name: "x".into(),
                    neurons: vec![0, 1, 2],
                },
                PopulationDesc {
                    name: "y".into(),
                    neurons: vec![3],
                },
            ],
            sensors: vec![],
            commands: vec![
                cmd(
                    "a",
                    (0..3).map(|n| vec![stimulus_address(515, n)]).collect(),
                ),
                cmd("s", vec![vec![stimulus_address(515, 3)]]),
            ],
            motors: vec![],
        }
    }

    /// An experiment file: `duration_us`, the robot keys chosen by `robot`, and one event per
    /// `(fraction of the run, kind, value)`, in time order.
    fn file(duration_us: u64, robot: [bool; 4], events: &[(u16, u8, u8)]) -> String {
        let mut s = format!("duration = \"{duration_us} us\"\nchip_seed = 2\n");
        let keys = [
            "plant_seed = 5\n",
            "goal = \"a\"\n",
            "[metrics]\nsmoothing = \"50 ms\"\n",
            "[plant]\ntau_m = \"120 ms\"\n",
        ];
        // Top-level keys before any table.
        for (k, key) in keys.iter().enumerate() {
            if robot[k] && k < 2 {
                s.push_str(key);
            }
        }
        for (k, key) in keys.iter().enumerate() {
            if robot[k] && k >= 2 {
                s.push_str(key);
            }
        }
        let mut ats: Vec<u64> = events
            .iter()
            .map(|e| u64::from(e.0) * (duration_us - 1) / u64::from(u16::MAX))
            .collect();
        ats.sort_unstable();
        let mut hold_end = 0;
        for (i, (&at, &(_, kind, value))) in ats.iter().zip(events).enumerate() {
            let rest = duration_us - at;
            let action = match kind % 6 {
                0 => format!("set = \"a\"\nvalue = {}", value % 3),
                1 => "off = \"a\"".to_string(),
                2 => format!("switch = \"s\"\non = {}", value % 2 == 0),
                3 => format!("learning = {}", value % 2 == 0),
                4 => format!("probe = \"p{i}\"\nlength = \"{} us\"", rest.div_ceil(2)),
                // Holds that would overlap are parse errors of their own: skip those.
                _ if at < hold_end => "off = \"s\"".to_string(),
                _ => {
                    hold_end = at + rest.div_ceil(2);
                    format!("hold = \"{} us\"", rest.div_ceil(2))
                }
            };
            s.push_str(&format!("[[event]]\nat = \"{at} us\"\n{action}\n"));
        }
        s
    }

    proptest! {
        #![proptest_config(ProptestConfig {
            cases: 128,
            failure_persistence: None,
            rng_seed: proptest::test_runner::RngSeed::Fixed(18),
            ..ProptestConfig::default()
        })]

        /// Robot keys and holds are each one located error; anything else runs, every tick's
        /// row holds the commands the events set by then, and only driven neurons fire.
        #[test]
        fn open_loop_files_are_refused_for_robot_keys_or_run_as_written(
            duration_us in 1_000u64..400_000,
            robot in proptest::array::uniform4(proptest::bool::weighted(0.2)),
            events in proptest::collection::vec((any::<u16>(), any::<u8>(), any::<u8>()), 0..8),
        ) {
            let text = file(duration_us, robot, &events);
            let exp = Experiment::parse(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
            let holds = exp
                .events
                .iter()
                .filter(|e| matches!(e.action, Action::Hold { .. }))
                .count();
            let expected = robot.iter().filter(|&&r| r).count() + holds;
            let img = image();
            match exp.check(&img) {
                Err(errs) => {
                    prop_assert_eq!(errs.0.len(), expected, "{}\n{}", errs, text);
                    for e in &errs.0 {
                        prop_assert!(e.message.contains("so the run is open loop"), "{}", e.message);
                        prop_assert!(e.span.end <= text.len());
                    }
                }
                Ok(()) => {
                    prop_assert_eq!(expected, 0, "{}", text);
                    let out = Runner::new(&exp, &img)
                        .run_open_loop(&mut RateChip::new(0.5, 0.5))
                        .unwrap();
                    let open = out.trace.open.as_ref().unwrap();
                    prop_assert_eq!(
                        open.rows.len() as u64,
                        duration_us.div_ceil(OPEN_LOOP_TICK_US)
                    );
                    let mut state = [None, None];
                    let mut next = 0;
                    for r in &open.rows {
                        for e in exp.due(&mut next, r.t_us) {
                            match &e.action {
                                Action::Set { value, .. } => state[0] = Some(*value),
                                Action::Off { command } => {
                                    state[usize::from(command == "s")] = None
                                }
                                Action::Switch { on, .. } => state[1] = on.then_some(0),
                                _ => {}
                            }
                        }
                        prop_assert_eq!(&r.commands[..], &state[..], "{}", text);
                    }
                    prop_assert!(out.trace.spikes.iter().all(|&(t, n)| n < 4 && t <= duration_us));
                    let s = out.summary(&exp, img.neurons_used());
                    let counts = s.open_loop.unwrap();
                    let total: u64 = counts.populations.iter().map(|p| p.spikes).sum();
                    prop_assert_eq!(total, out.trace.spikes.len() as u64);
                }
            }
        }
    }
}
