//! The AER programming words of ROLLS: stimuli, latch writes, monitor routes, τ selects and bias
//! words, as a typed [`AerWord`] with an exact encoder to and decoder from the 32-bit word.
//!
//! Source: `docs/reference/rolls-chip.md` §2.1 (the 22-bit linear input address map, from NRL
//! `aerctl.cpp` and MN `AERmn256r1.py`) and §2.3 (the bias word, MN `convertBias` and the USB/AEX
//! 32-bit form `2^31 | (bits[15:0] << 7) | bits[22:16]`). Words without bit 31 are addresses of
//! the map; words with bit 31 are bias words. Every address outside the map, every reserved bit
//! and every unknown bias id is an error: the decoder never guesses.
//!
//! Encoding is exact and canonical: `decode(encode(w)) == w` for every valid word (proptest
//! below), and `encode(decode(x)) == x` for every accepted `x`.

use serde::{Deserialize, Serialize};

use crate::bias;
use crate::image::BiasCode;

use crate::spec::addr;

/// One of the five latches of a non-plastic (STP) synapse, in address-map order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum StpLatch {
    /// Recurrent / connect: the synapse is driven by the pre neuron's spikes.
    Connect,
    /// Excitatory (1) or inhibitory (0).
    Exc,
    /// Adds the first weight branch.
    W0,
    /// Adds the second weight branch.
    W1,
    /// Broadcast (stored, no known behaviour; rolls-chip.md §2.1).
    Broadcast,
}

impl StpLatch {
    /// All latches in address-map order.
    pub const ALL: [StpLatch; 5] = [
        StpLatch::Connect,
        StpLatch::Exc,
        StpLatch::W0,
        StpLatch::W1,
        StpLatch::Broadcast,
    ];

    /// Index in the address map (0..5), also the bit index used by `ChipImage`.
    pub fn index(self) -> u8 {
        self as u8
    }

    /// Short lower-case name used in dumps.
    pub fn name(self) -> &'static str {
        ["connect", "exc", "w0", "w1", "broadcast"][usize::from(self.index())]
    }
}

/// One of the two latches of a plastic (LTP) synapse, in address-map order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum LtpLatch {
    /// Recurrent / connect.
    Connect,
    /// Broadcast (stored, no known behaviour).
    Broadcast,
}

impl LtpLatch {
    /// Both latches in address-map order.
    pub const ALL: [LtpLatch; 2] = [LtpLatch::Connect, LtpLatch::Broadcast];

    /// Index in the address map (0..2).
    pub fn index(self) -> u8 {
        self as u8
    }

    /// Short lower-case name used in dumps.
    pub fn name(self) -> &'static str {
        ["connect", "broadcast"][usize::from(self.index())]
    }
}

/// The five DPI integrators of a neuron, in monitor-address order (rolls-chip.md §1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum Dpi {
    /// Non-plastic excitatory.
    Npdpie,
    /// Non-plastic inhibitory.
    Npdpii,
    /// Plastic (excitatory only).
    Pdpie,
    /// Virtual excitatory.
    Vdpie,
    /// Virtual inhibitory.
    Vdpii,
}

impl Dpi {
    /// All DPIs in address order.
    pub const ALL: [Dpi; 5] = [Dpi::Npdpie, Dpi::Npdpii, Dpi::Pdpie, Dpi::Vdpie, Dpi::Vdpii];

    /// Index in the monitor address (0..5).
    pub fn index(self) -> u8 {
        self as u8
    }
}

