//! Device mismatch, frozen per chip seed (`docs/reference/rolls-chip.md` §4).
//!
//! Every current a circuit copy receives is multiplied by a log-normal factor `exp(σ_I z)`,
//! every capacitance by a Gaussian `1 + σ_C z`, with z ~ N(0, 1). Each mismatch class draws from
//! its own ChaCha8 stream (`seed_from_u64(seed)` + `set_stream(class)`), in a fixed documented
//! order, so chip 7 is always chip 7 and adding a class never reshuffles the others. Only
//! `next_u64` is consumed and the normal deviates come from our own Box-Muller transform, so the
//! values do not depend on `rand_distr`'s algorithms.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Mismatch strengths.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MismatchSpec {
    /// σ of ln(current factor) (default 0.07, calibrated in rolls-chip.md §4).
    pub sigma_i: f64,
    /// Relative σ of the capacitances (default 0.02).
    pub sigma_c: f64,
}

impl Default for MismatchSpec {
    fn default() -> Self {
        MismatchSpec {
            sigma_i: 0.07,
            sigma_c: 0.02,
        }
    }
}

impl MismatchSpec {
    /// No mismatch at all (every factor is exactly 1).
    pub fn none() -> Self {
        MismatchSpec {
            sigma_i: 0.0,
            sigma_c: 0.0,
        }
    }
}

/// Stream ids of the mismatch classes (never renumber; append new classes at the end).
mod stream {
    pub const SOMA: u64 = 0;
    pub const DPI: u64 = 1;
    pub const SL: u64 = 2;
    pub const STP: u64 = 3;
    pub const LTP: u64 = 4;
    pub const VIRTUAL: u64 = 5;
    pub const CAP: u64 = 6;
}

/// Soma factors per neuron, in draw order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SomaFactors {
    /// I_τ1, I_τ2, I_th, I_dc, I_rfr, I_reset, I_spkthr, I_again, I_ath, I_ahp,w, I_τ,ahp,
    /// I_th,ahp, I_nmda (13 currents).
    pub f: [f64; 13],
    /// C_mem factor.
    pub c_mem: f64,
}

/// Indices into [`SomaFactors::f`].
#[allow(missing_docs)]
pub mod soma {
    pub const TAU1: usize = 0;
    pub const TAU2: usize = 1;
    pub const TH: usize = 2;
    pub const DC: usize = 3;
    pub const RFR: usize = 4;
    pub const RESET: usize = 5;
    pub const SPKTHR: usize = 6;
    pub const AGAIN: usize = 7;
    pub const ATH: usize = 8;
    pub const AHP_W: usize = 9;
    pub const TAU_AHP: usize = 10;
    pub const TH_AHP: usize = 11;
    pub const NMDA: usize = 12;
}

/// All frozen factors of one chip.
#[derive(Clone, Debug)]
pub struct ChipMismatch {
    /// Per neuron soma factors.
    pub soma: Vec<SomaFactors>,
    /// Per neuron × DPI class: (I_τ factor, I_th factor, C factor).
    pub dpi: Vec<[(f64, f64, f64); 5]>,
    /// Per neuron SL block: J_Ca, I_τ,Ca, θ1, θ2, θ3, θ_mem.
    pub sl: Vec<[f64; 6]>,
    /// Per neuron × virtual row (512..520): weight factor.
    pub virt: Vec<[f64; 8]>,
    /// Per STP synapse `post*256 + pre`: base, W0, W1 branch factors (shared by the exc and inh
    /// polarity of the synapse [A]).
    pub stp: Vec<[f32; 3]>,
    /// Per LTP synapse `post*256 + pre`: θ_w, α, β, Δ+, Δ−, I_w,high.
    pub ltp: Vec<[f32; 6]>,
}

/// Standard normal deviates from a ChaCha8 stream (Box-Muller on 53-bit uniforms).
struct Gauss {
    rng: ChaCha8Rng,
    spare: Option<f64>,
}

impl Gauss {
    fn new(seed: u64, stream: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(stream);
        Gauss { rng, spare: None }
    }

    fn uniform_open(&mut self) -> f64 {
        // (0, 1]: never 0, so the logarithm below is finite.
        ((self.rng.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64
    }

    fn next(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let (u1, u2) = (self.uniform_open(), self.uniform_open());
        let r = (-2.0 * u1.ln()).sqrt();
        let a = std::f64::consts::TAU * u2;
        self.spare = Some(r * a.sin());
        r * a.cos()
    }

    fn lognormal(&mut self, sigma: f64) -> f64 {
        let z = self.next();
        (sigma * z).exp()
    }
}

/// A uniform draw in [0, 1) from a ChaCha8 stream of the chip seed (used for stimulus phases).
pub fn uniform_stream(seed: u64, stream: u64, n: usize) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    (0..n)
        .map(|_| (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
        .collect()
}

impl ChipMismatch {
    /// Draw all factors of chip `seed`. Deviates are always drawn (also when σ = 0), so the
    /// stream positions do not depend on the strengths.
    pub fn draw(seed: u64, spec: MismatchSpec) -> Self {
        let (si, sc) = (spec.sigma_i, spec.sigma_c);
        let mut g = Gauss::new(seed, stream::CAP);
        let mut cap = || 1.0 + sc * g.next();
        // Capacitances: per neuron C_mem, then the 5 DPI capacitances.
        let caps: Vec<[f64; 6]> = (0..super::NEURONS)
            .map(|_| [cap(), cap(), cap(), cap(), cap(), cap()])
            .collect();
        let mut g = Gauss::new(seed, stream::SOMA);
        let soma = (0..super::NEURONS)
            .map(|n| {
                let mut f = [1.0; 13];
                for v in f.iter_mut() {
                    *v = g.lognormal(si);
                }
                SomaFactors {
                    f,
                    c_mem: caps[n][0],
                }
            })
            .collect();
        let mut g = Gauss::new(seed, stream::DPI);
        let dpi = (0..super::NEURONS)
            .map(|n| {
                let mut d = [(1.0, 1.0, 1.0); 5];
                for (k, v) in d.iter_mut().enumerate() {
                    let a = g.lognormal(si);
                    let b = g.lognormal(si);
                    *v = (a, b, caps[n][k + 1]);
                }
                d
            })
            .collect();
        let mut g = Gauss::new(seed, stream::SL);
        let sl = (0..super::NEURONS)
            .map(|_| {
                let mut s = [1.0; 6];
                for v in s.iter_mut() {
                    *v = g.lognormal(si);
                }
                s
            })
            .collect();
        let mut g = Gauss::new(seed, stream::VIRTUAL);
        let virt = (0..super::NEURONS)
            .map(|_| {
                let mut s = [1.0; 8];
                for v in s.iter_mut() {
                    *v = g.lognormal(si);
                }
                s
            })
            .collect();
        let mut g = Gauss::new(seed, stream::STP);
        let stp = (0..snn_rolls::ARRAY_CELLS)
            .map(|_| {
                [
                    g.lognormal(si) as f32,
                    g.lognormal(si) as f32,
                    g.lognormal(si) as f32,
                ]
            })
            .collect();
        let mut g = Gauss::new(seed, stream::LTP);
        let ltp = (0..snn_rolls::ARRAY_CELLS)
            .map(|_| {
                let mut s = [1.0f32; 6];
                for v in s.iter_mut() {
                    *v = g.lognormal(si) as f32;
                }
                s
            })
            .collect();
        ChipMismatch {
            soma,
            dpi,
            sl,
            virt,
            stp,
            ltp,
        }
    }
}
