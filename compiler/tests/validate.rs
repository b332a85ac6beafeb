//! Every validation error, reached from a hand-built network with real spans, rendered and
//! snapshotted; plus the facts `NetworkInfo` reports for a valid network.

mod common;

use common::{Src, render, test_target};
use snn_compiler::validate;
use snn_compiler::{
    InputSource, Network, Pin, PlasticState, Polarity, PopRole, ProjectionKind, Shape, TauSelect,
    Weight,
};

fn errors(net: &Network, neurons: u32, src: &Src) -> String {
    match validate(net, &test_target(neurons)) {
        Ok(_) => "ok".into(),
        Err(d) => render(&d, &src.text),
    }
}

#[test]
fn too_many_neurons_names_every_population() {
    let mut src = Src::default();
    let mut net = Network::new();
    let a = src.line("pop delta[10, 10];");
    let b = src.line("pop feedback[30];");
    net.add_population("delta", Shape::D2(10, 10), a, PopRole::Regular);
    net.add_population("feedback", Shape::D1(30), b, PopRole::Regular);
    insta::assert_snapshot!(errors(&net, 64, &src));
}

#[test]
fn double_connection_and_mixed_sign() {
    let mut src = Src::default();
    let mut net = Network::new();
    let p = net.add_population("a", Shape::D1(2), src.line("pop a[2];"), PopRole::Regular);
    let j1 = net.add_projection(
        "a -> a (first)",
        src.line("a -> a: one_to_one, +2;"),
        ProjectionKind::Pattern,
    );
    let j2 = net.add_projection(
        "a -> a (second)",
        src.line("a -> a: one_to_one, +3;"),
        ProjectionKind::Pattern,
    );
    let j3 = net.add_projection(
        "a -> a (third)",
        src.line("a -> a: all, -1;"),
        ProjectionKind::Pattern,
    );
    let n0 = net.neuron(p, 0).unwrap();
    let n1 = net.neuron(p, 1).unwrap();
    net.connect(n0, n1, Weight::Level(2), j1);
    net.connect(n0, n1, Weight::Level(2), j1); // identical repeat: merged, no error
    net.connect(n0, n1, Weight::Level(3), j2);
    net.connect(n1, n0, Weight::Level(2), j1);
    net.connect(n1, n0, Weight::Level(-1), j3);
    insta::assert_snapshot!(errors(&net, 256, &src));
}

#[test]
fn too_many_input_streams_on_one_neuron() {
    let mut src = Src::default();
    let mut net = Network::new();
    let p = net.add_population("g", Shape::D1(1), src.line("pop g[1];"), PopRole::Regular);
    let n = net.neuron(p, 0).unwrap();
    for rate in [100.0, 200.0, 300.0, 400.0, 500.0] {
        let sp = src.line(&format!("tonic g at {rate} Hz;"));
        net.add_input(InputSource::Tonic, n, Polarity::Exc, rate, sp);
    }
    // Four inhibitory streams fit exactly; an identical repeat shares its row.
    let sp = src.line("tonic g inhibit at 50 Hz;");
    net.add_input(InputSource::Tonic, n, Polarity::Inh, 50.0, sp);
    net.add_input(InputSource::Tonic, n, Polarity::Inh, 50.0, sp);
    insta::assert_snapshot!(errors(&net, 256, &src));
}

#[test]
fn plastic_problems() {
    let mut src = Src::default();
    let mut net = Network::new();
    let p = net.add_population("l", Shape::D1(2), src.line("pop l[2];"), PopRole::Regular);
    let q = net.add_population("m", Shape::D1(2), src.line("pop m[2];"), PopRole::Regular);
    let j = net.add_projection(
        "l -> m (plastic)",
        src.line("plastic l -> m: all, -2;"),
        ProjectionKind::Plastic,
    );
    for i in 0..2 {
        for k in 0..2 {
            let (a, b) = (net.neuron(p, i).unwrap(), net.neuron(q, k).unwrap());
            net.connect_plastic(a, b, Weight::Level(-2), PlasticState::Low, j);
        }
    }
    // Once (not four times) per projection.
    insta::assert_snapshot!("plastic_inhibitory", errors(&net, 256, &src));
    let mut no_plastic = test_target(256);
    no_plastic.plastic_array = None;
    no_plastic.per_neuron_tau_select = false;
    net.populations[p].settings.tau = TauSelect::Alternative;
    let out = render(&validate(&net, &no_plastic).unwrap_err(), &src.text);
    insta::assert_snapshot!("plastic_unavailable", out);
}