/// One programming or stimulus word, decoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum AerWord {
    /// One spike into synapse row `row` (0..520) of neuron `neuron`.
    Stimulus {
        /// Synapse row: 0-255 plastic, 256-511 non-plastic, 512-515 virtual exc, 516-519 virtual inh.
        row: u16,
        /// Post-synaptic neuron.
        neuron: u8,
    },
    /// Write one latch of the non-plastic synapse (row 256+pre of neuron post).
    StpLatch {
        /// Which latch.
        latch: StpLatch,
        /// The bit written.
        value: bool,
        /// Pre-synaptic neuron (the synapse row within the array).
        pre: u8,
        /// Post-synaptic neuron.
        post: u8,
    },
    /// Write one latch of the plastic synapse (row pre of neuron post).
    LtpLatch {
        /// Which latch.
        latch: LtpLatch,
        /// The bit written.
        value: bool,
        /// Pre-synaptic neuron.
        pre: u8,
        /// Post-synaptic neuron.
        post: u8,
    },
    /// Write the digital weight state of a plastic synapse.
    LtpState {
        /// High (potentiated) or low.
        high: bool,
        /// Pre-synaptic neuron.
        pre: u8,
        /// Post-synaptic neuron.
        post: u8,
    },
    /// Route synapse (row, neuron), row 0..256, to the analog monitor.
    MonitorSynapse {
        /// Synapse row (0..256).
        row: u8,
        /// Neuron.
        neuron: u8,
    },
    /// Route DPI `dpi` of `neuron` to the analog monitor.
    MonitorDpi {
        /// Which integrator.
        dpi: Dpi,
        /// Neuron.
        neuron: u8,
    },
    /// Assert all reset lines (monitor latches).
    ResetAssert,
    /// De-assert all reset lines.
    ResetDeassert,
    /// Switch `neuron` to leak bias τ1.
    SetTau1 {
        /// Neuron.
        neuron: u8,
    },
    /// Put every neuron back on τ2 (assert).
    ResetTau2Assert,
    /// De-assert the τ2 reset.
    ResetTau2Deassert,
    /// Route the membrane of `neuron` to the analog monitor.
    MonitorMembrane {
        /// Neuron.
        neuron: u8,
    },
    /// Analog monitor / ADC multiplexer select.
    Mux {
        /// Select value (0..256, \[A\]).
        select: u8,
    },
    /// Program one bias of the bias generator.
    Bias {
        /// Bias id 0..=66 (see [`crate::bias::BIASES`]).
        id: u8,
        /// The code: coarse range index 0..8 (0 = 24 µA ... 7 = 15 pA) as the index, not
        /// bit-reversed, always 0 for the special biases SSP/SSN, which have no coarse range;
        /// fine value 0..=255 (0..64 for SSP/SSN); HighBias, n-type, cascode (the word's bit 2
        /// is `Normal=1`) and enable flags.
        code: BiasCode,
    },
}

/// Why one 32-bit word (or one typed word) is not a valid ROLLS word.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum AerWordError {
    /// An address word falls between or after the regions of the map.
    #[error("address {0} is outside the ROLLS input address map")]
    Unmapped(u32),
    /// A bias word has some of bits 30..23 set.
    #[error("bias word has reserved bits 30..23 set")]
    BiasReservedBits,
    /// A bias word names an id above 66.
    #[error("bias id {0} does not exist (ids are 0..=66)")]
    UnknownBias(u8),
    /// A bias word's "special" form does not match its id (special bit on a normal bias, or a
    /// special bias SSP/SSN without the `63 << 10` marker).
    #[error("bias {id} ({name}): special-form bits do not match the bias id")]
    BadSpecialForm {
        /// Bias id.
        id: u8,
        /// Bias name.
        name: &'static str,
    },
    /// [`AerWord::bias_bits23`] was asked for a word that is not a bias word.
    #[error("not a bias word")]
    NotABias,
    /// A field of a typed word is out of its range (only from [`AerWord::encode`]).
    #[error("field `{field}` = {value} is out of range (must be < {limit})")]
    FieldRange {
        /// Field name.
        field: &'static str,
        /// The value given.
        value: u32,
        /// Exclusive upper bound.
        limit: u32,
    },
}

/// A word of a stream that failed to decode, located by its index in the stream.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("AER word {index} (0x{word:08x}): {error}")]
pub struct AerDecodeError {
    /// Index of the word in the stream (0-based).
    pub index: usize,
    /// The raw word.
    pub word: u32,
    /// What is wrong with it.
    pub error: AerWordError,
}

/// `reverse_3bits` of MN `convertBias`: the coarse index is stored bit-reversed.
fn reverse3(c: u8) -> u8 {
    ((c & 1) << 2) | (c & 2) | ((c >> 2) & 1)
}

fn check(field: &'static str, value: u32, limit: u32) -> Result<(), AerWordError> {
    if value < limit {
        Ok(())
    } else {
        Err(AerWordError::FieldRange {
            field,
            value,
            limit,
        })
    }
}

