//! The AER programming stream of a [`ChipImage`]: the words that would program a real ROLLS,
//! and their decoder. The runtime loads an image by replaying this stream ([`replay`]), the same
//! path as hardware.
//!
//! Stream order ([`encode`]):
//! 1. one bias word per bias, ids 0..=66;
//! 2. `ResetTau2Assert`, `ResetTau2Deassert` (every neuron on τ2), then `SetTau1 n` for each
//!    neuron on τ1, in neuron order;
//! 3. one STP latch write (value 1) per set latch of the non-plastic array, cells in (post, pre)
//!    order, latches in address-map order (connect, exc, w0, w1, broadcast);
//! 4. one LTP latch write (value 1) per set latch of the plastic array, same order;
//! 5. one LTP weight-state write per plastic cell that has any bit set, high or low, so the
//!    initial analog state is defined even for low synapses.
//!
//! The stream assumes a chip whose latches are all cleared (power-up / reset): latches that are
//! 0 in the image are not written. Only the hardware-visible part of an image travels in AER:
//! routes, taps, sensors, commands, requested bias values, used flags and metadata are host-side
//! and travel in the image file (see `image` and `docs/image-format.md`).
//! `decode(encode(img)) == img.hardware_only()` (tests below and in `tests/program.rs`).

use std::fmt::Write as _;

use crate::aer::{self, AerDecodeError, AerWord, LtpLatch, StpLatch};
use crate::bias::BIAS_COUNT;
use crate::circuit::{PhysicalParams, bias_set_hash};
use crate::image::{
    ChipImage, ImageError, ImageItem, ImageProblem, LTP_BROADCAST, LTP_CONNECT, LTP_HIGH,
};
use crate::spec::TauSelect;

