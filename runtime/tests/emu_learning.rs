//! The plastic array's calcium-gated stop-learning rule (rolls-chip.md §3.5) on the emulator:
//! correlated pre and post activity potentiates, pre alone does not, too much calcium stops
//! learning, frozen learning changes nothing, and the spike-based read-out sees the states.

use snn_rolls::aer::AerWord;
use snn_runtime::emu::{Chip, ChipConfig, regular_train};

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