/// The latch, its bit value, pre and post of a latch-write word at `offset` into its region:
/// 65536-word blocks come in (clear, set) pairs per latch of `all`. The region bounds make the
/// latch index valid; a region larger than `all` would be reported as unmapped, never indexed.
fn latch_write<T: Copy>(
    all: &[T],
    offset: u32,
    word: u32,
) -> Result<(T, bool, u8, u8), AerWordError> {
    let (block, pre, post) = block_pre_post(offset);
    let latch = all
        .get((block / 2) as usize)
        .ok_or(AerWordError::Unmapped(word))?;
    Ok((*latch, block % 2 == 1, pre, post))
}

/// The address of a latch write in the region at `base`: the inverse of [`latch_write`].
fn latch_address(base: u32, latch_index: u8, value: bool, pre: u8, post: u8) -> u32 {
    let block = 2 * u32::from(latch_index) + u32::from(value);
    base + block * 65_536 + pre_post(pre, post)
}

/// `(block, pre, post)` of a 65536-block region: `block*65536 + pre*256 + post`.
fn block_pre_post(offset: u32) -> (u32, u8, u8) {
    // `offset % 65536 / 256` and `offset % 256` are < 256 by construction.
    let pre = ((offset % 65_536) / 256) as u8;
    let post = (offset % 256) as u8;
    (offset / 65_536, pre, post)
}

fn pre_post(pre: u8, post: u8) -> u32 {
    u32::from(pre) * 256 + u32::from(post)
}

impl AerWord {
    /// The 32-bit word that programs this on a USB/AEX board (bias words carry bit 31).
    ///
    /// Fails only if a field is out of range (row ≥ 520, coarse ≥ 8, an id above 66, a fine
    /// value ≥ 64 or a coarse other than 0 for SSP/SSN).
    pub fn encode(&self) -> Result<u32, AerWordError> {
        use AerWord::*;
        Ok(match *self {
            Stimulus { row, neuron } => {
                check("row", u32::from(row), addr::ROWS)?;
                addr::STIMULUS + u32::from(row) * 256 + u32::from(neuron)
            }
            StpLatch {
                latch,
                value,
                pre,
                post,
            } => latch_address(addr::STP_LATCH, latch.index(), value, pre, post),
            LtpLatch {
                latch,
                value,
                pre,
                post,
            } => latch_address(addr::LTP_LATCH, latch.index(), value, pre, post),
            LtpState { high, pre, post } => {
                addr::LTP_STATE + u32::from(high) * 65_536 + pre_post(pre, post)
            }
            MonitorSynapse { row, neuron } => addr::MONITOR_SYNAPSE + pre_post(row, neuron),
            MonitorDpi { dpi, neuron } => {
                addr::MONITOR_DPI + u32::from(dpi.index()) * 256 + u32::from(neuron)
            }
            ResetAssert => addr::RESET_ASSERT,
            ResetDeassert => addr::RESET_DEASSERT,
            SetTau1 { neuron } => addr::SET_TAU1 + u32::from(neuron),
            ResetTau2Assert => addr::RESET_TAU2_ASSERT,
            ResetTau2Deassert => addr::RESET_TAU2_DEASSERT,
            MonitorMembrane { neuron } => addr::MONITOR_MEMBRANE + u32::from(neuron),
            Mux { select } => addr::MUX + u32::from(select),
            Bias { .. } => {
                let bits = self.bias_bits23()?;
                addr::BIAS_FLAG | ((bits & 0xffff) << 7) | (bits >> 16)
            }
        })
    }

    /// The 23-bit bias word of MN `convertBias` (the Parallella `AER_SET_BIAS` payload):
    /// `id<<16 | reverse3(coarse)<<12 | fine<<4 | high<<3 | normal<<2 | ntype<<1 | enable`,
    /// or for SSP/SSN `id<<16 | 63<<10 | fine<<4 | flags`. Fails for non-bias words.
    pub fn bias_bits23(&self) -> Result<u32, AerWordError> {
        let (id, c) = self.bias_code().ok_or(AerWordError::NotABias)?;
        check("id", u32::from(id), bias::BIAS_COUNT as u32)?;
        let flags = u32::from(c.high) << 3
            | u32::from(!c.cascode) << 2
            | u32::from(c.ntype) << 1
            | u32::from(c.enable);
        let id_bits = u32::from(id) << 16;
        if bias::is_special(id) {
            check("coarse (SSP/SSN)", u32::from(c.coarse), 1)?;
            check("fine (SSP/SSN)", u32::from(c.fine), 64)?;
            Ok(id_bits | 63 << 10 | u32::from(c.fine) << 4 | flags)
        } else {
            check("coarse", u32::from(c.coarse), u32::from(bias::COARSE_COUNT))?;
            Ok(id_bits | u32::from(reverse3(c.coarse)) << 12 | u32::from(c.fine) << 4 | flags)
        }
    }