/// A word of a programming stream that cannot be applied, located by its index.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ProgramError {
    /// A raw word outside the address map.
    #[error(transparent)]
    Word(#[from] AerDecodeError),
    /// A valid word that has no place in a programming stream (a stimulus).
    #[error("AER word {index}: `{word}` is a stimulus, not a programming word")]
    NotProgramming {
        /// Index in the stream.
        index: usize,
        /// The word.
        word: AerWord,
    },
    /// The image to encode is invalid.
    #[error("invalid image: {0}")]
    Image(#[from] ImageError),
}

/// The programming stream of a valid image, in the order of the module header.
pub fn encode(img: &ChipImage) -> Result<Vec<AerWord>, ProgramError> {
    img.validate()?;
    let mut w = Vec::new();
    for b in &img.biases {
        w.push(AerWord::Bias {
            id: b.id,
            code: b.code,
        });
    }
    w.push(AerWord::ResetTau2Assert);
    w.push(AerWord::ResetTau2Deassert);
    for (neuron, n) in (0u8..=255).zip(&img.neurons) {
        if n.tau == TauSelect::Alternative {
            w.push(AerWord::SetTau1 { neuron });
        }
    }
    for (post, pre, bits) in img.stp.iter_set() {
        for latch in StpLatch::ALL {
            if bits & (1 << latch.index()) != 0 {
                w.push(AerWord::StpLatch {
                    latch,
                    value: true,
                    pre,
                    post,
                });
            }
        }
    }
    for (post, pre, bits) in img.ltp.iter_set() {
        for (latch, bit) in [
            (LtpLatch::Connect, LTP_CONNECT),
            (LtpLatch::Broadcast, LTP_BROADCAST),
        ] {
            if bits & bit != 0 {
                w.push(AerWord::LtpLatch {
                    latch,
                    value: true,
                    pre,
                    post,
                });
            }
        }
    }
    for (post, pre, bits) in img.ltp.iter_set() {
        w.push(AerWord::LtpState {
            high: bits & LTP_HIGH != 0,
            pre,
            post,
        });
    }
    Ok(w)
}

/// The raw 32-bit words of [`encode`].
pub fn encode_raw(img: &ChipImage) -> Result<Vec<u32>, ProgramError> {
    let words = encode(img)?;
    // Every word built by `encode` comes from a validated image, so its fields are in range;
    // an error here would still be reported, never unwrapped.
    aer::encode_words(&words).map_err(|e| {
        ProgramError::Image(ImageError {
            item: ImageItem::AerWord(e.index),
            problem: ImageProblem::Aer(e.error),
        })
    })
}

/// Apply a programming stream to a cleared chip; the result holds the hardware-visible part
/// only (host-side fields are empty, bias `current` is each code's nominal current).
///
/// Later words override earlier ones, like on the chip. Monitor, multiplexer and reset-line
/// words change no image state and are accepted; stimuli are rejected.
pub fn decode(words: &[AerWord]) -> Result<ChipImage, ProgramError> {
    let mut img = ChipImage::new().hardware_only();
    for (index, &word) in words.iter().enumerate() {
        match word {
            AerWord::Stimulus { .. } => return Err(ProgramError::NotProgramming { index, word }),
            AerWord::Bias { .. } => {
                let Some((id, code)) = word.bias_code() else {
                    continue; // `bias_code` is `Some` for every bias word
                };
                // Decoded or typed bias words carry an id; an id beyond 66 cannot be applied.
                let Some(b) = img.biases.get_mut(usize::from(id)) else {
                    return Err(ProgramError::Word(AerDecodeError {
                        index,
                        word: 0,
                        error: aer::AerWordError::UnknownBias(id),
                    }));
                };
                b.code = code;
                b.current = b.code_current();
            }
            AerWord::ResetTau2Assert => {
                for n in &mut img.neurons {
                    n.tau = TauSelect::Default;
                }
            }
            AerWord::SetTau1 { neuron } => {
                img.neurons[usize::from(neuron)].tau = TauSelect::Alternative;
            }
            AerWord::StpLatch {
                latch,
                value,
                pre,
                post,
            } => {
                let bit = 1 << latch.index();
                let old = img.stp.get(post, pre);
                img.stp
                    .set(post, pre, if value { old | bit } else { old & !bit });
            }
            AerWord::LtpLatch {
                latch,
                value,
                pre,
                post,
            } => {
                let bit = match latch {
                    LtpLatch::Connect => LTP_CONNECT,
                    LtpLatch::Broadcast => LTP_BROADCAST,
                };
                let old = img.ltp.get(post, pre);
                img.ltp
                    .set(post, pre, if value { old | bit } else { old & !bit });
            }
            AerWord::LtpState { high, pre, post } => {
                let old = img.ltp.get(post, pre);
                let new = if high {
                    old | LTP_HIGH
                } else {
                    old & !LTP_HIGH
                };
                img.ltp.set(post, pre, new);
            }
            AerWord::MonitorSynapse { .. }
            | AerWord::MonitorDpi { .. }
            | AerWord::MonitorMembrane { .. }
            | AerWord::Mux { .. }
            | AerWord::ResetAssert
            | AerWord::ResetDeassert
            | AerWord::ResetTau2Deassert => {}
        }
    }
    Ok(img)
}

/// [`decode`] for raw words; the first word outside the map is reported with its index.
pub fn decode_raw(words: &[u32]) -> Result<ChipImage, ProgramError> {
    decode(&aer::decode_words(words)?)
}

/// Load an image the way hardware would: encode it to raw words, decode them, then attach the
/// host-side part of `img`. The result equals `img` except that each bias `current` is the
/// requested value the host keeps (the chip only knows the code).
pub fn replay(img: &ChipImage) -> Result<ChipImage, ProgramError> {
    let mut hw = decode_raw(&encode_raw(img)?)?;
    for (dst, src) in hw.biases.iter_mut().zip(&img.biases) {
        dst.current = src.current;
        dst.origin = src.origin;
    }
    for (dst, src) in hw.neurons.iter_mut().zip(&img.neurons) {
        dst.used = src.used;
    }
    hw.meta = img.meta.clone();
    hw.sensors = img.sensors.clone();
    hw.commands = img.commands.clone();
    hw.routes = img.routes.clone();
    hw.taps = img.taps.clone();
    Ok(hw)
}

/// The bias currents (A, by id) a chip holds once the bias words of `img`'s stream are applied
/// at power-up: each code's nominal current, except SSP/SSN, whose 6-bit value is a reference
/// setting and leaves the power-up value ([`PhysicalParams::default`]) in place.
pub fn programmed_biases(img: &ChipImage) -> Result<[f64; BIAS_COUNT], ProgramError> {
    img.validate()?;
    let mut currents = PhysicalParams::default().to_biases();
    for b in &img.biases {
        if let (Some(slot), Some(i)) = (
            currents.get_mut(usize::from(b.id)),
            AerWord::Bias {
                id: b.id,
                code: b.code,
            }
            .bias_current(),
        ) {
            *slot = i;
        }
    }
    Ok(currents)
}

/// The hash ([`bias_set_hash`]) of the bias set `img` programs: what a mismatch profile
/// measured under `img`'s biases records as its `bias_hash`.
pub fn bias_hash(img: &ChipImage) -> Result<String, ProgramError> {
    Ok(bias_set_hash(&programmed_biases(img)?))
}

/// Raw words as a byte stream, 4 little-endian bytes per word (the `--emit aer` file).
pub fn to_bytes(words: &[u32]) -> Vec<u8> {
    words.iter().flat_map(|w| w.to_le_bytes()).collect()
}

/// Raw words from a byte stream written by [`to_bytes`]; a length that is not a multiple of 4
/// is an error naming the byte offset of the incomplete word.
pub fn from_bytes(bytes: &[u8]) -> Result<Vec<u32>, crate::binary::BinaryError> {
    let chunks = bytes.chunks_exact(4);
    if !chunks.remainder().is_empty() {
        return Err(crate::binary::BinaryError {
            offset: bytes.len() - chunks.remainder().len(),
            kind: crate::binary::BinaryErrorKind::PartialWord(bytes.len()),
        });
    }
    Ok(chunks
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect())
}

/// A readable listing of a stream, one `index  0xWORD  meaning` line per word (`--emit aer`).
pub fn listing(words: &[AerWord]) -> String {
    let mut o = String::new();
    for (i, w) in words.iter().enumerate() {
        // `write!` into a String cannot fail.
        let _ = match w.encode() {
            Ok(x) => writeln!(o, "{i:6}  0x{x:08x}  {w}"),
            Err(e) => writeln!(o, "{i:6}  invalid     {w}  ({e})"),
        };
    }
    o
}
