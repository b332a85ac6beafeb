//! An image's routes and taps become the interface description the loop runs with.

use snn_rolls::{
    ChipImage, CommandKind, CommandSpec, PopShape, PopulationMap, Route, RouteSource, SensorSpec,
    Tap,
};
use snn_runtime::Time;
use snn_runtime::stimulus_address;
use snn_runtime::{Experiment, ImageDescription};

fn route(source: RouteSource, neuron: u8, row: u16, rate_hz: f64) -> Route {
    Route {
        source,
        neuron,
        row,
        rate_hz,
    }
}

fn controller_like() -> ChipImage {
    let mut img = ChipImage::new();
    img.meta.populations = vec![
        PopulationMap {
            name: "G".into(),
            shape: PopShape::D1(3),
            phys: vec![40, 41, 42],
            auxiliary: false,
        },
        PopulationMap {
            name: "F".into(),
            shape: PopShape::D1(3),
            phys: vec![7, 8, 9],
            auxiliary: false,
        },
        PopulationMap {
            name: "Mr".into(),
            shape: PopShape::D1(2),
            phys: vec![200, 201],
            auxiliary: false,
        },
    ];
    img.sensors = vec![SensorSpec {
        name: "imu".into(),
        channel: "gyro".into(),
        lo: 0.0,
        hi: 1200.0,
        bins: 3,
    }];
    img.commands = vec![
        CommandSpec {
            name: "goal".into(),
            kind: CommandKind::Select(3),
        },
        CommandSpec {
            name: "freeze_feedback".into(),
            kind: CommandKind::Switch,
        },
    ];
    let sensor = |bin| RouteSource::Sensor {
        sensor: "imu".into(),
        bin,
    };
    let cmd = |value| RouteSource::Command {
        command: "goal".into(),
        value,
    };
    img.routes = vec![
        route(sensor(0), 7, 515, 800.0),
        route(sensor(1), 8, 515, 800.0),
        route(sensor(2), 9, 515, 800.0),
        route(cmd(Some(0)), 40, 516, 500.0),
        route(cmd(Some(1)), 41, 516, 500.0),
        route(cmd(Some(2)), 42, 516, 500.0),
        route(cmd(None), 60, 512, 500.0),
        route(
            RouteSource::Command {
                command: "freeze_feedback".into(),
                value: None,
            },
            200,
            517,
            900.0,
        ),
        route(RouteSource::Tonic, 40, 512, 100.0),
        route(RouteSource::Tonic, 41, 512, 100.0),
        route(RouteSource::Tonic, 90, 513, 50.0),
    ];
    img.taps = vec![Tap {
        motor: "speed".into(),
        neurons: vec![200, 201],
        window_s: 0.1,
        gain: 0.5,
        offset: 0.0,
        clamp: Some((0.0, 100.0)),
    }];
    img
}

#[test]
fn routes_group_into_bins_values_and_tonic_drives() {
    let d = ImageDescription::from_chip_image(&controller_like()).unwrap();
    assert_eq!(d.neurons_used(), 8);
    let s = &d.sensors[0];
    assert_eq!((s.channel, s.bins(), s.rate_hz), (2, 3, 800.0));
    assert_eq!(s.targets[1], [stimulus_address(515, 8)]);
    assert_eq!(s.bin_range(1), (400.0, 800.0));
    let goal = d.command("goal").unwrap();
    assert_eq!(goal.values.len(), 3);
    assert_eq!(
        goal.values[2],
        [stimulus_address(516, 42), stimulus_address(512, 60)],
        "value-less routes join every value"
    );
    assert_eq!(goal.initial, None);
    let freeze = d.command("freeze_feedback").unwrap();
    assert_eq!((freeze.values.len(), freeze.rate_hz), (1, 900.0));
    let tonic = d.command("tonic").unwrap();
    assert_eq!((tonic.initial, tonic.rate_hz), (Some(0), 100.0));
    assert_eq!(
        tonic.values[0],
        [stimulus_address(512, 40), stimulus_address(512, 41)]
    );
    assert_eq!(d.command("tonic_1").unwrap().rate_hz, 50.0);
    let m = &d.motors[0];
    assert_eq!(
        (m.name.as_str(), m.window, m.gain, m.min, m.max),
        ("speed", Time::from_ms(100), 0.5, 0, 100)
    );
    // An experiment for 3 goals fits; one naming a 4th goal value does not.
    let ok = "duration = 5\n[[event]]\nat = 0\nset = \"goal\"\nvalue = 2\n";
    Experiment::parse(ok).unwrap().check(&d).unwrap();
    let bad = "duration = 5\n[[event]]\nat = 0\nset = \"goal\"\nvalue = 3\n";
    let e = Experiment::parse(bad).unwrap().check(&d).unwrap_err();
    assert_eq!(e.to_string(), "5:9: command `goal` has values 0..=2, got 3");
}

#[test]
fn mixed_rates_and_unknown_channels_are_reported() {
    let mut img = controller_like();
    img.routes[1].rate_hz = 400.0;
    let e = ImageDescription::from_chip_image(&img).unwrap_err();
    assert_eq!((e.what, e.name.as_str()), ("sensor", "imu"));
    assert!(e.problem.contains("different rates"), "{e}");
    let mut img = controller_like();
    img.sensors[0].channel = "sonar".into();
    let e = ImageDescription::from_chip_image(&img).unwrap_err();
    assert!(e.problem.contains("unknown plant channel `sonar`"), "{e}");
    let mut img = controller_like();
    img.routes.retain(|r| !matches!(&r.source, RouteSource::Command { command, .. } if command == "freeze_feedback"));
    let e = ImageDescription::from_chip_image(&img).unwrap_err();
    assert_eq!(e.problem, "no route stimulates it");
}