    /// The id and code of a bias word (`None` for other words).
    pub fn bias_code(&self) -> Option<(u8, BiasCode)> {
        match *self {
            AerWord::Bias { id, code } => Some((id, code)),
            _ => None,
        }
    }

    /// The word for a raw 32-bit value; every value outside the map is an error.
    pub fn decode(word: u32) -> Result<AerWord, AerWordError> {
        if word & addr::BIAS_FLAG != 0 {
            return Self::decode_bias(word);
        }
        Self::decode_address(word)
    }

    fn decode_address(a: u32) -> Result<AerWord, AerWordError> {
        use AerWord::*;
        // Each arm's arithmetic stays inside its region, so the `as u8` casts below are of
        // values < 256 (checked by the region bounds).
        Ok(match a {
            _ if a < addr::STIMULUS_END => Stimulus {
                row: (a / 256) as u16,
                neuron: (a % 256) as u8,
            },
            _ if (addr::STP_LATCH..addr::STP_LATCH_END).contains(&a) => {
                let (latch, value, pre, post) =
                    latch_write(&self::StpLatch::ALL, a - addr::STP_LATCH, a)?;
                StpLatch {
                    latch,
                    value,
                    pre,
                    post,
                }
            }
            _ if (addr::LTP_LATCH..addr::LTP_LATCH_END).contains(&a) => {
                let (latch, value, pre, post) =
                    latch_write(&self::LtpLatch::ALL, a - addr::LTP_LATCH, a)?;
                LtpLatch {
                    latch,
                    value,
                    pre,
                    post,
                }
            }
            _ if (addr::LTP_STATE..addr::LTP_STATE_END).contains(&a) => {
                let (block, pre, post) = block_pre_post(a - addr::LTP_STATE);
                LtpState {
                    high: block == 1,
                    pre,
                    post,
                }
            }
            _ if (addr::MONITOR_SYNAPSE..addr::MONITOR_SYNAPSE_END).contains(&a) => {
                let (_, row, neuron) = block_pre_post(a - addr::MONITOR_SYNAPSE);
                MonitorSynapse { row, neuron }
            }
            _ if (addr::MONITOR_DPI..addr::MONITOR_DPI_END).contains(&a) => {
                let o = a - addr::MONITOR_DPI;
                MonitorDpi {
                    dpi: *Dpi::ALL
                        .get((o / 256) as usize)
                        .ok_or(AerWordError::Unmapped(a))?,
                    neuron: (o % 256) as u8,
                }
            }
            addr::RESET_ASSERT => ResetAssert,
            addr::RESET_DEASSERT => ResetDeassert,
            _ if (addr::SET_TAU1..addr::RESET_TAU2_ASSERT).contains(&a) => SetTau1 {
                neuron: (a - addr::SET_TAU1) as u8,
            },
            addr::RESET_TAU2_ASSERT => ResetTau2Assert,
            addr::RESET_TAU2_DEASSERT => ResetTau2Deassert,
            _ if (addr::MONITOR_MEMBRANE..addr::MONITOR_MEMBRANE + 256).contains(&a) => {
                MonitorMembrane {
                    neuron: (a - addr::MONITOR_MEMBRANE) as u8,
                }
            }
            _ if (addr::MUX..addr::MUX_END).contains(&a) => Mux {
                select: (a - addr::MUX) as u8,
            },
            _ => return Err(AerWordError::Unmapped(a)),
        })
    }

