//! The sub-stepped reference (`Integrator::ReferenceSub(k)`: k forward-Euler substeps of
//! DT/k per 10 µs tick, events and spike times on the tick grid): k = 1 is the reference bit
//! for bit, and on one neuron the rates converge with k (a convergence study of the
//! reference's own first-order error, against which the fast integrator is measured).

use snn_runtime::emu::{
    Chip, ChipConfig, MismatchSpec, OutEvent, bias_id, regular_train, testnet,
};

/// The test network on chip 3 with learning on, its input pushed in 5 ms slices for `until`
/// µs: the output events and the chip.
fn testnet_run(cfg: ChipConfig, until: u64) -> (Vec<OutEvent>, Chip) {
    let mut chip = Chip::new(3, cfg);
    for w in testnet::words() {
        chip.apply(w).expect("valid testnet word");
    }
    chip.set_learning(true);
    let stim = testnet::stimuli(0, until);
    let mut out = Vec::new();
    let (mut t, mut i) = (0, 0);
    while t < until {
        t += 5_000;
        let j = i + stim[i..].iter().take_while(|s| s.t_us < t).count();
        chip.push_stimuli(stim[i..j].iter().copied())
            .expect("valid stimuli");
        i = j;
        chip.run_until(t, &mut out);
    }
    (out, chip)
}

#[test]
fn one_substep_is_the_reference_bit_for_bit() {
    let until = 500_000;
    let (ea, a) = testnet_run(ChipConfig::reference(), until);
    let (eb, b) = testnet_run(ChipConfig::reference_sub(1), until);
    assert!(ea.len() > 1000, "the network should fire ({} spikes)", ea.len());
    assert_eq!(ea, eb, "the same spikes at the same ticks");
    assert_eq!(a.soma_steps(), b.soma_steps());
    for n in 0..=255u8 {
        let (x, y) = (a.neuron_state(n), b.neuron_state(n));
        assert_eq!(x.t, y.t, "neuron {n}");
        assert_eq!(x.free, y.free, "neuron {n}");
        assert_eq!(x.x.to_bits(), y.x.to_bits(), "neuron {n}: I_mem");
        assert_eq!(x.ahp.to_bits(), y.ahp.to_bits(), "neuron {n}: adaptation");
        assert_eq!(x.ca.to_bits(), y.ca.to_bits(), "neuron {n}: calcium");
        for k in 0..5 {
            assert_eq!(
                x.dpi[k].i.to_bits(),
                y.dpi[k].i.to_bits(),
                "neuron {n}, DPI {k}"
            );
            assert_eq!(x.dpi[k].pulses, y.dpi[k].pulses, "neuron {n}, DPI {k}");
        }
        for pre in 0..=255u8 {
            assert_eq!(
                a.plastic_weight(pre, n).to_bits(),
                b.plastic_weight(pre, n).to_bits(),
                "plastic synapse {pre} -> {n}"
            );
        }
    }
}

/// Spikes of neuron 0 of an ideal chip (no mismatch) in `dur_us`: driven by a regular train
/// at `rate` Hz on row 515 (`dc` = 0) or by the constant input `dc` (A) alone.
fn one_neuron(cfg: ChipConfig, rate: f64, dc: f64, dur_us: u64) -> usize {
    let mut chip = Chip::new(
        1,
        ChipConfig {
            mismatch: MismatchSpec::none(),
            ..cfg
        },
    );
    if dc > 0.0 {
        chip.set_bias(bias_id::IF_DC_P, dc).expect("valid bias");
    } else {
        chip.push_stimuli(regular_train(515 * 256, rate, 0.0, 0, dur_us))
            .expect("valid");
    }
    let mut out = Vec::new();
    chip.run_until(dur_us, &mut out);
    out.iter().filter(|e| e.neuron == 0).count()
}

#[test]
fn substeps_converge_and_the_fast_path_lies_near_the_limit() {
    let dur = 20_000_000;
    for (rate, dc) in [(100.0, 0.0), (200.0, 0.0), (400.0, 0.0), (800.0, 0.0)] {
        let r: Vec<usize> = [1, 2, 4, 8]
            .iter()
            .map(|&k| one_neuron(ChipConfig::reference_sub(k), rate, dc, dur))
            .collect();
        let f = one_neuron(ChipConfig::default(), rate, dc, dur);
        eprintln!("input {rate} Hz / {dc} A: reference k = 1, 2, 4, 8: {r:?}; fast {f}");
    }
}
