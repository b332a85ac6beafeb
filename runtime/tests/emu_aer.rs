//! Programming the emulator through AER words (typed and raw) gives the same behaviour as
//! the low-level API, and a full bias image through bias words reproduces the defaults.

use snn_rolls::bias::{self, BIASES};
use snn_rolls::circuit::{PhysicalParams, quantise};
use snn_rolls::{AerWord, BiasCode, LtpLatch, StpLatch};
use snn_runtime::emu::{Chip, ChipConfig, OutEvent, testnet};

fn run(mut chip: Chip) -> Vec<OutEvent> {
    chip.push_stimuli(testnet::stimuli(0, 600_000))
        .expect("valid");
    let mut out = Vec::new();
    chip.run_until(600_000, &mut out);
    out
}

fn low_level() -> Chip {
    let mut chip = Chip::new(5, ChipConfig::default());
    for (pre, post, w) in testnet::static_synapses() {
        let m = w.unsigned_abs();
        chip.write_stp_latch(StpLatch::Exc, w > 0, pre, post);
        chip.write_stp_latch(StpLatch::W0, m == 2 || m == 4, pre, post);
        chip.write_stp_latch(StpLatch::W1, m >= 3, pre, post);
        chip.write_stp_latch(StpLatch::Connect, true, pre, post);
    }
    for (pre, post) in testnet::plastic_synapses() {
        chip.write_ltp_latch(LtpLatch::Connect, true, pre, post);
    }
    chip
}

#[test]
fn typed_raw_and_low_level_programming_agree() {
    let words = testnet::words();
    assert!(words.len() > 1500);
    let mut typed = Chip::new(5, ChipConfig::default());
    let mut raw = Chip::new(5, ChipConfig::default());
    for w in &words {
        typed.apply(*w).expect("valid word");
        raw.apply_raw(w.encode().expect("encodable"))
            .expect("decodes");
    }
    let a = run(low_level());
    assert!(a.len() > 1000, "the network is active ({} spikes)", a.len());
    assert_eq!(a, run(typed));
    assert_eq!(a, run(raw));
    // Without the recurrent latches the behaviour differs: the words matter.
    assert_ne!(a, run(Chip::new(5, ChipConfig::default())));
}

fn bias_words(currents: &[f64; bias::BIAS_COUNT]) -> Vec<AerWord> {
    BIASES
        .iter()
        .filter(|b| !bias::is_special(b.id))
        .map(|b| {
            let (coarse, fine) = bias::best_code(currents[usize::from(b.id)]).expect("valid");
            AerWord::Bias {
                id: b.id,
                code: BiasCode {
                    coarse,
                    fine,
                    high: true,
                    ntype: b.is_ntype(),
                    cascode: false,
                    enable: true,
                },
            }
        })
        .collect()
}

#[test]
fn a_default_bias_image_reproduces_the_default_chip() {
    let q = quantise(&PhysicalParams::default().to_biases());
    let mut chip = low_level();
    for w in bias_words(&q) {
        chip.apply(w).expect("valid bias word");
    }
    assert_eq!(chip.params(), &PhysicalParams::default());
    let (a, b) = (run(chip), run(low_level()));
    let first = a.iter().zip(&b).position(|(x, y)| x != y);
    assert!(
        a == b,
        "{} vs {} spikes, first difference at {first:?}: {:?}",
        a.len(),
        b.len(),
        first.map(|i| (a[i], b[i]))
    );
}

#[test]
fn a_bias_word_changes_behaviour_like_set_bias() {
    let mut by_word = low_level();
    let (coarse, fine) = bias::best_code(30e-12).expect("valid");
    by_word
        .apply(AerWord::Bias {
            id: bias::id::IF_DC_P,
            code: BiasCode {
                coarse,
                fine,
                high: true,
                ntype: false,
                cascode: false,
                enable: true,
            },
        })
        .expect("valid");
    let mut by_api = low_level();
    by_api
        .set_bias(
            bias::id::IF_DC_P,
            bias::code_current(coarse, fine).expect("valid code"),
        )
        .expect("valid");
    let a = run(by_word);
    assert_eq!(a, run(by_api));
    assert_ne!(a, run(low_level()));
}

/// Drive the network through the closed-loop trait in `slice_us` slices.
fn through_trait(slice_us: u64) -> Vec<(u64, u8)> {
    use snn_runtime::SpikingChip;
    let mut chip = low_level();
    let stim: Vec<(u64, u32)> = testnet::stimuli(0, 600_000)
        .iter()
        .map(|s| (s.t_us, s.addr))
        .collect();
    let mut out = Vec::new();
    let mut a = 0;
    while a < 600_000 {
        let b = (a + slice_us).min(600_000);
        let slice: Vec<(u64, u32)> = stim
            .iter()
            .copied()
            .filter(|&(t, _)| t >= a && t < b)
            .collect();
        SpikingChip::advance(&mut chip, b, &slice, &mut out).expect("valid stimuli");
        a = b;
    }
    assert!(SpikingChip::advance(&mut chip, 700_000, &[(0, 0)], &mut out).is_err());
    out
}

#[test]
fn the_closed_loop_trait_drives_the_same_chip() {
    // One slice: exactly the direct run.
    let direct: Vec<(u64, u8)> = run(low_level())
        .iter()
        .map(|e| (e.t_us, e.neuron))
        .collect();
    assert_eq!(through_trait(600_000), direct);
    // 5 ms slices: deterministic, and the same network activity. (A run boundary also bounds
    // the fast integrator's steps, so slicing moves spikes at the tolerance level and this
    // competitive network then diverges spike by spike.)
    let sliced = through_trait(5_000);
    assert_eq!(sliced, through_trait(5_000));
    let (n, m) = (sliced.len() as f64, direct.len() as f64);
    assert!((n / m - 1.0).abs() < 0.01, "{n} vs {m} spikes");
}
