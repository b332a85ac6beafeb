//! The fast integrator against the reference (forward Euler at 10 µs): population firing rates
//! within 0.6 % (the issue asks for 1 %) on a grid of regular input rates covering the paper's
//! operating points (200 and 800 Hz), and under a constant input alone (the soma solvers
//! without synaptic breakpoints).

use snn_runtime::emu::{Chip, ChipConfig, bias_id, mismatch, regular_train};

const NEURONS: u32 = 12;

/// Output spike counts of neurons 0..NEURONS of chip 2 (with mismatch), each driven on row
/// 515 at `rate` Hz for `dur_s`, with per-neuron phases.
fn counts(cfg: ChipConfig, rate: f64, dur_s: f64) -> Vec<u64> {
    let mut chip = Chip::new(2, cfg);
    let t1 = (dur_s * 1e6) as u64;
    let ph = mismatch::uniform_stream(2, 77, NEURONS as usize);
    for n in 0..NEURONS {
        chip.push_stimuli(regular_train(515 * 256 + n, rate, ph[n as usize], 0, t1))
            .expect("valid");
    }
    let mut out = Vec::new();
    chip.run_until(t1, &mut out);
    let mut c = vec![0u64; NEURONS as usize];
    for e in out {
        c[usize::from(e.neuron)] += 1;
    }
    c
}

#[test]
fn fast_rates_match_the_reference_within_one_percent() {
    for rate in [50.0, 100.0, 150.0, 200.0, 300.0, 400.0, 600.0, 800.0] {
        // Long enough that one spike is well below 1 % of each neuron's count (≥ 5 Hz out).
        let dur = if rate < 100.0 { 10.0 } else { 4.0 };
        let fast = counts(ChipConfig::default(), rate, dur);
        let refr = counts(ChipConfig::reference(), rate, dur);
        let (sf, sr): (u64, u64) = (fast.iter().sum(), refr.iter().sum());
        let pop = (sf as f64 / sr as f64 - 1.0).abs();
        // The bound is 1 %; measured (2026-12-12) −0.29 % at 50 Hz and +0.17 to
        // +0.45 % from 100 to 800 Hz, so the test holds the fast path to 0.6 %.
        assert!(pop < 0.006, "{rate} Hz: population {sf} vs {sr}");
        for n in 0..NEURONS as usize {
            let (f, r) = (fast[n] as f64, refr[n] as f64);
            // 1 % or two spikes, whichever is larger: counting quantisation, and at 50 Hz input
            // the output sits on mode-locked plateaus (1/2, 1/3, 1/4 of the input) whose edges
            // are arbitrarily sensitive (docs/emulator.md).
            assert!(
                (f - r).abs() <= (0.01 * r).max(2.0),
                "{rate} Hz, neuron {n}: fast {f} vs reference {r}"
            );
        }
    }
}

/// Spike counts of all 256 neurons of chip 2 driven only by a constant input `dc` (A) for
/// `dur_us`: no synaptic breakpoints, so this isolates the soma solvers (exact separable
/// solution below and above the positive-feedback transition, Dormand–Prince inside it).
fn dc_counts(cfg: ChipConfig, dc: f64, dur_us: u64) -> Vec<u64> {
    let mut chip = Chip::new(2, cfg);
    chip.set_bias(bias_id::IF_DC_P, dc).expect("valid bias");
    let mut out = Vec::new();
    chip.run_until(dur_us, &mut out);
    let mut c = vec![0u64; 256];
    for e in out {
        c[usize::from(e.neuron)] += 1;
    }
    c
}

#[test]
fn constant_input_rates_match_the_reference_within_one_percent() {
    // 0.3 nA: ≈70 Hz; 1 nA: ≈170 Hz (mismatch spreads the neurons around these).
    for dc in [0.3e-9, 1e-9] {
        let fast = dc_counts(ChipConfig::default(), dc, 1_000_000);
        let refr = dc_counts(ChipConfig::reference(), dc, 1_000_000);
        let (sf, sr): (u64, u64) = (fast.iter().sum(), refr.iter().sum());
        assert!(
            sr > 256 * 30,
            "{dc} A: the neurons should fire ({sr} spikes)"
        );
        // Measured +0.23 % (0.3 nA) and +0.33 % (1 nA); held to 0.6 %.
        assert!(
            (sf as f64 / sr as f64 - 1.0).abs() < 0.006,
            "{dc} A: population {sf} vs {sr}"
        );
        for n in 0..256 {
            let (f, r) = (fast[n] as f64, refr[n] as f64);
            assert!(
                (f - r).abs() <= (0.01 * r).max(2.0),
                "{dc} A, neuron {n}: fast {f} vs reference {r}"
            );
        }
    }
}
