//! Lowering of the constructs the controller does not use (active gates, the `sum` preset,
//! general read-outs with conditions, pairs, maps with conditions, coincidence columns, leak
//! select, pins, partial tonic drive, switch commands, WTA defaults), as an IR snapshot plus
//! hand-derived facts.

mod common;

use common::test_target;
use snn_compiler::{
    GateMode, Handle, Network, Pin, ProjectionKind, TauSelect, Weight, dump, lower, validate,
};

const SRC: &str = "\
const N = 3;
pop a[N] {
    leak tau1;
    tonic 5 Hz on [1..];
    at 10..13;
}
pop b[N];
pop gate_pop[2];
connect a -> b map(i -> i + 1 when i < N - 1) +0.75;
connect b -> a pairs(0 -> 1, 2 -> 0..2) -2;
relation s[N, N] {
    rows a +2;
    cols b +2;
    readout sum -> sp[N], sm[N] +1.5;
    out diag[N] = [i] +1 when i == j;
}
wta w[N] {
    from sp +3;
}
plastic a -> b one_to_one +2 init high gate active(gate_pop) -3;
command hold: inhibit w at 1 kHz;
";

fn net() -> Network {
    let file = snn_lang::parse(SRC).unwrap();
    lower(&file).unwrap()
}

#[test]
fn lowering_snapshot() {
    let net = net();
    validate(&net, &test_target(256)).unwrap();
    insta::assert_snapshot!(dump::network(&net));
}

#[test]
fn lowering_facts() {
    let net = net();
    let pop = |name: &str| {
        net.populations
            .iter()
            .find(|(_, p)| p.name == name)
            .map(|(h, _)| h)
            .unwrap()
    };
    let a = pop("a");
    assert_eq!(net.populations[a].settings.tau, TauSelect::Alternative);
    assert_eq!(
        net.populations[a].pin.map(|p: Pin| (p.first, p.count)),
        Some((10, 3))
    );
    // tonic on [1..]: a[1], a[2] only.
    let tonic: Vec<u32> = net
        .inputs
        .iter()
        .map(|(_, i)| net.neurons[i.target].index)
        .collect();
    assert_eq!(&tonic[..2], [1, 2]);
    // map with a condition: a[0] -> b[1], a[1] -> b[2] (a[2] excluded).
    let proj = |kind: ProjectionKind, nth: usize| {
        net.projections
            .iter()
            .filter(|(_, j)| j.kind == kind)
            .nth(nth)
            .unwrap()
            .0
    };
    let pairs = |p| -> Vec<(u32, u32)> {
        net.synapses
            .iter()
            .filter(|(_, s)| s.projection == p)
            .map(|(_, s)| (net.neurons[s.pre].index, net.neurons[s.post].index))
            .collect()
    };
    assert_eq!(pairs(proj(ProjectionKind::Pattern, 0)), [(0, 1), (1, 2)]);
    assert_eq!(
        pairs(proj(ProjectionKind::Pattern, 1)),
        [(0, 1), (2, 0), (2, 1)]
    );
    // sum preset: cell (i, j) -> sp[min(i + j, 2)], sm[max(j - i, 0)].
    let sp = pairs(proj(ProjectionKind::RelationReadout, 0));
    assert_eq!(sp.iter().filter(|(_, t)| *t == 2).count(), 6);
    let diag = pairs(proj(ProjectionKind::RelationReadout, 2));
    assert_eq!(diag, [(0, 0), (4, 1), (8, 2)]);
    // WTA defaults: +3 to the pool, -4 back.
    let to_pool = proj(ProjectionKind::WtaToPool, 0);
    assert!(
        net.synapses
            .iter()
            .filter(|(_, s)| s.projection == to_pool)
            .all(|(_, s)| s.weight == Weight::Level(3))
    );
    // Active gate: a tonic inverter, inhibited by both gate neurons, inhibits every pre neuron.
    let g = &net.gates[net.gates.handles().next().unwrap()];
    assert_eq!(g.mode, GateMode::WhenActive);
    let inv = g.inverter.unwrap();
    let inv_n = net.populations[inv].first;
    let into_inv = net.synapses.iter().filter(|(_, s)| s.post == inv_n).count();
    let from_inv = net
        .synapses
        .iter()
        .filter(|(_, s)| s.pre == inv_n && s.weight == Weight::Level(-3))
        .count();
    assert_eq!((into_inv, from_inv), (2, 3));
    assert!(net.inputs.iter().any(|(_, i)| i.target == inv_n));
    assert_eq!(
        inv_n.index(),
        net.neurons.len() - 1,
        "the inverter is the last neuron created"
    );
}
