//! The ROLLS rate model (`snn_rolls::RollsRates`) against the emulated chip: single neurons of the
//! mismatch-free chip driven by regular trains on each virtual row at a range of rates.

use snn_compiler::{Drive, Polarity, RateModel, TauSelect};
use snn_rolls::RollsRates;
use snn_rolls::circuit::PhysicalParams;
use snn_runtime::emu::mismatch::MismatchSpec;
use snn_runtime::emu::{Chip, ChipConfig, OutEvent, Stimulus, regular_train};

/// Settling time before rates are counted, and the counting window (µs).
const SETTLE_US: u64 = 300_000;
const WINDOW_US: u64 = 2_000_000;

/// One neuron's drive: excitatory virtual `row` at `rate` Hz, plus an optional inhibitory
/// virtual row at a rate.
#[derive(Clone, Copy, Debug)]
struct Case {
    row: u8,
    rate: f64,
    inh: Option<(u8, f64)>,
}

impl Case {
    fn drives(self) -> Vec<Drive> {
        let mut d = vec![Drive::Virtual {
            polarity: Polarity::Exc,
            row: self.row,
            rate_hz: self.rate,
        }];
        if let Some((row, rate_hz)) = self.inh {
            d.push(Drive::Virtual {
                polarity: Polarity::Inh,
                row,
                rate_hz,
            });
        }
        d
    }
}

/// Emulated rate (Hz) of each case, one neuron per case, on the mismatch-free chip.
fn emulate(cases: &[Case]) -> Vec<f64> {
    assert!(cases.len() <= 256);
    let cfg = ChipConfig {
        mismatch: MismatchSpec::none(),
        ..ChipConfig::default()
    };
    let mut chip = Chip::new(1, cfg);
    let end = SETTLE_US + WINDOW_US;
    let mut s: Vec<Stimulus> = Vec::new();
    for (n, c) in cases.iter().enumerate() {
        let n = n as u32;
        let row = 512 + u32::from(c.row);
        s.extend(regular_train(row * 256 + n, c.rate, 0.0, 0, end));
        if let Some((r, rate)) = c.inh {
            let row = 516 + u32::from(r);
            s.extend(regular_train(row * 256 + n, rate, 0.37, 0, end));
        }
    }
    measured_rates(&mut chip, s, cases.len())
}

/// Rates from 20 Hz to 2 kHz, log-spaced, `n` of them.
fn rates(n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| 20.0 * 100f64.powf(k as f64 / (n - 1) as f64))
        .collect()
}

pub(crate) fn model() -> RollsRates {
    RollsRates::from_biases(&PhysicalParams::default().to_biases()).expect("default biases")
}

/// The lowest mean input (A) at which the model predicts firing.
fn threshold_input(m: &RollsRates) -> f64 {
    let (mut lo, mut hi) = (0.0, 1e-9);
    for _ in 0..60 {
        let mid = (lo + hi) / 2.0;
        if m.rate_for_input(TauSelect::Default, mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
}

/// 4 rows x 48 rates of excitation alone, and 64 cases of 400 Hz on row 3 against each
/// inhibitory row at 16 rates: the model within max(2 Hz, 6 %) of the emulator and silent
/// exactly when the emulator is, except near threshold (mean input within 0.9-1.15 x the
/// threshold input), where the ripple of the trains makes the emulated neuron fire earlier.
#[test]
fn predicted_rates_match_the_mismatch_free_chip_on_every_row() {
    let m = model();
    let mut cases = Vec::new();
    for row in 0..4u8 {
        for r in rates(48) {
            cases.push(Case {
                row,
                rate: r,
                inh: None,
            });
        }
    }
    for inh_row in 0..4u8 {
        for r in rates(16) {
            cases.push(Case {
                row: 3,
                rate: 400.0,
                inh: Some((inh_row, r)),
            });
        }
    }
    let emu = emulate(&cases);
    let thr = threshold_input(&m);
    let (mut compared, mut silent) = (0, 0);
    for (c, &e) in cases.iter().zip(&emu) {
        let p = m.rate_hz(TauSelect::Default, &c.drives());
        let x = m.mean_input(&c.drives()) / thr;
        if (0.9..1.15).contains(&x) {
            continue;
        }
        assert_eq!(
            p == 0.0,
            e == 0.0,
            "{c:?}: model {p:.1} Hz, emulator {e:.1} Hz"
        );
        if p == 0.0 {
            silent += 1;
        } else {
            compared += 1;
            let tol = (0.06 * e).max(2.0);
            assert!(
                (p - e).abs() <= tol,
                "{c:?}: model {p:.1} Hz, emulator {e:.1} Hz (tolerance {tol:.1})"
            );
        }
    }
    // Both sides of threshold are exercised on every row.
    assert!(
        compared > 100 && silent > 60,
        "{compared} firing, {silent} silent"
    );
    assert_eq!(m.max_rate_hz().round(), 500.0);
}

/// Emulated rates of 256 neurons on chip `seed` (default mismatch), neuron n on excitatory
/// row `row` at `rates[n]`.
#[allow(dead_code)] // the measurement in examples/survey_thresholds.rs
pub(crate) fn emulate_chip(seed: u64, row: u8, rates: &[f64]) -> Vec<f64> {
    let mut chip = Chip::new(seed, ChipConfig::default());
    let end = SETTLE_US + WINDOW_US;
    let mut s: Vec<Stimulus> = Vec::new();
    for (n, &r) in rates.iter().enumerate() {
        let addr = (512 + u32::from(row)) * 256 + n as u32;
        s.extend(regular_train(addr, r, 0.0, 0, end));
    }
    measured_rates(&mut chip, s, rates.len())
}

/// The lowest rate on `row` at which the model predicts firing (bisection).
#[allow(dead_code)] // the measurement in examples/survey_thresholds.rs
pub(crate) fn model_threshold(m: &RollsRates, row: u8) -> f64 {
    let (mut lo, mut hi) = (1.0, 20_000.0);
    for _ in 0..60 {
        let mid = (lo + hi) / 2.0;
        let d = [Drive::Virtual {
            polarity: Polarity::Exc,
            row,
            rate_hz: mid,
        }];
        if m.rate_hz(TauSelect::Default, &d) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
}

/// Runs `chip` on the stimuli `s` for the settling time and the window, and returns the rates
/// (Hz) of neurons `0..n` over the window.
fn measured_rates(chip: &mut Chip, mut s: Vec<Stimulus>, n: usize) -> Vec<f64> {
    let end = SETTLE_US + WINDOW_US;
    s.sort_by_key(|x| x.t_us);
    chip.push_stimuli(s).expect("valid stimuli");
    let mut out: Vec<OutEvent> = Vec::new();
    chip.run_until(end, &mut out);
    let mut counts = vec![0u32; n];
    for e in out.iter().filter(|e| e.t_us >= SETTLE_US) {
        counts[usize::from(e.neuron)] += 1;
    }
    counts
        .iter()
        .map(|&k| f64::from(k) / (WINDOW_US as f64 * 1e-6))
        .collect()
}
