//! Experiment files: the shipped examples, a round trip, and located errors for bad input.

use snn_runtime::Time;
use snn_runtime::{Action, Experiment, ImageDescription, PopulationDesc};
use snn_runtime::{CommandBinding, MotorSpec, SensorBinding, stimulus_address};

/// An image description shaped like the paper's controller (5 goals, a feedback switch).
fn image() -> ImageDescription {
    let pop = |name: &str, first: u8, n: u8| PopulationDesc {
        name: name.into(),
        neurons: (first..first + n).collect(),
    };
    ImageDescription {
        populations: vec![pop("G", 0, 5), pop("F", 5, 5), pop("Mr", 10, 5)],
        sensors: vec![SensorBinding {
            name: "F".into(),
            channel: 2,
            lo: 0.0,
            hi: 2000.0,
            targets: (5..10).map(|n| vec![stimulus_address(515, n)]).collect(),
            rate_hz: 800.0,
        }],
        commands: vec![
            CommandBinding {
                name: "goal_cmd".into(),
                values: (0..5).map(|n| vec![stimulus_address(516, n)]).collect(),
                rate_hz: 800.0,
                initial: None,
            },
            CommandBinding {
                name: "freeze_feedback".into(),
                values: vec![(10..15).map(|n| stimulus_address(517, n)).collect()],
                rate_hz: 800.0,
                initial: None,
            },
        ],
        motors: vec![MotorSpec {
            name: "Mr".into(),
            neurons: (10..15).collect(),
            window: Time::from_ms(100),
            gain: 1.0,
            offset: 0.0,
            min: 0,
            max: 100,
        }],
    }
}

