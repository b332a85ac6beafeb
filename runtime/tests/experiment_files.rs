//! Experiment files: the shipped examples, a round trip, and located errors for bad input.

use snn_runtime::experiment::{Action, Experiment, ImageDescription, PopulationDesc};
use snn_runtime::interface::{CommandSpec, MotorSpec, SensorSpec, stimulus_address};
use snn_runtime::plant::Time;

/// An image description shaped like the paper's controller (5 goals, a feedback switch).
fn image() -> ImageDescription {
    let pop = |name: &str, first: u8, n: u8| PopulationDesc {
        name: name.into(),
        neurons: (first..first + n).collect(),
    };
    ImageDescription {
        populations: vec![pop("G", 0, 5), pop("F", 5, 5), pop("Mr", 10, 5)],
        sensors: vec![SensorSpec {
            name: "F".into(),
            channel: 2,
            lo: 0.0,
            hi: 2000.0,
            targets: (5..10).map(|n| vec![stimulus_address(515, n)]).collect(),
            rate_hz: 800.0,
        }],
        commands: vec![
            CommandSpec {
                name: "goal_cmd".into(),
                values: (0..5).map(|n| vec![stimulus_address(516, n)]).collect(),
                rate_hz: 800.0,
                initial: None,
            },
            CommandSpec {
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
            "duration = 20\n[[event]]\nat = 1\nset = \"speed\"\nvalue = 1\n",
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
        "5:8: plant.hold.drag: must be >= 0, got -2"
    );
    let src = "duration = 20\n[plant]\nsaturation = 300\n";
    assert_eq!(
        Experiment::parse(src).unwrap_err().to_string(),
        "3:14: plant.saturation: must be in 1..=100, got 300"
    );
}
