//! Mismatch statistics of the profile protocol (200 Hz on row 515, identical biases, 2 s):
//! on chip seeds 1-5 the mean is 94.7 Hz ± 3 % and the std 11.9 ± 2 Hz (Glatz et al.), a
//! chip's profile predicts a second run with other stimulus phases, same seed → same spikes.

use rayon::prelude::*;
use snn_runtime::emu::{Chip, ChipConfig, OutEvent, regular_train};
use snn_runtime::profile::{ProfileProtocol, correlation, measure, profile_chip};

#[test]
fn profiles_of_seeds_1_to_5_reproduce_the_paper() {
    let proto = ProfileProtocol::default();
    let profiles: Vec<_> = (1..=5u64)
        .into_par_iter()
        .map(|s| profile_chip(s, ChipConfig::default(), &proto).expect("valid protocol"))
        .collect();
    for p in &profiles {
        let (m, sd) = (p.mean_hz(), p.std_hz());
        assert!(
            (m / 94.7 - 1.0).abs() < 0.03,
            "seed {}: mean {m:.2}",
            p.chip_seed
        );
        assert!((sd - 11.9).abs() < 2.0, "seed {}: std {sd:.2}", p.chip_seed);
        assert!(
            p.hot.is_empty() && p.dead.is_empty(),
            "seed {}",
            p.chip_seed
        );
        assert_eq!(p.rates_hz.len(), 256);
        assert_eq!(p.bias_hash.len(), 64);
    }
    // Different chips are different chips.
    assert!(correlation(&profiles[0].rates_hz, &profiles[1].rates_hz).abs() < 0.3);
    // The compiler's profile type carries the same numbers.
    let mp = profiles[2].to_mismatch_profile();
    assert_eq!(mp.chip, "rolls-0003");
    assert_eq!(mp.neurons.len(), 256);
    assert_eq!(mp.neurons[7].rate_hz, profiles[2].rates_hz[7]);
    assert_eq!(mp.protocol.synapse, "virtual-exc-3");
}

#[test]
fn a_profile_predicts_the_same_chip_in_a_later_run() {
    let proto = ProfileProtocol::default();
    let (a, b) = rayon::join(
        || profile_chip(4, ChipConfig::default(), &proto).expect("valid"),
        || {
            let mut chip = Chip::new(4, ChipConfig::default());
            measure(&mut chip, &proto, 999).expect("valid")
        },
    );
    let r = correlation(&a.rates_hz, &b.rates_hz);
    assert!(r > 0.95, "correlation {r}");
    assert_ne!(
        a.rates_hz, b.rates_hz,
        "phases differ, so the counts should too"
    );
}

fn spikes(seed: u64) -> Vec<OutEvent> {
    let mut chip = Chip::new(seed, ChipConfig::default());
    for n in 0..32u32 {
        chip.push_stimuli(regular_train(
            515 * 256 + n,
            200.0,
            0.01 * n as f64,
            0,
            500_000,
        ))
        .expect("valid");
    }
    let mut out = Vec::new();
    chip.run_until(500_000, &mut out);
    out
}

#[test]
fn same_seed_same_spikes_different_seed_different() {
    let a = spikes(7);
    assert!(!a.is_empty());
    assert_eq!(a, spikes(7));
    assert_ne!(a, spikes(8));
}
