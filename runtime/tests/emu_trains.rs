//! The event path's fast forms against the per-event path (docs/emulator.md, Numerics):
//! regular stimulus runs queued as one train entry per neuron and row, and a neuron held at
//! the floor whose DPI goes through the pulse ends of a 5 kHz inhibitory train in one step.

use snn_rolls::circuit::I_0;
use snn_runtime::emu::mismatch::ChipMismatch;
use snn_runtime::emu::neuron::{DT, NeuronConsts};
use snn_runtime::emu::{Chip, ChipConfig, OutEvent, Stimulus, regular_train, testnet};

/// The test network's input for `[0, until)` plus a 5 kHz train on inhibitory virtual row
/// 519 of neurons 10-29 from 100 ms on (the learning probe's freeze input), in time order.
fn inputs(until: u64) -> Vec<Stimulus> {
    let mut s = testnet::stimuli(0, until);
    for n in 10..30u32 {
        s.extend(regular_train(519 * 256 + n, 5000.0, 0.0, 100_000, until));
    }
    s.sort_by_key(|x| x.t_us);
    s
}

fn programmed(cfg: ChipConfig) -> Chip {
    let mut chip = Chip::new(2, cfg);
    for w in testnet::words() {
        chip.apply(w).expect("valid testnet word");
    }
    chip
}

fn run_sliced(chip: &mut Chip, until: u64) -> Vec<OutEvent> {
    let mut out = Vec::new();
    let mut t = 0;
    while t < until {
        t += 5_000;
        chip.run_until(t, &mut out);
    }
    out
}

#[test]
fn queued_trains_give_the_same_chip_as_single_events() {
    let until = 300_000;
    let s = inputs(until);
    // In time order, the regular runs of each neuron and row become one queue entry each.
    let mut trains = programmed(ChipConfig::default());
    trains
        .push_stimuli(s.iter().copied())
        .expect("valid stimuli");
    // Latest time first (same order within a time): every input goes in front of the
    // queue, so none extends a train; the delivery order is the same.
    let mut singles = programmed(ChipConfig::default());
    let mut k = s.len();
    while k > 0 {
        let t = s[k - 1].t_us;
        let j = s[..k].partition_point(|x| x.t_us < t);
        singles
            .push_stimuli(s[j..k].iter().copied())
            .expect("valid stimuli");
        k = j;
    }
    let (a, b) = (
        run_sliced(&mut trains, until),
        run_sliced(&mut singles, until),
    );
    assert!(a.len() > 1000, "the network fires ({} spikes)", a.len());
    assert_eq!(a, b);
    for n in 0..=255u8 {
        let (x, y) = (trains.neuron_state(n), singles.neuron_state(n));
        assert_eq!(
            (x.tick(), x.i_mem(), x.steps()),
            (y.tick(), y.i_mem(), y.steps()),
            "neuron {n}"
        );
        // A late train's ended pulses are summed in closed form, single events one by one:
        // the synaptic currents agree to rounding.
        for j in 0..5 {
            let (p, q) = (x.dpis()[j].current(), y.dpis()[j].current());
            assert!(
                (p - q).abs() <= 1e-12 * q.abs(),
                "neuron {n} dpi {j}: {p} {q}"
            );
        }
    }
}

#[test]
fn a_pinned_neuron_sums_a_5khz_inhibitory_train_exactly() {
    // Neuron 40 of chip 2 (default mismatch), no other input: at the floor all the time,
    // its inhibitory virtual DPI is the superposition of the 1 ms pulses.
    let seed = 2;
    let mut chip = Chip::new(seed, ChipConfig::default());
    let n = 40u8;
    let addr = 519 * 256 + u32::from(n);
    let train = regular_train(addr, 5000.0, 0.0, 1_000, 60_000);
    chip.push_stimuli(train.iter().copied())
        .expect("valid stimuli");
    let mut out = Vec::new();
    for until in [20_000u64, 33_330, 45_000, 58_770] {
        chip.run_until(until, &mut out);
        assert!(out.is_empty());
        let st = chip.neuron_state(n);
        assert_eq!(st.i_mem(), I_0, "held at the floor");
        let mm = ChipMismatch::draw(seed, ChipConfig::default().mismatch);
        let c = NeuronConsts::new(chip.params(), &mm, usize::from(n));
        let (g, tau, w) = (c.gain[4], c.tau_lin[4], c.pulse[4]);
        let e = |ticks: u64| (-(ticks as f64) * DT / tau).exp();
        // From the floor at the first pulse: I = I_0 e^{−t/τ} + Σ_k g I_w (e^{−(T−end_k)} −
        // e^{−(T−start_k)}), each pulse's end clipped to T.
        let t = st.tick();
        let first = train[0].t_us / 10;
        let mut want = I_0 * e(t - first);
        for s in &train {
            let s0 = s.t_us.div_ceil(10);
            if s0 > t {
                break;
            }
            let end = (s0 + w).min(t);
            want += g * c.virt_w[7] * (e(t - end) - e(t - s0));
        }
        let got = st.dpis()[4].current();
        assert!(
            (got / want - 1.0).abs() < 1e-10,
            "at tick {t}: {got:e} vs {want:e}"
        );
        // Far fewer soma steps than pulse ends (one per 20 ticks).
        assert!(st.steps() < (t - first) / 20, "{} steps", st.steps());
    }
}
