//! The measurement behind `MISMATCH_MARGIN` (`docs/rates.md`): every neuron's firing threshold
//! on row 0 of chips 1-20 (bisection, 8 runs per chip), relative to the rate model's nominal
//! one, with its spread over all chips (on standard error; about a minute).
//!
//! ```sh
//! cargo run --release -p snn-runtime --example survey_thresholds
//! ```
#![allow(clippy::print_stderr)]

// The emulation helpers of the rate-model test, compiled here without its tests.
#[allow(dead_code)]
#[path = "../tests/rate_model.rs"]
mod rate_model;

fn main() {
    let m = rate_model::model();
    let nominal = rate_model::model_threshold(&m, 0);
    let mut all: Vec<f64> = Vec::new();
    for seed in 1..=20u64 {
        let (mut lo, mut hi) = (vec![0.5 * nominal; 256], vec![2.0 * nominal; 256]);
        for _ in 0..8 {
            let mid: Vec<f64> = lo.iter().zip(&hi).map(|(a, b)| (a + b) / 2.0).collect();
            let r = rate_model::emulate_chip(seed, 0, &mid);
            for n in 0..256 {
                if r[n] > 0.0 {
                    hi[n] = mid[n];
                } else {
                    lo[n] = mid[n];
                }
            }
        }
        let ratios: Vec<f64> = hi.iter().map(|h| h / nominal).collect();
        let min = ratios.iter().copied().fold(f64::INFINITY, f64::min);
        let max = ratios.iter().copied().fold(0.0, f64::max);
        eprintln!("chip {seed}: threshold / nominal in {min:.3} .. {max:.3}");
        all.extend(ratios);
    }
    all.sort_by(f64::total_cmp);
    let q = |p: f64| all[((all.len() - 1) as f64 * p).round() as usize];
    eprintln!(
        "nominal {nominal:.1} Hz; all: min {:.3} p1 {:.3} p50 {:.3} p99 {:.3} max {:.3}",
        q(0.0),
        q(0.01),
        q(0.5),
        q(0.99),
        q(1.0)
    );
    for x in [1.25, 1.5] {
        let above = all.iter().filter(|&&r| r > x).count();
        eprintln!(
            "threshold above {x} x nominal: {above} of {} neurons ({:.1} %)",
            all.len(),
            100.0 * above as f64 / all.len() as f64
        );
    }
    for x in [0.75, 0.66] {
        let below = all.iter().filter(|&&r| r < x).count();
        eprintln!(
            "threshold below {x} x nominal: {below} of {} neurons ({:.1} %)",
            all.len(),
            100.0 * below as f64 / all.len() as f64
        );
    }
}
