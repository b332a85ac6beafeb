//! The plastic array's calcium-gated stop-learning rule (rolls-chip.md §3.5) on the emulator:
//! correlated pre and post activity potentiates, pre alone does not, too much calcium stops
//! learning, low membrane in the depression calcium window depresses (and nowhere else), frozen
//! learning changes nothing, and the spike-based read-out sees the states.

use snn_rolls::AerWord;
use snn_runtime::emu::{Chip, ChipConfig, MismatchSpec, Stimulus, regular_train};

const POST: u32 = 10;
const PRE: u32 = 3;

/// Drive the post neuron on virtual rows `rows` at 800/200 Hz from 0 and the pre row from
/// 200 ms (so the post's calcium has settled) until 1.2 s; return the final analog weight
/// and the post's calcium at the end.
fn protocol(chip: &mut Chip, post_rows: &[(u32, f64)], pre_hz: f64) -> (f64, f64, usize) {
    for &(row, hz) in post_rows {
        chip.push_stimuli(regular_train(row * 256 + POST, hz, 0.3, 0, 1_200_000))
            .expect("valid");
    }
    if pre_hz > 0.0 {
        chip.push_stimuli(regular_train(
            PRE * 256 + POST,
            pre_hz,
            0.7,
            200_000,
            1_200_000,
        ))
        .expect("valid");
    }
    let mut out = Vec::new();
    chip.run_until(1_200_000, &mut out);
    let post_spikes = out.iter().filter(|e| u32::from(e.neuron) == POST).count();
    (
        chip.plastic_weight(PRE as u8, POST as u8),
        chip.calcium(POST as u8),
        post_spikes,
    )
}

#[test]
fn correlated_pre_and_post_activity_potentiates() {
    let mut chip = Chip::new(1, ChipConfig::default());
    assert!(!chip.plastic_state(PRE as u8, POST as u8));
    let (w, ca, n) = protocol(&mut chip, &[(515, 200.0)], 100.0);
    assert!(n > 80, "post fires ({n} spikes)");
    // Ca ≈ J_Ca r τ_Ca ≈ 1 pA · 95 Hz · 60 ms, inside the potentiation window (3, 13) pA.
    assert!((3e-12..13e-12).contains(&ca), "calcium {ca}");
    assert!(w > 0.9, "weight {w}");
    assert!(chip.plastic_state(PRE as u8, POST as u8));
}

#[test]
fn pre_alone_does_not_potentiate() {
    let mut chip = Chip::new(1, ChipConfig::default());
    let (w, ca, n) = protocol(&mut chip, &[], 100.0);
    assert_eq!(n, 0);
    assert_eq!(ca, 0.0);
    assert_eq!(w, 0.0);
    // Nor does it depress a high synapse: without post calcium the rule is off.
    let mut chip = Chip::new(1, ChipConfig::default());
    chip.apply(AerWord::LtpState {
        high: true,
        pre: PRE as u8,
        post: POST as u8,
    })
    .expect("valid");
    let (w, _, _) = protocol(&mut chip, &[], 100.0);
    assert_eq!(w, 1.0);
}

#[test]
fn too_much_calcium_stops_learning() {
    let mut chip = Chip::new(1, ChipConfig::default());
    let (w, ca, n) = protocol(&mut chip, &[(515, 800.0), (514, 800.0)], 100.0);
    assert!(n > 250, "post fires fast ({n} spikes)");
    assert!(ca > 13e-12, "calcium {ca} above θ3");
    assert_eq!(w, 0.0, "no potentiation above θ3");
}

#[test]
fn frozen_learning_changes_nothing() {
    let mut chip = Chip::new(1, ChipConfig::default());
    chip.set_learning(false);
    chip.apply(AerWord::LtpState {
        high: true,
        pre: 4,
        post: POST as u8,
    })
    .expect("valid");
    let before: Vec<f64> = (0..8).map(|p| chip.plastic_weight(p, POST as u8)).collect();
    let (w, _, n) = protocol(&mut chip, &[(515, 200.0)], 100.0);
    assert!(n > 80);
    assert_eq!(w, 0.0);
    let after: Vec<f64> = (0..8).map(|p| chip.plastic_weight(p, POST as u8)).collect();
    assert_eq!(before, after);
    // Resuming learning with the same protocol potentiates.
    chip.set_learning(true);
    let (w, _, _) = {
        let t0 = chip.now_us();
        chip.push_stimuli(regular_train(
            515 * 256 + POST,
            200.0,
            0.3,
            t0,
            t0 + 1_200_000,
        ))
        .expect("valid");
        chip.push_stimuli(regular_train(
            PRE * 256 + POST,
            100.0,
            0.7,
            t0 + 200_000,
            t0 + 1_200_000,
        ))
        .expect("valid");
        let mut out = Vec::new();
        chip.run_until(t0 + 1_200_000, &mut out);
        (chip.plastic_weight(PRE as u8, POST as u8), 0.0, 0)
    };
    assert!(w > 0.9, "{w}");
}

