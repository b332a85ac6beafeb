//! Placement properties: total, injective, within capacity, avoids flagged neurons, honours
//! pins, deterministic; and mismatch-aware placement beats the naive one.

mod common;

use common::{CONTROLLER_SIZES, Src, pops_network, render, test_target};
use proptest::prelude::*;
use snn_compiler::{
    MismatchProfile, Network, Pin, PlaceConfig, PlaceStrategy, Placement, place, validate,
};

fn run(net: &Network, profile: &MismatchProfile, strategy: PlaceStrategy, seed: u64) -> Placement {
    let target = test_target(profile.neurons.len() as u32);
    let info = validate(net, &target).unwrap();
    place(
        net,
        &info,
        &target,
        profile,
        &PlaceConfig { seed, strategy },
    )
    .unwrap()
}

/// Mean over populations of the std of the chosen neurons' rates.
fn mean_std(p: &Placement) -> f64 {
    p.pops.iter().map(|c| c.stats.std).sum::<f64>() / p.pops.len() as f64
}

fn sizes() -> impl Strategy<Value = Vec<u32>> {
    prop::collection::vec(1u32..40, 1..10)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn placement_is_injective_within_capacity_and_avoids_flagged(
        sizes in sizes(), seed in any::<u64>(), pseed in any::<u64>(),
        hot in 0u32..8, dead in 0u32..8, pin in any::<bool>(),
    ) {
        let profile = MismatchProfile::synthetic("p", 256, 95.0, 0.12, hot, dead, pseed);
        let mut net = pops_network(&sizes);
        let total: u32 = sizes.iter().sum();
        prop_assume!(total + hot + dead <= 256);
        if pin {
            // Pin the first population onto the last usable neurons of the chip.
            let k = sizes[0];
            let usable: Vec<u32> = (0..256).filter(|&i| profile.neurons[i as usize].usable()).collect();
            if let Some(w) = usable.windows(k as usize).rev().find(|w| w[k as usize - 1] - w[0] == k - 1) {
                let first = net.populations.handles().next().unwrap();
                net.populations[first].pin =
                    Some(Pin { first: w[0], count: k, span: Default::default() });
            }
        }
        let a = run(&net, &profile, PlaceStrategy::Mismatch, seed);
        prop_assert_eq!(a.phys.len(), total as usize);
        let mut seen = a.phys.clone();
        seen.sort_unstable();
        seen.dedup();
        prop_assert_eq!(seen.len(), a.phys.len());
        prop_assert!(a.phys.iter().all(|&p| p < 256));
        prop_assert!(a.phys.iter().all(|&p| profile.neurons[p as usize].usable()));
        for (_, pop) in net.populations.iter() {
            if let Some(pin) = pop.pin {
                for (i, n) in pop.neurons().enumerate() {
                    prop_assert_eq!(a.phys_of(n), Some(pin.first + i as u32));
                }
            }
        }
        let b = run(&net, &profile, PlaceStrategy::Mismatch, seed);
        prop_assert_eq!(&a, &b);
        let naive = run(&net, &profile, PlaceStrategy::Naive, seed);
        let mut ns = naive.phys.clone();
        ns.sort_unstable();
        ns.dedup();
        prop_assert_eq!(ns.len(), naive.phys.len());
    }

    #[test]
    fn mismatch_never_worse_than_naive_on_random_profiles(
        sizes in sizes(), pseed in any::<u64>(), sigma in 0.0f64..0.6, hot in 0u32..4, dead in 0u32..4,
    ) {
        let total: u32 = sizes.iter().sum();
        prop_assume!(total + hot + dead <= 256);
        let profile = MismatchProfile::synthetic("p", 256, 95.0, sigma, hot, dead, pseed);
        let net = pops_network(&sizes);
        let m = run(&net, &profile, PlaceStrategy::Mismatch, 0);
        let n = run(&net, &profile, PlaceStrategy::Naive, 0);
        prop_assert!(m.objective <= n.objective + 1e-6, "mismatch {} > naive {}", m.objective, n.objective);
    }

    #[test]
    fn mismatch_spread_at_least_3x_smaller_on_realistic_profiles(pseed in any::<u64>()) {
        let profile = MismatchProfile::synthetic("p", 256, 94.7, 0.12, 3, 3, pseed);
        let net = pops_network(&CONTROLLER_SIZES);
        let m = run(&net, &profile, PlaceStrategy::Mismatch, 0);
        let n = run(&net, &profile, PlaceStrategy::Naive, 0);
        // Naive may hit hot/dead neurons; compare against it and against naive on usable only.
        let mut only_usable = profile.clone();
        only_usable.neurons.retain(|p| p.usable());
        only_usable.neurons.resize(256, only_usable.neurons[0]);
        let nu = run(&net, &only_usable, PlaceStrategy::Naive, 0);
        prop_assert!(3.0 * mean_std(&m) <= mean_std(&n), "{} vs {}", mean_std(&m), mean_std(&n));
        prop_assert!(3.0 * mean_std(&m) <= mean_std(&nu), "{} vs {}", mean_std(&m), mean_std(&nu));
    }

    #[test]
    fn mismatch_places_every_population_on_typical_neurons(pseed in any::<u64>()) {
        // Candidates are the n + n/4 usable neurons nearest the median (n = 97 controller
        // neurons): a window of the sorted rates centred on the median. Every chosen neuron lies
        // in it, and on a realistic profile it spans well under +-1 sigma, so a population runs
        // on typical neurons on every chip.
        let profile = MismatchProfile::synthetic("p", 256, 94.7, 0.12, 3, 3, pseed);
        let mut rates: Vec<f64> =
            profile.neurons.iter().filter(|n| n.usable()).map(|n| n.rate_hz).collect();
        rates.sort_by(f64::total_cmp);
        let n: u32 = CONTROLLER_SIZES.iter().sum();
        let m = (n + n / 4) as usize;
        let start = (rates.len() / 2).saturating_sub(m / 2).min(rates.len() - m);
        let (lo, hi) = (rates[start], rates[start + m - 1]);
        let median = rates[rates.len() / 2];
        let mean = rates.iter().sum::<f64>() / rates.len() as f64;
        let sigma = (rates.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / rates.len() as f64).sqrt();
        prop_assert!(hi - median <= sigma && median - lo <= sigma, "band {lo:.2}..{hi:.2}, median {median:.2}, sigma {sigma:.2}");
        let p = run(&pops_network(&CONTROLLER_SIZES), &profile, PlaceStrategy::Mismatch, 0);
        for &ph in &p.phys {
            let r = profile.neurons[ph as usize].rate_hz;
            prop_assert!((lo..=hi).contains(&r), "neuron {ph} at {r:.2} Hz outside the band {lo:.2}..{hi:.2}");
        }
    }
}

