//! Binary and text formats: exact round trips, located errors, corruption always rejected.

mod common;

use proptest::prelude::*;
use snn_rolls::binary::{self, BinaryError};
use snn_rolls::text;
use snn_rolls::{BiasOrigin, ChipImage, LTP_CONNECT, LTP_HIGH, PopShape, PopulationMap, stp_bits};
use snn_rolls::{StpLevel, TauSelect};

/// blake3 of the sample image's `.rolls` bytes. If this changes, the binary output changed:
/// check that the change is intended and update the hash in the same commit.
const SAMPLE_DIGEST: &str = "973165d5adefc75d7ba3342801f7c96cfccb1493933b6ced5db830cbd8a7746d";

fn bytes_of(img: &ChipImage) -> Vec<u8> {
    match binary::encode(img) {
        Ok(b) => b,
        Err(e) => panic!("sample must encode: {e}"),
    }
}

#[test]
fn binary_round_trips_exactly_and_deterministically() {
    let img = common::sample();
    let a = bytes_of(&img);
    let b = bytes_of(&common::sample());
    assert_eq!(a, b, "same image, same bytes");
    let back = binary::decode(&a);
    assert_eq!(back.as_ref(), Ok(&img));
    assert_eq!(back.map(|i| bytes_of(&i)), Ok(a.clone()));
    assert_eq!(binary::digest(&a), SAMPLE_DIGEST);
}

fn err_of(b: &[u8]) -> BinaryError {
    match binary::decode(b) {
        Ok(_) => panic!("corrupt input accepted"),
        Err(e) => e,
    }
}

#[test]
fn bad_files_give_one_located_error() {
    let good = bytes_of(&common::sample());
    assert_eq!(
        err_of(&good[..10]).to_string(),
        "byte 10: file truncated: 10 bytes, the header alone has 16"
    );
    let n = good.len();
    assert_eq!(
        err_of(&good[..n - 1]).to_string(),
        format!(
            "byte {}: file truncated: {} bytes, the header says {n}",
            n - 1,
            n - 1
        )
    );
    let mut magic = good.clone();
    magic[3] = b'x';
    assert_eq!(
        err_of(&magic).to_string(),
        "byte 3: wrong magic: not a ROLLS image (expected \"ROLLSIMG\")"
    );
    let mut version = good.clone();
    version[8] = 9;
    assert_eq!(
        err_of(&version).to_string(),
        "byte 8: unknown format version 9 (this build reads version 2)"
    );
    // Section 4 (`stp`) entry: length field at 16 + 3*16 + 8.
    let mut length = good.clone();
    length[16 + 48 + 8] ^= 1;
    let e = err_of(&length);
    assert!(
        e.kind.to_string().contains("section `stp`")
            || e.kind.to_string().contains("section `ltp`"),
        "{e}"
    );
    // A flipped bit inside the biases payload.
    let biases_at =
        u32::from_le_bytes([good[16 + 20], good[16 + 21], good[16 + 22], good[16 + 23]]);
    let mut flip = good.clone();
    flip[biases_at as usize + 5] ^= 0x10;
    let e = err_of(&flip);
    assert_eq!(e.offset, biases_at as usize);
    assert!(e.kind.to_string().starts_with("section `biases`"), "{e}");
    assert!(e.kind.to_string().contains("checksum mismatch"), "{e}");
    let mut trailer = good.clone();
    trailer[n - 2] ^= 0x80;
    assert_eq!(
        err_of(&trailer).to_string(),
        format!(
            "byte {}: file checksum mismatch, the file is corrupt",
            n - 4
        )
    );
    let mut longer = good.clone();
    longer.push(0);
    assert!(
        err_of(&longer)
            .kind
            .to_string()
            .contains("unexpected bytes after the end")
    );
}