    fn decode_bias(word: u32) -> Result<AerWord, AerWordError> {
        if word & 0x7f80_0000 != 0 {
            return Err(AerWordError::BiasReservedBits);
        }
        // Bits 6..0 hold the id (7 bits), bits 22..7 the low 16 bits of the 23-bit word.
        let id = (word & 0x7f) as u8;
        let low = (word >> 7) & 0xffff;
        let info = bias::BIASES
            .get(usize::from(id))
            .ok_or(AerWordError::UnknownBias(id))?;
        let high = low & 8 != 0;
        let cascode = low & 4 == 0;
        let ntype = low & 2 != 0;
        let enable = low & 1 != 0;
        let special_marker = (low >> 10) & 63;
        let (coarse, fine) = if bias::is_special(id) {
            if special_marker != 63 {
                return Err(AerWordError::BadSpecialForm {
                    id,
                    name: info.name,
                });
            }
            (0, ((low >> 4) & 63) as u8)
        } else {
            if low & 0x8000 != 0 {
                return Err(AerWordError::BadSpecialForm {
                    id,
                    name: info.name,
                });
            }
            (reverse3(((low >> 12) & 7) as u8), ((low >> 4) & 0xff) as u8)
        };
        let code = BiasCode {
            coarse,
            fine,
            high,
            ntype,
            cascode,
            enable,
        };
        Ok(AerWord::Bias { id, code })
    }

    /// The nominal current in A of a bias word (`None` for other words and for SSP/SSN, whose
    /// 6-bit value is a reference setting, not a current).
    pub fn bias_current(&self) -> Option<f64> {
        match *self {
            AerWord::Bias { id, code } if !bias::is_special(id) => {
                bias::code_current(code.coarse, code.fine)
            }
            _ => None,
        }
    }
}

/// A typed word of a stream that failed to encode, located by its index in the stream.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("AER word {index} ({word}): {error}")]
pub struct AerEncodeError {
    /// Index of the word in the stream (0-based).
    pub index: usize,
    /// The typed word.
    pub word: AerWord,
    /// What is wrong with it.
    pub error: AerWordError,
}

/// Encode a stream of typed words; the first invalid one is reported with its index.
pub fn encode_words(words: &[AerWord]) -> Result<Vec<u32>, AerEncodeError> {
    words
        .iter()
        .enumerate()
        .map(|(index, &word)| {
            word.encode()
                .map_err(|error| AerEncodeError { index, word, error })
        })
        .collect()
}

/// Decode a stream of raw words; the first invalid one is reported with its index.
pub fn decode_words(words: &[u32]) -> Result<Vec<AerWord>, AerDecodeError> {
    words
        .iter()
        .enumerate()
        .map(|(index, &word)| {
            AerWord::decode(word).map_err(|error| AerDecodeError { index, word, error })
        })
        .collect()
}

impl std::fmt::Display for AerWord {
    /// One short line per word, e.g. `stim row=515 n=7`, `stp w0=1 pre=3 post=9`,
    /// `bias 9 IF_TAU1_N c=7 f=40 low normal n on`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        use AerWord::*;
        match *self {
            Stimulus { row, neuron } => write!(f, "stim row={row} n={neuron}"),
            StpLatch {
                latch,
                value,
                pre,
                post,
            } => write!(
                f,
                "stp {}={} pre={pre} post={post}",
                latch.name(),
                u8::from(value)
            ),
            LtpLatch {
                latch,
                value,
                pre,
                post,
            } => write!(
                f,
                "ltp {}={} pre={pre} post={post}",
                latch.name(),
                u8::from(value)
            ),
            LtpState { high, pre, post } => {
                write!(f, "ltp state={} pre={pre} post={post}", u8::from(high))
            }
            MonitorSynapse { row, neuron } => write!(f, "monitor syn row={row} n={neuron}"),
            MonitorDpi { dpi, neuron } => write!(f, "monitor dpi={dpi:?} n={neuron}"),
            ResetAssert => write!(f, "reset assert"),
            ResetDeassert => write!(f, "reset deassert"),
            SetTau1 { neuron } => write!(f, "tau1 n={neuron}"),
            ResetTau2Assert => write!(f, "tau2 reset assert"),
            ResetTau2Deassert => write!(f, "tau2 reset deassert"),
            MonitorMembrane { neuron } => write!(f, "monitor mem n={neuron}"),
            Mux { select } => write!(f, "mux {select}"),
            Bias { id, code } => {
                let name = bias::BIASES.get(usize::from(id)).map_or("?", |b| b.name);
                write!(
                    f,
                    "bias {id} {name} c={} f={} {}",
                    code.coarse,
                    code.fine,
                    code.flag_words().join(" ")
                )
            }
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn reverse3_is_the_mn_table() {
        let table: Vec<u8> = (0..8).map(super::reverse3).collect();
        assert_eq!(table, vec![0, 4, 2, 6, 1, 5, 3, 7]);
    }
}
