//! Compiler benchmarks: the whole controller (parse to quantised placement) and placement on
//! large synthetic targets (how time grows with size). Run with
//! `cargo bench -p snn-compiler --bench compiler`; numbers are recorded in docs/performance.md.

#[path = "../tests/common/mod.rs"]
mod common;

use common::{pops_network, test_target};
use snn_compiler::{
    MismatchProfile, Network, NetworkInfo, PlaceConfig, PlaceStrategy, place, validate,
};

fn main() {
    divan::main();
}

const CONTROLLER: &str = include_str!("../../examples/controller.snn");
const PROFILE: &str = include_str!("../../tests/fixtures/profiles/measured-a.toml");

#[divan::bench]
fn compile_controller(b: divan::Bencher) {
    let t = test_target(256);
    let profile = MismatchProfile::from_toml_for(PROFILE, &t).unwrap();
    let cfg = PlaceConfig {
        seed: 0,
        strategy: PlaceStrategy::Mismatch,
    };
    b.bench(|| {
        let file = snn_lang::parse(divan::black_box(CONTROLLER)).unwrap();
        snn_compiler::compile(&file, &t, &profile, &cfg).unwrap()
    });
}

/// A network filling ~78 % of `neurons` (50K of 64K) with populations of 25..400 neurons.
fn large(
    neurons: u32,
) -> (
    Network,
    NetworkInfo,
    snn_compiler::TargetSpec,
    MismatchProfile,
) {
    let want = neurons as u64 * 50_000 / 65_536;
    let mut sizes = Vec::new();
    let mut total = 0u64;
    for k in [25u32, 50, 100, 200, 400].iter().cycle() {
        if total + u64::from(*k) > want {
            break;
        }
        sizes.push(*k);
        total += u64::from(*k);
    }
    let net = pops_network(&sizes);
    let t = test_target(neurons);
    let info = validate(&net, &t).unwrap();
    let profile =
        MismatchProfile::synthetic("big", neurons, 94.7, 0.12, neurons / 100, neurons / 100, 7);
    (net, info, t, profile)
}

#[divan::bench(args = [4096, 16384, 65536], sample_count = 5)]
fn place_large(b: divan::Bencher, neurons: u32) {
    let (net, info, t, profile) = large(neurons);
    let cfg = PlaceConfig {
        seed: 0,
        strategy: PlaceStrategy::Mismatch,
    };
    b.bench(|| place(&net, &info, &t, &profile, &cfg).unwrap());
}

#[divan::bench(args = [256, 512], sample_count = 10)]
fn place_hungarian(b: divan::Bencher, neurons: u32) {
    let (net, info, t, profile) = large(neurons);
    let cfg = PlaceConfig {
        seed: 0,
        strategy: PlaceStrategy::Mismatch,
    };
    b.bench(|| place(&net, &info, &t, &profile, &cfg).unwrap());
}
