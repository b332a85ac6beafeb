//! The weight written on a `plastic` line is what the chip gets: a potentiated plastic synapse
//! of weight `w` drives its target like a static synapse of weight `w` (same unit weights), on
//! an emulated chip without mismatch, with learning off so the synapse stays high.

mod common;

use common::compile_with;
use snn_compiler::{MismatchProfile, PlaceStrategy};
use snn_rolls::program;
use snn_rolls::{ChipImage, RouteSource};
use snn_runtime::emu::{Chip, ChipConfig, MismatchSpec, OutEvent, regular_train};

const SECONDS: f64 = 2.0;

/// One source neuron driven on virtual row 3, one target driven only through `synapse`.
fn source(params: &str, synapse: &str) -> String {
    format!("params {{ {params} }}\npop a[1] {{ tonic 400 Hz row 3; }}\npop b[1];\n{synapse}\n")
}

/// Rate (Hz) of `pop[0]` over the last second of a run of the image's tonic routes.
fn rate(img: &ChipImage, pop: &str) -> f64 {
    let cfg = ChipConfig {
        mismatch: MismatchSpec::none(),
        ..ChipConfig::default()
    };
    let mut chip = Chip::new(1, cfg);
    for w in program::encode(img).expect("an emitted image is valid") {
        chip.apply(w).expect("the image's own words are valid");
    }
    chip.set_learning(false);
    let t1 = (SECONDS * 1e6) as u64;
    let mut stim = Vec::new();
    for r in &img.routes {
        assert_eq!(r.source, RouteSource::Tonic);
        let addr = u32::from(r.row) * 256 + u32::from(r.neuron);
        stim.extend(regular_train(addr, r.rate_hz, 0.5, 0, t1));
    }
    stim.sort_by_key(|s| s.t_us);
    chip.push_stimuli(stim).expect("stimuli in time order");
    let mut out: Vec<OutEvent> = Vec::new();
    chip.run_until(t1, &mut out);
    let map = img
        .meta
        .populations
        .iter()
        .find(|p| p.name == pop)
        .unwrap_or_else(|| panic!("no population {pop}"));
    let from = t1 - 1_000_000;
    out.iter()
        .filter(|e| e.neuron == map.phys[0] && e.t_us >= from)
        .count() as f64
}

fn compile(src: &str) -> ChipImage {
    compile_with(
        src,
        &MismatchProfile::ideal("ideal", 256, 100.0),
        PlaceStrategy::Naive,
    )
}

/// At the default biases, at another unit and plastic time constant, and with a plastic DPI of
/// twice the gain (the compiled current halves): the target's rate through a potentiated
/// plastic synapse is within 10 % of its rate through a static synapse of the same weight, and
/// a larger weight drives it faster. The pulse widths stay at their defaults: the emulator
/// rounds a pulse up to whole 10 µs ticks, which the chip does not.
#[test]
fn a_potentiated_plastic_synapse_drives_its_target_like_a_static_one_of_its_weight() {
    for params in [
        "",
        "weight_unit = 100 nA; tau_syn_plastic = 100 ms;",
        "PDPI_THR_P = 2.84 pA;",
    ] {
        let mut plastic_rates = Vec::new();
        for w in ["+2", "+2.5", "+3", "+4"] {
            let connect = source(params, &format!("connect a -> b one_to_one {w};"));
            let plastic = source(
                params,
                &format!("plastic a -> b one_to_one {w} init high gate always;"),
            );
            let (s, p) = (rate(&compile(&connect), "b"), rate(&compile(&plastic), "b"));
            assert!(
                s > 50.0,
                "{params} {w}: the static synapse drives b ({s} Hz)"
            );
            assert!(
                (p - s).abs() <= 0.1 * s,
                "{params} {w}: b at {p} Hz through the plastic synapse, {s} Hz through the static one"
            );
            plastic_rates.push(p);
        }
        assert!(
            plastic_rates.windows(2).all(|r| r[0] < r[1]),
            "{params}: rates {plastic_rates:?} for +2, +2.5, +3, +4"
        );
    }
}
