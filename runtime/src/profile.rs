//! The paper's mismatch-measurement protocol (Glatz et al. 2018, METHODS; `docs/reference/
//! rolls-chip.md` §4): every neuron is stimulated with a regular 200 Hz train on one virtual
//! excitatory row, all with identical biases, and its output rate is measured over 2 s. Each
//! neuron's train has its own random phase, drawn from a ChaCha8 stream of a phase seed (by
//! default the chip seed), so a second run with another phase seed measures the same chip with
//! different stimulus timing. Neurons that fire during a quiet period without input are flagged
//! hot; neurons that never fire under stimulation are flagged dead.
//!
//! The paper measures with the chip's default biases ([`profile_chip`]: its figure, mean
//! 94.7 Hz). Mismatch depends on the operating point, though: a neuron's rate under a long
//! refractory period or a slow leak is set by other transistors than at the defaults. So a
//! profile can also be measured under the bias set of the program that will run
//! ([`profile_chip_under`]): the same protocol, the same identical settings for every neuron,
//! only the biases are the program's.

use snn_compiler::{MismatchProfile, NeuronProfile, Protocol};
use snn_rolls::AerWord;
use snn_rolls::ChipImage;
use snn_rolls::circuit::bias_set_hash;
use snn_rolls::program::{self, ProgramError};

use crate::emu::{Chip, ChipConfig, EmuError, NEURONS, OutEvent, mismatch, regular_train};

/// Stream of the phase generator (distinct from every mismatch stream).
const PHASE_STREAM: u64 = 1000;

/// The measurement protocol.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProfileProtocol {
    /// Input rate (Hz), 200 in the paper.
    pub rate_hz: f64,
    /// Stimulus row (512..516 virtual excitatory); 515, the strongest, by default.
    pub row: u16,
    /// Measurement duration (s), 2 in the paper.
    pub duration_s: f64,
    /// Quiet period without input before the measurement, used to flag hot neurons (s).
    pub quiet_s: f64,
}

impl Default for ProfileProtocol {
    fn default() -> Self {
        ProfileProtocol {
            rate_hz: 200.0,
            row: 515,
            duration_s: 2.0,
            quiet_s: 0.5,
        }
    }
}

/// The result of one measurement.
#[derive(Clone, Debug, PartialEq)]
pub struct ChipProfile {
    /// The measured chip.
    pub chip_seed: u64,
    /// How it was measured.
    pub protocol: ProfileProtocol,
    /// Seed of the stimulus phases.
    pub phase_seed: u64,
    /// blake3 (hex) of the bias set used ([`bias_set_hash`]).
    pub bias_hash: String,
    /// Output rate per neuron (Hz), index = neuron.
    pub rates_hz: Vec<f64>,
    /// Neurons that fired during the quiet period.
    pub hot: Vec<u8>,
    /// Neurons that never fired under stimulation.
    pub dead: Vec<u8>,
}

impl ChipProfile {
    /// Mean rate over the neurons that are neither hot nor dead (Hz; 0 if there are none).
    pub fn mean_hz(&self) -> f64 {
        let v = self.usable_rates();
        if v.is_empty() {
            0.0
        } else {
            v.iter().sum::<f64>() / v.len() as f64
        }
    }

    /// Population standard deviation over the usable neurons (Hz).
    pub fn std_hz(&self) -> f64 {
        let v = self.usable_rates();
        if v.is_empty() {
            return 0.0;
        }
        let m = self.mean_hz();
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
    }

    fn usable_rates(&self) -> Vec<f64> {
        (0..self.rates_hz.len())
            .filter(|&n| !self.hot.contains(&(n as u8)) && !self.dead.contains(&(n as u8)))
            .map(|n| self.rates_hz[n])
            .collect()
    }

    /// The compiler's profile type (written as TOML by `MismatchProfile::to_toml`). The chip
    /// is named `rolls-<seed>` with four digits, the synapse `virtual-exc-<row - 512>`.
    pub fn to_mismatch_profile(&self) -> MismatchProfile {
        MismatchProfile {
            chip: format!("rolls-{:04}", self.chip_seed),
            protocol: Protocol {
                input_rate_hz: self.protocol.rate_hz,
                synapse: format!("virtual-exc-{}", self.protocol.row.saturating_sub(512)),
                duration_s: self.protocol.duration_s,
                bias_hash: self.bias_hash.clone(),
            },
            neurons: (0..self.rates_hz.len())
                .map(|n| NeuronProfile {
                    rate_hz: self.rates_hz[n],
                    hot: self.hot.contains(&(n as u8)),
                    dead: self.dead.contains(&(n as u8)),
                })
                .collect(),
        }
    }
}

