//! Snapshots of the four text dumps on a small hand-built network using every IR item kind,
//! placed on the `measured-a` fixture profile.

mod common;

use common::{Src, test_target};
use snn_compiler::dump;
use snn_compiler::{
    AuxKind, ChipParam, Command, CommandKind, GateMode, InputSource, MotorOutput, Network,
    PlaceStrategy, PlasticGate, PlasticState, Polarity, PopRole, ProjectionKind, Sensor, Shape,
    Weight,
};
use snn_compiler::{MismatchProfile, PlaceConfig, place, quantise, validate};

fn small() -> Network {
    let mut src = Src::default();
    let mut net = Network::new();
    let f = net.add_population("f", Shape::D1(3), src.line("pop f[3];"), PopRole::Regular);
    let d = net.add_population(
        "d",
        Shape::D2(2, 3),
        src.line("pop d[2,3];"),
        PopRole::Regular,
    );
    let pool = net.add_population(
        "w.pool",
        Shape::D1(1),
        src.line("wta w;"),
        PopRole::Auxiliary(AuxKind::WtaPool),
    );
    let rows = net.add_projection(
        "f -> d (rows)",
        src.line("relation"),
        ProjectionKind::RelationRows,
    );
    for r in 0..2 {
        for c in 0..3 {
            let pre = net.neuron(f, r).unwrap();
            net.connect(
                pre,
                net.neuron(d, r * 3 + c).unwrap(),
                Weight::Real(1.7),
                rows,
            );
        }
    }
    let inh = net.add_projection(
        "w.pool -| f",
        src.line("wta w;"),
        ProjectionKind::WtaInhibition,
    );
    for i in 0..3 {
        net.connect(
            net.neuron(pool, 0).unwrap(),
            net.neuron(f, i).unwrap(),
            Weight::Level(-3),
            inh,
        );
    }
    let pl = net.add_projection(
        "f => d (plastic)",
        src.line("plastic f -> d;"),
        ProjectionKind::Plastic,
    );
    net.connect_plastic(
        net.neuron(f, 2).unwrap(),
        net.neuron(d, 0).unwrap(),
        Weight::Real(2.5),
        PlasticState::Low,
        pl,
    );
    let sp = src.line("sensor imu: gyro bins(3, 0..2000) -> f at 800 Hz;");
    let imu = net.sensors.push(Sensor {
        name: "imu".into(),
        channel: "gyro".into(),
        lo: 0.0,
        hi: 2000.0,
        bins: 3,
        span: sp,
    });
    for b in 0..3 {
        net.add_input(
            InputSource::SensorBin {
                sensor: imu,
                bin: b,
            },
            net.neuron(f, b).unwrap(),
            Polarity::Exc,
            800.0,
            sp,
        );
    }
    let sp = src.line("command goal: inhibits f;");
    let goal = net.commands.push(Command {
        name: "goal".into(),
        kind: CommandKind::Select { size: 3 },
        span: sp,
    });
    for v in 0..3 {
        let src = InputSource::Command {
            command: goal,
            value: Some(v),
        };
        net.add_input(src, net.neuron(f, v).unwrap(), Polarity::Inh, 400.0, sp);
    }
    net.add_input(
        InputSource::Tonic,
        net.neuron(pool, 0).unwrap(),
        Polarity::Exc,
        150.0,
        sp,
    );
    let sp = src.line("motor wheel = count(d, 100 ms) * 4;");
    let ns = net.populations[d].neurons().collect();
    net.outputs.push(MotorOutput {
        name: "wheel".into(),
        neurons: ns,
        window_s: 0.1,
        gain: 4.0,
        offset: 0.0,
        clamp: Some((0.0, 100.0)),
        span: sp,
    });
    let sp = src.line("param tau = 20 ms;");
    net.params.push(ChipParam {
        name: "soma_tau".into(),
        value: 0.02,
        unit: "s".into(),
        span: sp,
    });
    let gate_neurons = vec![net.neuron(pool, 0).unwrap()];
    net.gates.push(PlasticGate {
        projection: pl,
        gate_neurons,
        mode: GateMode::WhenSilent,
        inverter: None,
        span: sp,
    });
    net
}

#[test]
fn dumps_of_a_small_network() {
    let net = small();
    let t = test_target(256);
    let info = validate(&net, &t).unwrap();
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/fixtures/profiles/measured-a.toml"
    ))
    .unwrap();
    let profile = MismatchProfile::from_toml_for(&text, &t).unwrap();
    let cfg = PlaceConfig {
        seed: 0,
        strategy: PlaceStrategy::Mismatch,
    };
    let p = place(&net, &info, &t, &profile, &cfg).unwrap();
    let naive = place(
        &net,
        &info,
        &t,
        &profile,
        &PlaceConfig {
            strategy: PlaceStrategy::Naive,
            ..cfg
        },
    )
    .unwrap();
    let q = quantise(&net, &info, &t).unwrap();
    insta::assert_snapshot!("ir", dump::network(&net));
    insta::assert_snapshot!("info", dump::info(&net, &info));
    insta::assert_snapshot!("placement", dump::placement(&net, &p, &profile));
    insta::assert_snapshot!("placement_naive", dump::placement(&net, &naive, &profile));
    insta::assert_snapshot!("quant", dump::quantized(&net, &q));
}
