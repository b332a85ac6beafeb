//! Speed of the image formats: binary, text and AER stream, on the small sample image and on a
//! dense image (every cell of both arrays set, the worst case for the text and AER forms).
//! Run: `cargo bench -p snn-rolls --bench image`.

#[path = "../tests/common/mod.rs"]
mod common;

use divan::{Bencher, black_box};
use snn_rolls::{ChipImage, LTP_CONNECT, LTP_HIGH};
use snn_rolls::{binary, program, text};

fn main() {
    divan::main();
}

fn dense() -> ChipImage {
    let mut img = common::sample();
    for post in 0..=255u8 {
        for pre in 0..=255u8 {
            img.stp.set(post, pre, 0b0111);
            img.ltp.set(
                post,
                pre,
                LTP_CONNECT | if pre % 2 == 0 { LTP_HIGH } else { 0 },
            );
        }
    }
    img
}

fn image(name: &str) -> ChipImage {
    if name == "dense" {
        dense()
    } else {
        common::sample()
    }
}

const KINDS: [&str; 2] = ["sample", "dense"];

#[divan::bench(args = KINDS)]
fn binary_encode(b: Bencher, kind: &str) {
    let img = image(kind);
    b.bench(|| binary::encode(black_box(&img)));
}

#[divan::bench(args = KINDS)]
fn binary_decode(b: Bencher, kind: &str) {
    let bytes = binary::encode(&image(kind)).unwrap_or_default();
    b.bench(|| binary::decode(black_box(&bytes)));
}

#[divan::bench(args = KINDS)]
fn text_write(b: Bencher, kind: &str) {
    let img = image(kind);
    b.bench(|| text::to_text(black_box(&img)));
}

#[divan::bench(args = KINDS)]
fn text_parse(b: Bencher, kind: &str) {
    let t = text::to_text(&image(kind));
    b.bench(|| text::from_text(black_box(&t)));
}

#[divan::bench(args = KINDS)]
fn aer_replay(b: Bencher, kind: &str) {
    let img = image(kind);
    b.bench(|| program::replay(black_box(&img)));
}