#[test]
fn seed_only_breaks_ties() {
    let ideal = MismatchProfile::ideal("ideal", 256, 95.0);
    let net = pops_network(&[10, 20]);
    let a = run(&net, &ideal, PlaceStrategy::Mismatch, 1);
    let b = run(&net, &ideal, PlaceStrategy::Mismatch, 2);
    assert_ne!(a.phys, b.phys, "equal rates: the seed picks among them");
    assert_eq!(a.objective, 0.0);
    assert_eq!(b.objective, 0.0);
    let measured = MismatchProfile::synthetic("m", 256, 95.0, 0.12, 0, 0, 9);
    let c = run(&net, &measured, PlaceStrategy::Mismatch, 1);
    let d = run(&net, &measured, PlaceStrategy::Mismatch, 2);
    assert_eq!(c.objective, d.objective);
}

#[test]
fn naive_takes_first_free_neurons_around_pins() {
    let profile = MismatchProfile::synthetic("m", 16, 95.0, 0.12, 1, 1, 3);
    let mut net = pops_network(&[3, 2, 4]);
    let second = net.populations.handles().nth(1).unwrap();
    net.populations[second].pin = Some(Pin {
        first: 1,
        count: 2,
        span: Default::default(),
    });
    let p = run(&net, &profile, PlaceStrategy::Naive, 0);
    assert_eq!(p.phys, [0, 3, 4, 1, 2, 5, 6, 7, 8]);
}

#[test]
fn pins_on_flagged_neurons_and_capacity_are_rejected() {
    let profile = MismatchProfile::synthetic("chip-x", 32, 95.0, 0.12, 2, 2, 5);
    let flagged: Vec<u32> = (0..32)
        .filter(|&i| !profile.neurons[i as usize].usable())
        .collect();
    let mut src = Src::default();
    let mut net = Network::new();
    use snn_compiler::{PopRole, Shape};
    let a_span = src.line(&format!("pop a[2] at {}..{};", flagged[0], flagged[0] + 2));
    let a = net.add_population("a", Shape::D1(2), a_span, PopRole::Regular);
    net.populations[a].pin = Some(Pin {
        first: flagged[0],
        count: 2,
        span: a_span,
    });
    let b_span = src.line("pop b[28];");
    net.add_population("b", Shape::D1(28), b_span, PopRole::Regular);
    let target = test_target(32);
    let info = validate(&net, &target).unwrap();
    let cfg = PlaceConfig {
        seed: 0,
        strategy: PlaceStrategy::Mismatch,
    };
    let d = place(&net, &info, &target, &profile, &cfg).unwrap_err();
    insta::assert_snapshot!(render(&d, &src.text));
    let wrong = MismatchProfile::ideal("other", 64, 95.0);
    let d = place(&net, &info, &target, &wrong, &cfg).unwrap_err();
    assert_eq!(d[0].code, "E1020");
}

#[test]
fn large_targets_use_the_fast_refinement_and_keep_the_properties() {
    for pseed in 0..3 {
        let profile = MismatchProfile::synthetic("big", 4096, 94.7, 0.12, 40, 40, pseed);
        let sizes: Vec<u32> = [400, 25, 200, 5, 100, 50, 3, 300].repeat(2);
        let net = pops_network(&sizes);
        let m = run(&net, &profile, PlaceStrategy::Mismatch, 0);
        let n = run(&net, &profile, PlaceStrategy::Naive, 0);
        let mut seen = m.phys.clone();
        seen.sort_unstable();
        seen.dedup();
        assert_eq!(seen.len(), m.phys.len());
        assert!(m.phys.iter().all(|&p| profile.neurons[p as usize].usable()));
        assert!(m.objective <= n.objective);
        assert!(
            3.0 * mean_std(&m) <= mean_std(&n),
            "{} vs {}",
            mean_std(&m),
            mean_std(&n)
        );
        assert_eq!(m, run(&net, &profile, PlaceStrategy::Mismatch, 0));
    }
}