fn example(name: &str) -> String {
    let path = format!(
        "{}/../examples/experiments/{name}",
        env!("CARGO_MANIFEST_DIR")
    );
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn goals(e: &Experiment) -> Vec<(f64, usize)> {
    e.events
        .iter()
        .filter_map(|ev| match &ev.action {
            Action::Set { command, value } if command == "goal_cmd" => Some((ev.at.secs(), *value)),
            _ => None,
        })
        .collect()
}

#[test]
fn the_papers_three_experiments_parse_and_fit_the_controller() {
    let sweep = Experiment::parse(&example("sweep.toml")).unwrap();
    sweep.check(&image()).unwrap();
    let values: Vec<usize> = goals(&sweep).iter().map(|g| g.1).collect();
    assert_eq!(values, [0, 1, 2, 3, 4, 3, 2, 1, 0, 2, 4, 2, 0]);
    assert!(goals(&sweep).windows(2).all(|w| w[1].0 - w[0].0 >= 10.0));

    let sg = Experiment::parse(&example("stop_and_go.toml")).unwrap();
    sg.check(&image()).unwrap();
    assert_eq!(goals(&sg), [(0.0, 1)]);
    assert!(sg.events.iter().any(|e| e.at == Time(16_000_000)
        && e.action
            == Action::Hold {
                length: Time(8_000_000)
            }));

    let learning = Experiment::parse(&example("learning.toml")).unwrap();
    learning.check(&image()).unwrap();
    let probes: Vec<&str> = learning
        .events
        .iter()
        .filter_map(|e| match &e.action {
            Action::Probe { name, .. } => Some(name.as_str()),
            _ => None,
        })
        .collect();
    assert_eq!(
        probes,
        [
            "learned_0",
            "learned_1",
            "learned_2",
            "learned_3",
            "learned_4"
        ]
    );
    assert!(learning.events.iter().any(|e| e.action
        == Action::Switch {
            command: "freeze_feedback".into(),
            on: true
        }));
}

#[test]
fn an_experiment_round_trips_through_toml() {
    for name in ["sweep.toml", "stop_and_go.toml", "learning.toml"] {
        let a = Experiment::parse(&example(name)).unwrap();
        let text = a.to_toml();
        let b = Experiment::parse(&text).unwrap_or_else(|e| panic!("{name}: {e}\n{text}"));
        let strip = |e: &Experiment| {
            e.events
                .iter()
                .map(|x| (x.at, x.action.clone()))
                .collect::<Vec<_>>()
        };
        assert_eq!(strip(&a), strip(&b), "{name}");
        assert_eq!(
            (a.duration, a.chip_seed, a.plant_seed),
            (b.duration, b.chip_seed, b.plant_seed)
        );
        assert_eq!(a.plant, b.plant);
        assert_eq!(a.metrics, b.metrics);
        assert_eq!(b.to_toml(), text, "{name}: stable text");
    }
}

fn errors(src: &str) -> String {
    match Experiment::parse(src) {
        Err(e) => e.to_string(),
        Ok(exp) => match exp.check(&image()) {
            Err(e) => e.to_string(),
            Ok(()) => "ok".into(),
        },
    }
}

#[test]
fn bad_files_give_located_errors() {
    let cases = [
        ("unknown top-level key", "duration = \"10 s\"\nspeed = 3\n"),
        (
            "unknown plant key",
            "duration = \"10 s\"\n[plant]\ntau = \"1 s\"\n",
        ),
        (
            "wrong unit",
            "duration = \"10 s\"\n[[event]]\nat = \"3 hours\"\nlearning = true\n",
        ),
        ("no unit", "duration = \"10\"\n"),
        ("negative number", "duration = -4\n"),
        (
            "out of order",
            "duration = 20\n[[event]]\nat = \"5 s\"\nlearning = true\n[[event]]\nat = \"4500 ms\"\nlearning = false\n",
        ),
        (
            "past the end",
            "duration = 20\n[[event]]\nat = \"20 s\"\nlearning = true\n",
        ),
        (
            "hold past the end",
            "duration = 20\n[[event]]\nat = 15\nhold = \"8 s\"\n",
        ),
        (
            "two actions",
            "duration = 20\n[[event]]\nat = 1\nlearning = true\nhold = \"1 s\"\n",
        ),
        ("no action", "duration = 20\n[[event]]\nat = 1\n"),
        (
            "set without value",
            "duration = 20\n[[event]]\nat = 1\nset = \"goal\"\n",
        ),
        (
            "unknown command",
            "duration = 20\ngoal = \"goal_cmd\"\n[[event]]\nat = 1\nset = \"speed\"\nvalue = 1\n",
        ),
        (
            "value out of range",
            "duration = 20\ngoal = \"goal_cmd\"\n[[event]]\nat = 1\nset = \"goal_cmd\"\nvalue = 5\n",
        ),
        (
            "switch on an indexed command",
            "duration = 20\ngoal = \"goal_cmd\"\n[[event]]\nat = 1\nswitch = \"goal_cmd\"\non = true\n",
        ),
        (
            "bad plant value",
            "duration = 20\n[plant]\ntau_m = \"0 s\"\n",
        ),
    ];
    let mut out = String::new();
    for (what, src) in cases {
        out.push_str(&format!("## {what}\n{}\n\n", errors(src)));
    }
    insta::assert_snapshot!(out);
}

#[test]
fn plant_errors_point_at_the_value() {
    let src = "duration = 20\n[plant]\ndead_zone = 1.0\n[plant.hold]\ndrag = -2.0\n";
    let err = Experiment::parse(src).unwrap_err();
    assert_eq!(
        err.to_string(),
        "5:8: plant.hold.drag: must be in 0..=1e6, got -2"
    );
    let src = "duration = 20\n[plant]\nsaturation = 300\n";
    assert_eq!(
        Experiment::parse(src).unwrap_err().to_string(),
        "3:14: plant.saturation: must be in 1..=100, got 300"
    );
}

fn parse_err(src: &str) -> String {
    match Experiment::parse(src) {
        Ok(_) => "ok".into(),
        Err(e) => e.to_string(),
    }
}

/// TOML's `nan`, `inf` and huge literals are numbers to serde: each plant number must be finite
/// and in its documented range, located at the value.
#[test]
fn non_finite_and_huge_plant_numbers_are_located_errors() {
    let cases = [
        (
            "gyro_bias = nan",
            "3:13: plant.gyro_bias: must be in -32768..=32767, got NaN",
        ),
        (
            "gyro_bias = inf",
            "3:13: plant.gyro_bias: must be in -32768..=32767, got inf",
        ),
        (
            "gyro_bias = -inf",
            "3:13: plant.gyro_bias: must be in -32768..=32767, got -inf",
        ),
        (
            "noise_add = 1e300",
            "3:13: plant.noise_add: must be in 0..=32767, got 1e300",
        ),
        (
            "noise_speed = nan",
            "3:15: plant.noise_speed: must be in 0..=10, got NaN",
        ),
        (
            "motor_gain = 1e300",
            "3:14: plant.motor_gain: must be > 0 and <= 1000, got 1e300",
        ),
        (
            "track_separation = 1e-300",
            "3:20: plant.track_separation: must be in 0.001..=10, got 1e-300",
        ),
        (
            "gyro_scale = inf",
            "3:14: plant.gyro_scale: must be > 0 and <= 1e6, got inf",
        ),
        (
            "dead_zone = 1e300",
            "3:13: plant.dead_zone: must be in 0..=100, got 1e300",
        ),
    ];
    for (line, want) in cases {
        let src = format!("duration = 20\n[plant]\n{line}\n");
        assert_eq!(parse_err(&src), want, "{line}");
    }
    let src = "duration = 20\n[plant.hold]\nstall_drag = inf\n";
    assert_eq!(
        parse_err(src),
        "3:14: plant.hold.stall_drag: must be in 0..=1e6, got inf"
    );
}

/// Every time is below 1e9 s; the message says so instead of "negative or not finite".
#[test]
fn times_name_their_real_limit() {
    let too_long = "is too long: times must be below 1e9 s (about 31.7 years)";
    for (src, want) in [
        (
            "duration = 1e9\n",
            format!("1:12: time 1000000000 s {too_long}"),
        ),
        (
            "duration = 1000000000\n",
            format!("1:12: time 1000000000 s {too_long}"),
        ),
        (
            "duration = \"1e9 s\"\n",
            format!("1:12: `1e9 s` {too_long}"),
        ),
        (
            "duration = nan\n",
            "1:12: time NaN s is not a finite time".into(),
        ),
        (
            "duration = \"-2 s\"\n",
            "1:12: `-2 s` is negative: times are >= 0".into(),
        ),
    ] {
        assert_eq!(parse_err(src), want, "{src}");
    }
    // Just below the limit is a valid time.
    let e = Experiment::parse("duration = 999999999\n").unwrap();
    assert_eq!(e.duration, Time(999_999_999_000_000));
}

/// A run shorter than one gyro period takes no sample: an error, not an empty trace.
#[test]
fn a_sample_period_longer_than_the_run_is_an_error() {
    assert_eq!(
        parse_err("duration = \"5 ms\"\n[plant]\nsample_period = \"10 ms\"\n"),
        "3:17: plant.sample_period (10 ms) is longer than the experiment (5 ms): the run would take no gyro sample"
    );
    // With the default period the error points at the duration.
    assert_eq!(
        parse_err("duration = \"2 ms\"\n"),
        "1:12: plant.sample_period (5 ms) is longer than the experiment (2 ms): the run would take no gyro sample"
    );
    assert!(Experiment::parse("duration = \"5 ms\"\n").is_ok());
}

#[test]
fn overlapping_holds_and_repeated_probe_names_are_errors() {
    let holds = "duration = 30\n[[event]]\nat = 1\nhold = \"8 s\"\n\
                 [[event]]\nat = 5\nhold = \"2 s\"\n[[event]]\nat = 9\nhold = \"1 s\"\n";
    assert_eq!(
        parse_err(holds),
        "7:8: hold at 5 s overlaps the hold from 1 s to 9 s (line 2): holds must not overlap\n    \
         help: write one longer hold, or start this one at or after the other's end"
    );
    let probes = "duration = 30\n[[event]]\nat = 1\nprobe = \"p\"\nlength = 2\n\
                  [[event]]\nat = 5\nprobe = \"p\"\nlength = 2\n[[event]]\nat = 8\nprobe = \"q\"\nlength = 2\n";
    assert_eq!(
        parse_err(probes),
        "8:9: probe `p` is already used at line 2: each probe needs its own name (summary.json reports probes by name)"
    );
}

/// Every independent mistake is reported, in file order, not just the first one serde meets.
#[test]
fn a_file_with_several_mistakes_reports_each() {
    let src = "speed = 3\nduration = \"3 hours\"\n[plant]\ntau = 1\nnoise_add = -1.0\n\
               [[event]]\nat = \"x\"\nlearning = true\n[[event]]\nat = 1\nset = \"g\"\non = true\n";
    let err = parse_err(src);
    let places: Vec<String> = err
        .lines()
        .map(|l| l.split(':').take(2).collect::<Vec<_>>().join(":"))
        .collect();
    assert_eq!(
        places,
        ["1:1", "2:12", "4:1", "5:13", "7:6", "9:1", "12:6"],
        "{err}"
    );
    assert!(err.contains("unknown field `speed`"), "{err}");
    assert!(err.contains("unknown time unit `hours`"), "{err}");
    assert!(err.contains("unknown field `tau`"), "{err}");
    assert!(
        err.contains("plant.noise_add: must be in 0..=32767, got -1"),
        "{err}"
    );
    assert!(err.contains("`x` is not a time"), "{err}");
    assert!(err.contains("`set` needs `value`"), "{err}");
    assert!(err.contains("`on` only applies to `switch`"), "{err}");
    // The bad duration is reported once, not again as missing.
    assert!(!err.contains("missing `duration`"), "{err}");
    // Two semantic mistakes after a clean TOML parse: both.
    let src = "duration = 20\n[plant]\ntau_m = \"0 s\"\n[[event]]\nat = 25\nlearning = true\n";
    assert_eq!(
        parse_err(src),
        "3:9: plant.tau_m: must be > 0, got 0\n5:6: event at 25 s is past the end of the experiment (20 s)"
    );
}

/// A file without `goal` must still name a goal command the image has: the default `goal`.
#[test]
fn a_missing_default_goal_command_is_an_error_with_help() {
    let src = "duration = 20\n[[event]]\nat = 1\nlearning = true\n";
    let exp = Experiment::parse(src).unwrap();
    assert_eq!(
        exp.check(&image()).unwrap_err().to_string(),
        "1:1: no goal command: the file has no `goal` key and the image has no command named `goal` \
         (the image has `goal_cmd`, `freeze_feedback`)\n    \
         help: `goal = \"NAME\"` at the top of the file selects the command whose value is the goal bin"
    );
    let mut img = image();
    img.commands[0].name = "goal".into();
    exp.check(&img).unwrap();
}

#[test]
fn an_image_with_a_sensor_but_no_motor_gets_both_ways_out() {
    let exp = Experiment::parse("duration = 20\ngoal = \"goal_cmd\"\n").unwrap();
    let mut img = image();
    img.motors.clear();
    let err = exp.check(&img).unwrap_err();
    assert_eq!(err.0.len(), 1, "{err}");
    assert!(
        err.0[0]
            .message
            .contains("has sensor route `F` but no motor tap"),
        "{err}"
    );
    assert!(err.0[0].notes[0].contains("motor wheel = count("), "{err}");
    assert!(
        err.0[0].notes[1].contains("open-loop run (no robot) remove the sensor route `F`"),
        "{err}"
    );
}

#[test]
fn an_image_without_a_sensor_runs_open_loop_and_refuses_robot_keys() {
    let mut img = image();
    img.sensors.clear();
    img.motors.clear();
    // Only a duration, a chip and events that drive commands: fine.
    let ok = "duration = 2\nchip_seed = 4\n[[event]]\nat = 0\nswitch = \"freeze_feedback\"\non = true\n\
              [[event]]\nat = 1\nprobe = \"p\"\nlength = 0.5\n[[event]]\nat = 1\nlearning = false\n";
    Experiment::parse(ok).unwrap().check(&img).unwrap();
    // Every robot key is a located error, in file order.
    let src = "duration = 2\nplant_seed = 3\ngoal = \"goal_cmd\"\n[plant]\ntau_m = \"100 ms\"\n\
               [metrics]\nsettle_hold = \"1 s\"\n[[event]]\nat = 1\nhold = \"500 ms\"\n";
    let err = Experiment::parse(src).unwrap().check(&img).unwrap_err();
    let at: Vec<(usize, usize)> = err.0.iter().map(|e| (e.line, e.col)).collect();
    assert_eq!(at, [(2, 1), (3, 1), (4, 2), (6, 2), (10, 8)], "{err}");
    for e in &err.0 {
        assert!(
            e.message.contains(
                "the image has no sensor route, so the run is open loop: there is no robot"
            ),
            "{err}"
        );
    }
    assert!(err.0[0].message.starts_with("`plant_seed` seeds"), "{err}");
    assert!(err.0[2].message.starts_with("`[plant]` sets"), "{err}");
    assert!(
        err.0[4].message.starts_with("`hold` holds the robot back"),
        "{err}"
    );
    // A motor tap without a sensor is open loop too (the tap's output is recorded).
    let mut tap_only = image();
    tap_only.sensors.clear();
    Experiment::parse(ok).unwrap().check(&tap_only).unwrap();
    // `--plant-seed` is a robot key as well.
    let mut seeded = Experiment::parse(ok).unwrap();
    seeded.set_plant_seed(9);
    let err = seeded.check(&img).unwrap_err();
    assert!(
        err.0[0].message.starts_with("`--plant-seed` seeds"),
        "{err}"
    );
}