#[test]
fn pins_out_of_range_overlapping_and_mismatched() {
    let mut src = Src::default();
    let mut net = Network::new();
    let a = net.add_population(
        "a",
        Shape::D1(5),
        src.line("pop a[5] at 0..5;"),
        PopRole::Regular,
    );
    let b = net.add_population(
        "b",
        Shape::D1(5),
        src.line("pop b[5] at 3..8;"),
        PopRole::Regular,
    );
    let c = net.add_population(
        "c",
        Shape::D1(4),
        src.line("pop c[4] at 20..26;"),
        PopRole::Regular,
    );
    let d = net.add_population(
        "d",
        Shape::D1(4),
        src.line("pop d[4] at 254..258;"),
        PopRole::Regular,
    );
    for (p, first, count) in [(a, 0, 5), (b, 3, 5), (c, 20, 6), (d, 254, 4)] {
        let span = net.populations[p].span;
        net.populations[p].pin = Some(Pin { first, count, span });
    }
    insta::assert_snapshot!(errors(&net, 256, &src));
}

#[test]
fn levels_rates_and_fan_in() {
    let mut src = Src::default();
    let mut net = Network::new();
    let p = net.add_population("a", Shape::D1(3), src.line("pop a[3];"), PopRole::Regular);
    let j = net.add_projection(
        "a -> a",
        src.line("a -> a: all, +5;"),
        ProjectionKind::Pattern,
    );
    let n: Vec<_> = (0..3).map(|i| net.neuron(p, i).unwrap()).collect();
    net.connect(n[0], n[2], Weight::Level(5), j);
    net.connect(n[1], n[2], Weight::Level(5), j);
    let sp = src.line("tonic a at 0 Hz;");
    net.add_input(InputSource::Tonic, n[0], Polarity::Exc, 0.0, sp);
    let mut small = test_target(256);
    small.static_array.max_fan_in = Some(1);
    let out = render(&validate(&net, &small).unwrap_err(), &src.text);
    insta::assert_snapshot!(out);
}

#[test]
fn info_of_a_valid_network() {
    let mut src = Src::default();
    let mut net = Network::new();
    let p = net.add_population("a", Shape::D1(3), src.line("pop a[3];"), PopRole::Regular);
    let j = net.add_projection(
        "a -> a",
        src.line("a -> a: all, +1;"),
        ProjectionKind::Pattern,
    );
    let n: Vec<_> = (0..3).map(|i| net.neuron(p, i).unwrap()).collect();
    net.connect(n[0], n[2], Weight::Level(1), j);
    net.connect(n[1], n[2], Weight::Real(-0.5), j);
    let dup = net.connect(n[1], n[2], Weight::Real(-0.5), j);
    net.connect_plastic(n[0], n[1], Weight::Level(2), PlasticState::High, j);
    let sp = src.line("tonic a;");
    let i0 = net.add_input(InputSource::Tonic, n[0], Polarity::Exc, 100.0, sp);
    let i1 = net.add_input(InputSource::Tonic, n[0], Polarity::Exc, 200.0, sp);
    let i2 = net.add_input(InputSource::Tonic, n[0], Polarity::Exc, 100.0, sp);
    let info = validate(&net, &test_target(256)).unwrap();
    assert_eq!(info.neurons, 3);
    assert_eq!(info.fan_in_static, [0, 0, 2]);
    assert_eq!(info.fan_in_plastic, [0, 1, 0]);
    assert_eq!(info.duplicates, [dup]);
    assert_eq!(
        (
            info.counts.static_exc,
            info.counts.static_inh,
            info.counts.plastic
        ),
        (1, 1, 1)
    );
    let rows: Vec<u8> = [i0, i1, i2]
        .iter()
        .map(|i| info.input_rows[i.raw() as usize])
        .collect();
    assert_eq!(rows, [0, 1, 0]);
}