/// Why a protocol cannot run.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ProfileError {
    /// The row is not a virtual excitatory row.
    #[error("profile row {0} is not a virtual excitatory row (512..516)")]
    BadRow(u16),
    /// Rate or durations not positive and finite.
    #[error("profile rate and durations must be positive and finite")]
    BadTiming,
    /// The emulator refused a stimulus or a bias word.
    #[error(transparent)]
    Emu(#[from] EmuError),
    /// The image's programming words could not be built.
    #[error(transparent)]
    Program(#[from] ProgramError),
}

/// Measure `chip` (as currently programmed) from its current time with the protocol.
pub fn measure(
    chip: &mut Chip,
    proto: &ProfileProtocol,
    phase_seed: u64,
) -> Result<ChipProfile, ProfileError> {
    if !(512..516).contains(&proto.row) {
        return Err(ProfileError::BadRow(proto.row));
    }
    let ok = |x: f64| x.is_finite() && x > 0.0;
    let timing_ok = ok(proto.rate_hz) && ok(proto.duration_s) && proto.quiet_s.is_finite();
    if !timing_ok || proto.quiet_s < 0.0 {
        return Err(ProfileError::BadTiming);
    }
    let t0 = chip.now_us();
    let t_quiet = t0 + (proto.quiet_s * 1e6).round() as u64;
    let mut out: Vec<OutEvent> = Vec::new();
    chip.run_until(t_quiet, &mut out);
    let mut hot: Vec<u8> = out.iter().map(|e| e.neuron).collect();
    hot.sort_unstable();
    hot.dedup();
    let t_end = t_quiet + (proto.duration_s * 1e6).round() as u64;
    let phases = mismatch::uniform_stream(phase_seed, PHASE_STREAM, NEURONS);
    for (n, &ph) in phases.iter().enumerate() {
        let addr = u32::from(proto.row) * NEURONS as u32 + n as u32;
        chip.push_stimuli(regular_train(addr, proto.rate_hz, ph, t_quiet, t_end))?;
    }
    out.clear();
    chip.run_until(t_end, &mut out);
    let mut counts = vec![0u64; NEURONS];
    for e in &out {
        counts[usize::from(e.neuron)] += 1;
    }
    let rates_hz: Vec<f64> = counts
        .iter()
        .map(|&c| c as f64 / proto.duration_s)
        .collect();
    let dead = (0..NEURONS)
        .filter(|&n| counts[n] == 0)
        .map(|n| n as u8)
        .collect();
    Ok(ChipProfile {
        chip_seed: chip.seed(),
        protocol: *proto,
        phase_seed,
        bias_hash: bias_set_hash(chip.biases()),
        rates_hz,
        hot,
        dead,
    })
}

/// Profile a fresh chip `seed` with its default biases (phases from the chip seed).
pub fn profile_chip(
    seed: u64,
    cfg: ChipConfig,
    proto: &ProfileProtocol,
) -> Result<ChipProfile, ProfileError> {
    let mut chip = Chip::new(seed, cfg);
    measure(&mut chip, proto, seed)
}

/// Profile a fresh chip `seed` under the bias set of `image` (phases from the chip seed).
///
/// Only the image's bias words are replayed, through [`Chip::apply`] as on the hardware path;
/// the synapse matrices, input routes, per-neuron settings and taps stay at power-up, so every
/// neuron receives the protocol's train and nothing else, with identical parameters: the
/// program's. An image with default biases gives exactly [`profile_chip`]'s profile.
pub fn profile_chip_under(
    seed: u64,
    cfg: ChipConfig,
    proto: &ProfileProtocol,
    image: &ChipImage,
) -> Result<ChipProfile, ProfileError> {
    let mut chip = Chip::new(seed, cfg);
    apply_biases(&mut chip, image)?;
    measure(&mut chip, proto, seed)
}

/// Replays only the bias words of `image` into `chip`.
fn apply_biases(chip: &mut Chip, image: &ChipImage) -> Result<(), ProfileError> {
    for w in program::encode(image)? {
        if matches!(w, AerWord::Bias { .. }) {
            chip.apply(w)?;
        }
    }
    Ok(())
}

/// Pearson correlation of two equally long rate vectors (0 if either is constant).
pub fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    if n == 0 {
        return 0.0;
    }
    let ma = a[..n].iter().sum::<f64>() / n as f64;
    let mb = b[..n].iter().sum::<f64>() / n as f64;
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for i in 0..n {
        let (x, y) = (a[i] - ma, b[i] - mb);
        sab += x * y;
        saa += x * x;
        sbb += y * y;
    }
    if saa == 0.0 || sbb == 0.0 {
        0.0
    } else {
        sab / (saa * sbb).sqrt()
    }
}