#[test]
fn spike_based_read_out_matches_the_debug_read_out() {
    let mut chip = Chip::new(2, ChipConfig::default());
    let high = [(5u8, 1u8), (5, 7), (5, 200), (9, 3)];
    for &(pre, post) in &high {
        chip.apply(AerWord::LtpState {
            high: true,
            pre,
            post,
        })
        .expect("valid");
    }
    let rows = chip
        .read_plastic_by_spikes(&[5, 9, 11])
        .expect("read-out runs");
    for (k, &row) in [5u8, 9, 11].iter().enumerate() {
        for post in 0..=255u8 {
            assert_eq!(
                rows[k][usize::from(post)],
                chip.plastic_state(row, post),
                "row {row} post {post}"
            );
            assert_eq!(rows[k][usize::from(post)], high.contains(&(row, post)));
        }
    }
    // The read-out restored the biases and left learning on.
    assert!(chip.learning());
    assert_eq!(chip.biases(), Chip::new(2, ChipConfig::default()).biases());
}

/// Drive the post on row 515 at `drive_hz` for `dur_us`; from 300 ms on (calcium settled), send
/// one pre spike into the plastic synapse (PRE, POST) 200 µs after every post spike, i.e. inside
/// the post's 2 ms refractory period, where I_mem is held at I_reset < θ_mem (low membrane).
/// Returns the weight at the end, the post's calcium range at the pre spikes and the number of
/// pre spikes sent.
fn pre_after_post(chip: &mut Chip, drive_hz: f64, dur_us: u64) -> (f64, (f64, f64), usize) {
    chip.push_stimuli(regular_train(515 * 256 + POST, drive_hz, 0.3, 0, dur_us))
        .expect("valid");
    let mut out = Vec::new();
    let (mut lo, mut hi, mut sent) = (f64::INFINITY, 0.0f64, 0);
    let mut seen = 0;
    let mut now = 0;
    while now < dur_us {
        now += 100;
        chip.run_until(now, &mut out);
        for e in &out[seen..] {
            if u32::from(e.neuron) == POST && e.t_us >= 300_000 {
                let t = e.t_us.max(now) + 200;
                if t < dur_us {
                    chip.push_stimulus(Stimulus {
                        t_us: t,
                        addr: PRE * 256 + POST,
                    })
                    .expect("in the future");
                    sent += 1;
                }
            }
        }
        seen = out.len();
        // The calcium the rule sees at a pre spike: just after the post spike that caused it.
        if sent > 0 && out.last().is_some_and(|e| now - e.t_us.min(now) <= 300) {
            let ca = chip.calcium(POST as u8);
            lo = lo.min(ca);
            hi = hi.max(ca);
        }
    }
    (chip.plastic_weight(PRE as u8, POST as u8), (lo, hi), sent)
}

/// A chip without mismatch (so the calcium window is the nominal θ1 = 3 pA, θ2 = 4 pA) with
/// the synapse (PRE, POST) potentiated.
fn potentiated_ideal_chip(reference: bool) -> Chip {
    let base = if reference {
        ChipConfig::reference()
    } else {
        ChipConfig::default()
    };
    let mut chip = Chip::new(
        1,
        ChipConfig {
            mismatch: MismatchSpec::none(),
            ..base
        },
    );
    chip.apply(AerWord::LtpState {
        high: true,
        pre: PRE as u8,
        post: POST as u8,
    })
    .expect("valid");
    assert!(chip.plastic_state(PRE as u8, POST as u8));
    chip
}

#[test]
fn low_membrane_in_the_depression_window_depresses_to_low() {
    for reference in [false, true] {
        let mut chip = potentiated_ideal_chip(reference);
        // 100 Hz on row 515 makes the post fire at ≈45 Hz: Ca ≈ J_Ca/(1 − e^{−T/τ_Ca})
        // ≈ 3.4-3.6 pA just after its spikes, inside (θ1, θ2) = (3, 4) pA.
        let (w, (lo, hi), sent) = pre_after_post(&mut chip, 100.0, 1_200_000);
        assert!(
            lo > 3e-12 && hi < 4e-12,
            "calcium {lo:e}..{hi:e} in the window"
        );
        // Δ− = 0.1 per pre spike against a drift of +α·20 ms ≈ 0.02: below θ_w = 0.5 after
        // ≈6 spikes, then the drift −β takes it to 0 within 0.5 s.
        assert!(sent > 30, "{sent} pre spikes");
        assert_eq!(
            w, 0.0,
            "reference {reference}: depressed and drifted to low"
        );
        assert!(!chip.plastic_state(PRE as u8, POST as u8));
        // It stays low without further input (the drift holds it at 0).
        let mut out = Vec::new();
        chip.run_until(2_000_000, &mut out);
        assert_eq!(chip.plastic_weight(PRE as u8, POST as u8), 0.0);
    }
}

#[test]
fn low_membrane_outside_the_depression_window_does_not_depress() {
    for reference in [false, true] {
        // 80 Hz in: post ≈35 Hz, Ca < θ1. 130 Hz in: post ≈58 Hz, θ2 < Ca < θ3 (the
        // potentiation window, but the membrane is low: neither jump applies).
        for (drive, below) in [(80.0, true), (130.0, false)] {
            let mut chip = potentiated_ideal_chip(reference);
            let (w, (lo, hi), sent) = pre_after_post(&mut chip, drive, 1_200_000);
            assert!(sent > 25, "{sent} pre spikes");
            if below {
                assert!(hi < 3e-12, "calcium {hi:e} below θ1");
            } else {
                assert!(
                    lo > 4e-12 && hi < 13e-12,
                    "calcium {lo:e}..{hi:e} in (θ2, θ3)"
                );
            }
            assert_eq!(w, 1.0, "{drive} Hz, reference {reference}: stays high");
            assert!(chip.plastic_state(PRE as u8, POST as u8));
        }
    }
}
