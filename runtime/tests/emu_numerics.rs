//! Error bounds of the fast integrator's tabulated functions (docs/emulator.md, Numerics):
//! the sigmoid table of the transition solver and the per-neuron decay-power tables.

use snn_rolls::circuit::PhysicalParams;
use snn_runtime::emu::MismatchSpec;
use snn_runtime::emu::mismatch::ChipMismatch;
use snn_runtime::emu::neuron::{DT, NeuronConsts, sigmoid};

#[test]
fn the_sigmoid_table_is_within_its_interpolation_bound() {
    // Linear interpolation at spacing d = 1/128: |error| ≤ d²/8 · max|σ''| = 7.4e-7
    // (max|σ''| = 1/(6√3) ≈ 0.0962). Sample between and on the nodes, also outside the table.
    let bound = (1.0f64 / 128.0).powi(2) / 8.0 * (1.0 / (6.0 * 3f64.sqrt()));
    let mut worst: f64 = 0.0;
    let mut k = -40_000i64;
    while k <= 40_000 {
        let s = k as f64 * 1e-3 + 1.7e-5;
        let exact = 1.0 / (1.0 + (-s).exp());
        worst = worst.max((sigmoid(s) - exact).abs());
        k += 1;
    }
    assert!(worst <= bound * 1.0001, "worst {worst:e} > bound {bound:e}");
    // The bound is attained to within a factor 2 (the test would see a coarser table).
    assert!(worst > 0.5 * bound, "worst {worst:e}");
    // Outside [−32, 32] the exact formula is used.
    for s in [-40.0f64, -32.5, 32.5, 40.0] {
        assert_eq!(sigmoid(s), 1.0 / (1.0 + (-s).exp()));
    }
}

#[test]
fn decay_powers_match_the_exponential() {
    let p = PhysicalParams::default();
    let mm = ChipMismatch::draw(4, MismatchSpec::default());
    for n in [0usize, 77, 255] {
        let c = NeuronConsts::new(&p, &mm, n);
        for j in 0..6 {
            for m in [
                0u64, 1, 2, 7, 64, 127, 128, 129, 300, 1000, 2100, 2176, 5000,
            ] {
                let exact = (-(m as f64) * DT / c.tau_lin[j]).exp();
                let got = c.decay_pow(j, m);
                assert!(
                    (got / exact - 1.0).abs() < 1e-12,
                    "neuron {n} integrator {j} m {m}: {got} vs {exact}"
                );
            }
        }
    }
}

#[test]
fn a_rebuild_after_a_time_constant_change_recomputes_the_decay_powers() {
    let p = PhysicalParams::default();
    let mm = ChipMismatch::draw(4, MismatchSpec::default());
    let mut old = NeuronConsts::new(&p, &mm, 9);
    // Same time constants (e.g. a weight bias changed): the table is reused, values equal.
    let same = NeuronConsts::rebuild(&p, &mm, 9, &mut old.clone());
    assert_eq!(same.pow, old.pow);
    // A faster NPDPIE leak: the table follows the new time constant.
    let mut q = p;
    q.dpi[0].i_tau *= 2.0;
    let new = NeuronConsts::rebuild(&q, &mm, 9, &mut old);
    assert!(new.tau_lin[0] < 0.6 * same.tau_lin[0]);
    for m in [1u64, 50, 128] {
        let exact = (-(m as f64) * DT / new.tau_lin[0]).exp();
        assert!((new.decay_pow(0, m) / exact - 1.0).abs() < 1e-12, "m {m}");
    }
}