#[test]
fn every_truncation_and_every_header_bit_flip_is_rejected() {
    let good = bytes_of(&common::sample());
    for len in 0..good.len() {
        assert!(
            binary::decode(&good[..len]).is_err(),
            "prefix {len} accepted"
        );
    }
    let header = 16 + 6 * 16;
    for i in (0..header).chain(good.len() - 4..good.len()) {
        for bit in 0..8 {
            let mut b = good.clone();
            b[i] ^= 1 << bit;
            assert!(
                binary::decode(&b).is_err(),
                "flip byte {i} bit {bit} accepted"
            );
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn random_corruptions_are_rejected(
        edits in prop::collection::vec((any::<prop::sample::Index>(), 1u8..=255), 1..6)
    ) {
        let good = bytes_of(&common::sample());
        let mut b = good.clone();
        for (at, x) in &edits {
            b[at.index(good.len())] ^= x;
        }
        if b != good {
            prop_assert!(binary::decode(&b).is_err());
        }
    }
}

proptest! {
    // Each case encodes, decodes and re-encodes two 64 KiB matrices in both formats.
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn random_images_round_trip_in_both_formats(img in arb_image()) {
        let bytes = bytes_of(&img);
        let decoded = binary::decode(&bytes);
        prop_assert_eq!(decoded.as_ref(), Ok(&img));
        let t = text::to_text(&img);
        let back = text::from_text(&t);
        prop_assert_eq!(back.as_ref(), Ok(&img));
        prop_assert_eq!(back.map(|i| text::to_text(&i)), Ok(t));
    }
}

/// Random images: random latches on both arrays, τ1 neurons, populations over random neurons,
/// requested bias currents with arbitrary bits.
fn arb_image() -> impl Strategy<Value = ChipImage> {
    let cells = prop::collection::vec((any::<u8>(), any::<u8>(), -4i8..=4, any::<u8>()), 0..40);
    let pops = prop::collection::vec(1usize..6, 0..4);
    let tau1 = prop::collection::vec(any::<u8>(), 0..10);
    let currents = prop::collection::vec((0usize..65, 0.0f64..1e-6), 0..5);
    (
        cells,
        pops,
        tau1,
        currents,
        any::<u64>(),
        "[a-z\"\\\\ .]{0,8}",
    )
        .prop_map(|(cells, pops, tau1, currents, seed, name)| {
            let mut img = common::sample();
            img.meta.seed = seed;
            img.meta.profile_chip_id = name.clone();
            for (post, pre, level, ltp) in cells {
                let l = StpLevel::from_level(level).unwrap_or_default();
                img.stp.set(post, pre, stp_bits(l, ltp & 8 != 0));
                img.ltp.set(post, pre, ltp & (LTP_CONNECT | LTP_HIGH | 2));
            }
            for n in tau1 {
                img.neurons[usize::from(n)].tau = TauSelect::Alternative;
            }
            let mut next = 100u8;
            for (k, size) in pops.into_iter().enumerate() {
                let phys: Vec<u8> = (0..size as u8).map(|i| next + i).collect();
                next += size as u8;
                for &n in &phys {
                    img.neurons[usize::from(n)].used = true;
                }
                let shape = if size % 2 == 0 {
                    PopShape::D2(2, size as u32 / 2)
                } else {
                    PopShape::D1(size as u32)
                };
                img.meta.populations.push(PopulationMap {
                    name: format!("{name}{k}"),
                    shape,
                    phys,
                    auxiliary: k % 2 == 1,
                });
            }
            for (id, c) in currents {
                img.biases[id].current = c;
                img.biases[id].origin = BiasOrigin::Weights;
            }
            img
        })
}

#[test]
fn text_form_of_the_sample() {
    let img = common::sample();
    let t = text::to_text(&img);
    assert_eq!(text::from_text(&t).as_ref(), Ok(&img));
    insta::assert_snapshot!("sample_text", t);
}

fn text_err(src: &str) -> String {
    match text::from_text(src) {
        Ok(_) => panic!("accepted:\n{src}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn text_errors_point_at_line_and_column() {
    assert_eq!(text_err(""), "1:1: empty input: expected `rolls-image 2`");
    assert_eq!(
        text_err("rolls-image 1\n"),
        "1:13: unknown format version 1 (this build reads 2)"
    );
    assert_eq!(
        text_err("rolls-image 2\n[meta]\nseed x\n"),
        "3:6: expected a seed, found `x`"
    );
    assert_eq!(
        text_err("rolls-image 2\n[routes]\n[meta]\n"),
        "3:1: section `[meta]` is out of order or repeated (order: meta, populations, biases, \
         neurons, non-plastic, plastic, sensors, commands, routes, taps)"
    );
    assert_eq!(
        text_err("rolls-image 2\n[non-plastic]\nsyn pre 3 post 256 connect\n"),
        "3:16: expected a post neuron 0..=255, found `256`"
    );
    assert_eq!(
        text_err("rolls-image 2\n[biases]\n  bias 9 IF_TAU2_N coarse 7\n"),
        "3:10: bias 9 is `IF_TAU1_N`, not `IF_TAU2_N`"
    );
    assert_eq!(
        text_err("rolls-image 2\n[routes]\nroute tonic neuron 4 row 300 rate 10\n"),
        "3:1: routes[0]: row 300 is not a virtual row (512..520)"
    );
    assert_eq!(
        text_err("rolls-image 2\n[meta]\nprofile \"abc\n"),
        "3:9: unterminated string"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn arbitrary_bytes_are_rejected_without_panic(tail in prop::collection::vec(any::<u8>(), 0..300)) {
        let mut b = binary::MAGIC.to_vec();
        b.extend_from_slice(&tail);
        prop_assert!(binary::decode(&b).is_err());
        prop_assert!(binary::decode(&tail).is_err());
    }

    #[test]
    fn edited_text_is_parsed_or_rejected_without_panic(
        edits in prop::collection::vec((any::<prop::sample::Index>(), "[ -~\n]{0,3}"), 1..4)
    ) {
        let mut t = text::to_text(&common::sample());
        for (at, s) in &edits {
            let mut i = at.index(t.len());
            while !t.is_char_boundary(i) {
                i -= 1;
            }
            let end = (i + s.len()).min(t.len());
            let end = (end..=t.len()).find(|&e| t.is_char_boundary(e)).unwrap_or(t.len());
            t.replace_range(i..end, s);
        }
        match text::from_text(&t) {
            Ok(img) => prop_assert!(img.validate().is_ok()),
            Err(e) => prop_assert!(e.line >= 1 && e.col >= 1),
        }
    }
}
