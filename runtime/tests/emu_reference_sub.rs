//! The sub-stepped reference (`Integrator::ReferenceSub(k)`: k forward-Euler substeps of
//! DT/k per 10 µs tick, events and spike times on the tick grid): k = 1 is the reference bit
//! for bit, and on regular input the rates converge with k (a convergence study of the
//! reference's own first-order error, against which the fast integrator is measured).

use snn_runtime::emu::{Chip, ChipConfig, OutEvent, regular_train, testnet};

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
    assert!(
        ea.len() > 1000,
        "the network should fire ({} spikes)",
        ea.len()
    );
    assert_eq!(ea, eb, "the same spikes at the same ticks");
    assert_eq!(a.soma_steps(), b.soma_steps());
    for n in 0..=255u8 {
        let (x, y) = (a.neuron_state(n), b.neuron_state(n));
        assert_eq!(x.tick(), y.tick(), "neuron {n}");
        assert_eq!(x.free_tick(), y.free_tick(), "neuron {n}");
        assert_eq!(
            x.i_mem().to_bits(),
            y.i_mem().to_bits(),
            "neuron {n}: I_mem"
        );
        assert_eq!(
            x.i_ahp().to_bits(),
            y.i_ahp().to_bits(),
            "neuron {n}: adaptation"
        );
        assert_eq!(x.ca().to_bits(), y.ca().to_bits(), "neuron {n}: calcium");
        for k in 0..5 {
            assert_eq!(
                x.dpis()[k].current().to_bits(),
                y.dpis()[k].current().to_bits(),
                "neuron {n}, DPI {k}"
            );
            assert_eq!(
                x.dpis()[k].pulses(),
                y.dpis()[k].pulses(),
                "neuron {n}, DPI {k}"
            );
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

/// Spikes of neurons 0..12 of chip 2 (mismatch), each on row 515 at `rate` Hz, phases apart.
fn population(cfg: ChipConfig, rate: f64, dur_us: u64) -> usize {
    let mut chip = Chip::new(2, cfg);
    let ph = snn_runtime::emu::mismatch::uniform_stream(2, 77, 12);
    for n in 0..12u32 {
        chip.push_stimuli(regular_train(
            515 * 256 + n,
            rate,
            ph[n as usize],
            0,
            dur_us,
        ))
        .expect("valid");
    }
    let mut out = Vec::new();
    chip.run_until(dur_us, &mut out);
    out.len()
}

/// On regular input the reference's rate converges with k, from below, at first order (each
/// doubling of k about halves the distance to the limit); the fast integrator's rate is that
/// limit, not the one-step reference's. Measured (12 neurons of chip 2, 4 s): at 200 Hz input
/// k = 1, 2, 4, 8 give 4710, 4718, 4719, 4721 spikes, fast 4723; at 800 Hz 11138, 11161,
/// 11174, 11180, fast 11186 (first-order extrapolation `2 r8 − r4`: 4723 and 11186). So the
/// fast path's bias against the one-step reference (+0.28 % and +0.43 % here) is the
/// reference's own Euler error. (10 s, k up to 16, at 100/200/400/800 Hz: 5954/11804/19267/
/// 27877 spikes at k = 1, 5960/11829/19327/27995 at k = 16, fast 5960/11829/19330/28002.)
#[test]
fn substeps_converge_to_the_fast_rate() {
    let dur = 4_000_000;
    for rate in [200.0, 800.0] {
        let r: Vec<f64> = [1, 2, 4, 8]
            .iter()
            .map(|&k| population(ChipConfig::reference_sub(k), rate, dur) as f64)
            .collect();
        let f = population(ChipConfig::default(), rate, dur) as f64;
        let msg = format!("{rate} Hz: reference at k = 1, 2, 4, 8: {r:?} spikes; fast {f}");
        // Monotone from below, and the increments shrink.
        assert!(r[0] < r[1] && r[1] <= r[2] && r[2] <= r[3], "{msg}");
        assert!(
            r[2] - r[1] < r[1] - r[0] && r[3] - r[2] < r[1] - r[0],
            "{msg}"
        );
        // The first-order limit: the one-step reference is 0.28 % and 0.43 % below it, the
        // fast path within 0.01 %.
        let limit = 2.0 * r[3] - r[2];
        assert!(r[0] < limit * (1.0 - 0.0015), "{msg}");
        assert!((f - limit).abs() < 0.001 * limit, "{msg}");
        assert!((f - r[3]).abs() < (f - r[0]).abs(), "{msg}");
    }
}
