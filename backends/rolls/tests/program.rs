//! The AER programming stream of an image: hand-derived words, round trips, replay.

mod common;

use proptest::prelude::*;
use snn_rolls::AerWord;
use snn_rolls::program::{self, ProgramError};
use snn_rolls::{ChipImage, LTP_CONNECT, LTP_HIGH, stp_bits};
use snn_rolls::{StpLevel, TauSelect};

fn raw(img: &ChipImage) -> Vec<u32> {
    match program::encode_raw(img) {
        Ok(w) => w,
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn small_network_stream_matches_hand_derived_words() {
    let mut img = ChipImage::new();
    // Non-plastic 3 -> 9 at level +2 = connect, exc, w0; plastic 1 -> 2 connected and high.
    img.stp.set(
        9,
        3,
        stp_bits(StpLevel::from_level(2).unwrap_or_default(), false),
    );
    img.ltp.set(2, 1, LTP_CONNECT | LTP_HIGH);
    img.neurons[255].tau = TauSelect::Alternative;
    let w = raw(&img);
    assert_eq!(w.len(), 67 + 3 + 3 + 1 + 1);
    // Bias 0 IF_RST_N: 0.5 pA -> coarse 7 (bit-reversed 7) fine 9, high, normal, n, on:
    // bits23 = 7<<12 | 9<<4 | 0b1111 = 28831; word = 2^31 | 28831<<7 | id 0.
    assert_eq!(w[0], (1 << 31) | (28_831 << 7));
    assert!(w[..67].iter().all(|x| x >> 31 == 1));
    let tail = &w[67..];
    assert_eq!(
        tail,
        &[
            1_249_282,                                // all neurons on τ2 (assert)
            1_249_283,                                // de-assert
            1_249_026 + 255,                          // neuron 255 on τ1
            133_632 + 65_536 + 3 * 256 + 9,           // STP connect=1
            133_632 + (2 + 1) * 65_536 + 3 * 256 + 9, // STP exc=1
            133_632 + (4 + 1) * 65_536 + 3 * 256 + 9, // STP w0=1
            788_992 + 65_536 + 256 + 2,               // LTP connect=1
            1_051_136 + 65_536 + 256 + 2,             // LTP state high
        ]
    );
    assert_eq!(program::decode_raw(&w), Ok(img.hardware_only()));
}

#[test]
fn sample_round_trips_through_aer_and_replay() {
    let img = common::sample();
    let words = program::encode(&img).unwrap_or_default();
    assert_eq!(program::decode(&words), Ok(img.hardware_only()));
    assert_eq!(program::replay(&img), Ok(img.clone()));
    // A hardware-only image keeps the requested currents out: they become code currents.
    let hw = img.hardware_only();
    assert!(hw.routes.is_empty() && hw.meta.populations.is_empty());
    assert_eq!(hw.neurons_used(), 0);
}

#[test]
fn stimuli_and_unmapped_words_are_rejected_with_their_index() {
    let e = program::decode_raw(&[1_249_282, 515 * 256 + 7]);
    assert_eq!(
        e.err().map(|e| e.to_string()),
        Some("AER word 1: `stim row=515 n=7` is a stimulus, not a programming word".into())
    );
    let e = program::decode_raw(&[1_249_282, 1_249_283, 1_249_540]);
    assert!(
        matches!(e, Err(ProgramError::Word(ref d)) if d.index == 2),
        "{e:?}"
    );
    // Clearing writes and monitor words are accepted; later words win.
    let words = [
        AerWord::StpLatch {
            latch: snn_rolls::StpLatch::Connect,
            value: true,
            pre: 1,
            post: 2,
        },
        AerWord::MonitorMembrane { neuron: 2 },
        AerWord::StpLatch {
            latch: snn_rolls::StpLatch::Connect,
            value: false,
            pre: 1,
            post: 2,
        },
    ];
    assert_eq!(
        program::decode(&words),
        Ok(ChipImage::new().hardware_only())
    );
}

#[test]
fn listing_shows_index_word_and_meaning() {
    let mut img = ChipImage::new();
    img.neurons[4].tau = TauSelect::Alternative;
    let words = program::encode(&img).unwrap_or_default();
    let text = program::listing(&words);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 70);
    assert_eq!(lines[69], "    69  0x00130f06  tau1 n=4");
    assert_eq!(
        lines[0],
        "     0  0x80384f80  bias 0 IF_RST_N c=7 f=9 high normal n on"
    );
}

#[test]
fn raw_streams_travel_as_little_endian_bytes() {
    let words = raw(&common::sample());
    let bytes = program::to_bytes(&words);
    assert_eq!(bytes.len(), 4 * words.len());
    assert_eq!(bytes[..4], words[0].to_le_bytes());
    assert_eq!(program::from_bytes(&bytes), Ok(words));
    let e = program::from_bytes(&bytes[..9])
        .err()
        .map(|e| e.to_string());
    assert_eq!(
        e.as_deref(),
        Some("byte 8: AER stream of 9 bytes ends inside a word (words are 4 bytes)")
    );
}

proptest! {
    #[test]
    fn arbitrary_raw_streams_never_panic(words in prop::collection::vec(any::<u32>(), 0..64)) {
        let _ = program::decode_raw(&words);
    }
}
