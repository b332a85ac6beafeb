//! The paper's controller (`examples/controller.snn`) through every stage: snapshots of the IR,
//! placement (mismatch-aware and naive, on the `measured-a` fixture) and quantisation, plus
//! hand-checkable facts of the lowering.

mod common;

use common::test_target;
use snn_compiler::ir::{ArrayKind, PlaceStrategy, PopRole};
use snn_compiler::place::PlaceConfig;
use snn_compiler::profile::MismatchProfile;
use snn_compiler::{compile, dump};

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
    // The WTA `ms` has its pool, named `ms_pool` in the source (so a regular population, as the
    // hand-written one was): every member drives both pool neurons, the pool inhibits no member
    // (`lateral` without `inhibit`), and each member is inhibited by the 4 others directly.
    let ms = pop("ms");
    let ms_pool = pop("ms_pool");
    assert_eq!(net.populations[ms_pool].len(), 2);
    assert_eq!(net.populations[ms_pool].role, PopRole::Regular);
    let in_pop = |n, p| net.populations[p].neurons().any(|m| m == n);
    for k in 0..2 {
        let pn = net.neuron(ms_pool, k).unwrap();
        let from_ms = net
            .synapses
            .iter()
            .filter(|(_, s)| s.post == pn && in_pop(s.pre, ms))
            .count();
        assert_eq!(from_ms, 5, "ms -> ms_pool[{k}]");
    }
    assert!(
        !net.synapses
            .iter()
            .any(|(_, s)| in_pop(s.pre, ms_pool) && in_pop(s.post, ms)),
        "the pool must not inhibit the members"
    );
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
    assert_eq!(c.placement.objective, 0.0);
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
