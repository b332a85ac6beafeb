//! A ~96-neuron network resembling the paper's controller (`docs/reference/controller.md`), for
//! benchmarks and integration tests of the emulator: populations of N = 5, two 5 × 5 arrays,
//! cross inhibition, a winner-take-all motor layer, ≈480 static synapses and 20 plastic ones,
//! driven by tonic goal input, 800 Hz feedback on one bin at a time and an inhibitory goal
//! command. It is built as a list of AER words, so it also exercises the programming path.
//! A test helper, not API: compiled for the crate's unit tests and with the `test-support`
//! feature, which the crate's integration tests and benches enable.
//!
//! Neuron map: G 0-4, F 5-9, R+ 10-34, R− 35-59, D+ 60-64, D− 65-69, Ms 70-74, Mr 75-79,
//! WTA inhibitory 80-84, T 85-89, L 90-95.

use snn_rolls::{AerWord, LtpLatch, StpLatch};

use super::{Stimulus, regular_train};

const G: u8 = 0;
const F: u8 = 5;
const RP: u8 = 10;
const RM: u8 = 35;
const DP: u8 = 60;
const DM: u8 = 65;
const MS: u8 = 70;
const MR: u8 = 75;
const W: u8 = 80;
const T: u8 = 85;
const L: u8 = 90;

/// Number of neurons the network uses (0..96).
pub const USED: usize = 96;

/// The AER words of one non-plastic synapse pre → post with integer weight ±1..±4
/// (NCSRobotLib convention: |w| = 1..4 ↦ (W0, W1) = (0,0), (1,0), (0,1), (1,1)).
pub fn stp_words(pre: u8, post: u8, w: i8) -> Vec<AerWord> {
    let m = w.unsigned_abs();
    let latch = |latch, value| AerWord::StpLatch {
        latch,
        value,
        pre,
        post,
    };
    vec![
        latch(StpLatch::Exc, w > 0),
        latch(StpLatch::W0, m == 2 || m == 4),
        latch(StpLatch::W1, m >= 3),
        latch(StpLatch::Connect, w != 0),
    ]
}

/// (pre, post, weight) of every static synapse of the network.
pub fn static_synapses() -> Vec<(u8, u8, i8)> {
    let mut v = Vec::new();
    for g in 0..5u8 {
        for f in 0..5u8 {
            let k = g * 5 + f;
            v.push((G + g, RP + k, 2));
            v.push((F + f, RP + k, 2));
            v.push((G + g, RM + k, 2));
            v.push((F + f, RM + k, 2));
            v.push((RP + k, DP + g, 3));
            v.push((RM + k, DM + f, 3));
            v.push((RP + k, MS + f, 1));
        }
    }
    for d in 0..5u8 {
        for k in 0..25u8 {
            v.push((DP + d, RM + k, -1));
            v.push((DM + d, RP + k, -1));
        }
    }
    for k in 0..5u8 {
        v.push((MS + k, W + k, 4));
        for j in 0..5u8 {
            if j != k {
                v.push((W + k, MS + j, -4));
            }
        }
        for m in 0..=k {
            v.push((MS + k, MR + m, 4));
        }
        v.push((DP + k, T + k, 2));
        v.push((DM + k, T + k, 2));
        v.push((G + k, L + k, 3));
    }
    v
}

/// (pre, post) of the 20 plastic synapses: goal neurons G[g] onto motor neurons Ms[k], k < 4.
pub fn plastic_synapses() -> Vec<(u8, u8)> {
    (0..5u8)
        .flat_map(|g| (0..4u8).map(move |k| (G + g, MS + k)))
        .collect()
}

/// All programming words of the network (the chip keeps its default biases).
pub fn words() -> Vec<AerWord> {
    let mut w = Vec::new();
    for (pre, post, wt) in static_synapses() {
        w.extend(stp_words(pre, post, wt));
    }
    for (pre, post) in plastic_synapses() {
        w.push(AerWord::LtpLatch {
            latch: LtpLatch::Connect,
            value: true,
            pre,
            post,
        });
    }
    w
}

/// The closed-loop-like input between `t0_us` and `t1_us`: tonic 200 Hz on every goal neuron
/// (row 515), 800 Hz on one feedback neuron (row 515) switching bin every 250 ms, and the goal
/// command: 800 Hz on the inhibitory row 519 of G[g], g switching every 1 s.
pub fn stimuli(t0_us: u64, t1_us: u64) -> Vec<Stimulus> {
    let mut v = Vec::new();
    for g in 0..5u32 {
        v.extend(regular_train(
            super::address(515, u32::from(G) + g),
            200.0,
            0.2 * f64::from(g),
            t0_us,
            t1_us,
        ));
    }
    let mut t = t0_us - t0_us % 250_000;
    while t < t1_us {
        let (a, b) = (t.max(t0_us), (t + 250_000).min(t1_us));
        let bin = ((t / 250_000) % 5) as u32;
        v.extend(regular_train(
            super::address(515, u32::from(F) + bin),
            800.0,
            0.5,
            a,
            b,
        ));
        if t.is_multiple_of(1_000_000) || a == t0_us {
            let g = ((t / 1_000_000) % 5) as u32;
            let e = (t - t % 1_000_000 + 1_000_000).min(t1_us);
            v.extend(regular_train(
                super::address(519, u32::from(G) + g),
                800.0,
                0.3,
                a,
                e,
            ));
        }
        t += 250_000;
    }
    v.sort_unstable();
    v
}
