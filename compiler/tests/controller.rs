//! The paper's controller (`examples/controller.snn`) through every stage: snapshots of the IR,
//! placement (mismatch-aware and naive, on the `measured-a` fixture) and quantisation, plus
//! hand-checkable facts of the lowering.

mod common;

use common::test_target;
use snn_compiler::{ArrayKind, MismatchProfile, PlaceConfig, PlaceStrategy, compile, dump};

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");

fn read(rel: &str) -> String {
    std::fs::read_to_string(format!("{ROOT}/{rel}")).unwrap()
}

fn compiled(strategy: PlaceStrategy) -> (snn_compiler::Compiled, MismatchProfile) {
    let src = read("examples/controller.snn");
    let file = snn_lang::parse(&src).unwrap();
    let t = test_target(256);
    let profile =
        MismatchProfile::from_toml_for(&read("tests/fixtures/profiles/measured-a.toml"), &t)
            .unwrap();
    let c = compile(&file, &t, &profile, &PlaceConfig { seed: 0, strategy }).unwrap();
    (c, profile)
}

#[test]
fn controller_snapshots() {
    let (c, profile) = compiled(PlaceStrategy::Mismatch);
    insta::assert_snapshot!("controller_ir", dump::network(&c.network));
    insta::assert_snapshot!("controller_info", dump::info(&c.network, &c.info));
    insta::assert_snapshot!(
        "controller_placement",
        dump::placement(&c.network, &c.placement, &profile)
    );
    insta::assert_snapshot!(
        "controller_quant",
        dump::quantized(&c.network, &c.quantized)
    );
    let (n, _) = compiled(PlaceStrategy::Naive);
    insta::assert_snapshot!(
        "controller_placement_naive",
        dump::placement(&n.network, &n.placement, &profile)
    );
}

#[test]
fn controller_lowering_facts() {
    let (c, _) = compiled(PlaceStrategy::Mismatch);
    let net = &c.network;
    assert!(
        net.neurons.len() < 100,
        "paper: fewer than 100 neurons, got {}",
        net.neurons.len()
    );
    let pop = |name: &str| {
        net.populations
            .iter()
            .find(|(_, p)| p.name == name)
            .map(|(h, _)| h)
            .unwrap()
    };
    // delta[f, g] gets row excitation from feedback[f] and column inhibition from goal[g].
    let delta = pop("delta");
    let into = |post_pop, i: u32| {
        let n = net.neuron(post_pop, i).unwrap();
        net.synapses
            .iter()
            .filter(move |(_, s)| s.post == n)
            .count()
    };
    assert_eq!(into(delta, 2 * 5 + 3), 2);
    // Every delta neuron feeds exactly one of dplus / dminus.
    let dplus = pop("dplus");
    assert_eq!(
        (0..5).map(|k| into(dplus, k)).collect::<Vec<_>>()[0],
        5,
        "dplus[0] reads the main diagonal"
    );
    // The command WTA `ms` is a plain population: each member is inhibited by the 4 others
    // directly (no pool), ms_inv[m] only by ms[m], and each transformation neuron gets its two
    // row excitations (dplus[d], dminus[d - 1]) and one column release (ms_inv[m]).
    let ms = pop("ms");
    let ms_inv = pop("ms_inv");
    let transform = pop("transform");
    assert_eq!(net.populations[transform].len(), 20);
    let in_pop = |n, p| net.populations[p].neurons().any(|m| m == n);
    for k in 0..5 {
        let m = net.neuron(ms, k).unwrap();
        let lateral = net
            .synapses
            .iter()
            .filter(|(_, s)| {
                s.post == m
                    && s.pre != m
                    && in_pop(s.pre, ms)
                    && s.array == ArrayKind::Static
                    && s.weight.is_inhibitory()
            })
            .count();
        assert_eq!(lateral, 4, "lateral inhibition onto ms[{k}]");
        let inv = net.neuron(ms_inv, k).unwrap();
        let into_inv: Vec<_> = net
            .synapses
            .iter()
            .filter(|(_, s)| s.post == inv)
            .map(|(_, s)| s.pre)
            .collect();
        assert_eq!(
            into_inv,
            vec![m],
            "ms_inv[{k}] is inhibited by ms[{k}] alone"
        );
    }
    for i in 0..20 {
        let t = net.neuron(transform, i).unwrap();
        let (exc, inh): (Vec<_>, Vec<_>) = net
            .synapses
            .iter()
            .filter(|(_, s)| s.post == t)
            .partition(|(_, s)| !s.weight.is_inhibitory());
        assert_eq!((exc.len(), inh.len()), (2, 1), "fan-in of transform[{i}]");
        assert!(in_pop(inh[0].1.pre, ms_inv));
    }
    // Mismatch placement is much tighter than the chip.
    let worst = c
        .placement
        .pops
        .iter()
        .map(|p| p.stats.std)
        .fold(0.0, f64::max);
    assert!(
        worst * 3.0 < c.placement.chip.std,
        "worst pop std {worst} vs chip {}",
        c.placement.chip.std
    );
}

#[test]
fn controller_on_the_ideal_chip_has_zero_spread() {
    let src = read("examples/controller.snn");
    let file = snn_lang::parse(&src).unwrap();
    let t = test_target(256);
    let ideal =
        MismatchProfile::from_toml_for(&read("tests/fixtures/profiles/ideal.toml"), &t).unwrap();
    let b = MismatchProfile::from_toml_for(&read("tests/fixtures/profiles/measured-b.toml"), &t)
        .unwrap();
    let cfg = PlaceConfig {
        seed: 3,
        strategy: PlaceStrategy::Mismatch,
    };
    let c = compile(&file, &t, &ideal, &cfg).unwrap();
    assert!(
        c.placement.objective.abs() < 1e-12,
        "{}",
        c.placement.objective
    );
    assert!(c.placement.pops.iter().all(|p| p.stats.range == 0.0));
    // On the other measured chip every population is still far tighter than the chip.
    let c = compile(&file, &t, &b, &cfg).unwrap();
    assert!(
        c.placement
            .pops
            .iter()
            .all(|p| p.stats.std * 5.0 < c.placement.chip.std && p.flagged == 0)
    );
    assert_eq!(
        c,
        compile(&file, &t, &b, &cfg).unwrap(),
        "identical on every run"
    );
}
