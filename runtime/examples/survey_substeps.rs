//! The single-neuron transfer table of `docs/emulator.md`: chip 1 without mismatch, regular
//! input on row 515 for 20 s, the output rate (Hz) of the sub-stepped reference at
//! k = 1, 2, 4, 8, 16 substeps and of the fast integrator, one markdown row per input rate
//! (on standard error).
//!
//! ```sh
//! cargo run --release -p snn-runtime --example survey_substeps
//! ```
#![allow(clippy::print_stderr)]

use snn_runtime::emu::{Chip, ChipConfig, MismatchSpec, regular_train};

fn main() {
    let dur = 20_000_000;
    let one = |cfg: ChipConfig, rate: f64| {
        let mut chip = Chip::new(
            1,
            ChipConfig {
                mismatch: MismatchSpec::none(),
                ..cfg
            },
        );
        chip.push_stimuli(regular_train(515 * 256, rate, 0.0, 0, dur))
            .expect("valid");
        let mut out = Vec::new();
        chip.run_until(dur, &mut out);
        out.len() as f64 / (dur as f64 * 1e-6)
    };
    for rate in [50.0, 100.0, 200.0, 400.0, 800.0] {
        let r: Vec<String> = [1, 2, 4, 8, 16]
            .iter()
            .map(|&k| format!("{:.2}", one(ChipConfig::reference_sub(k), rate)))
            .collect();
        let f = one(ChipConfig::default(), rate);
        eprintln!("| {rate} Hz | {} | {f:.2} |", r.join(" | "));
    }
}
