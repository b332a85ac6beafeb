//! The ROLLS rate model ([`RateModel`]): steady firing rates of a mismatch-free neuron at the
//! program's biases, from the circuit model of [`crate::circuit`].
//!
//! Mean field: each drive adds its DPI's mean current, `(I_th/I_τ) · I_w · r · t_pulse` (the
//! linear DPI's response to pulses of width `t_pulse` at rate `r`), with `I_w` the virtual row's
//! `g_k · VA_EXC/VA_INH`, the static level current or the high plastic current. The soma is
//! then the emulator's ODE under that constant input: if `dI_mem/dt` has a zero below the spike
//! threshold the neuron is silent, otherwise the rate is `1 / (t_threshold + t_ref)`, with the
//! time from the reset level to threshold integrated in log-current. Ripple of slow trains and
//! adaptation are ignored; docs/rates.md gives the accuracy against the emulator.

use snn_compiler::{Drive, Network, Polarity, Quantized, RateModel, TauSelect};

use crate::bias::BIAS_COUNT;
use crate::circuit::{
    C_MEM, I_0, I_AGAIN, I_ANORM, I_ATH, I_SPKTHR, KAPPA, PhysicalParams, U_T, VIRTUAL_ROW_GAIN,
};
use crate::image::ChipImage;
use crate::spec::StpLevel;

/// The emulator's time step (s): spikes, pulses and the refractory period are whole ticks.
const TICK: f64 = 10e-6;
/// Integration points per decade of membrane current.
const STEPS_PER_DECADE: usize = 64;

/// Rate model of one program's biases.
#[derive(Clone, Debug)]
pub struct RollsRates {
    p: PhysicalParams,
}

impl RollsRates {
    /// The model of a bias set (currents in A by id); `None` if it is not physical.
    pub fn from_biases(b: &[f64; BIAS_COUNT]) -> Option<Self> {
        PhysicalParams::from_biases(b)
            .ok()
            .map(|p| RollsRates { p })
    }

    /// The model of the biases `emit` would program for `net` (defaults, quantised level
    /// currents, then the `params` block); `None` where emit would report an error.
    pub fn for_program(net: &Network, q: &Quantized) -> Option<Self> {
        let mut img = ChipImage::new();
        crate::emit::program_biases(net, q, &mut img).ok()?;
        let mut b = [0.0; BIAS_COUNT];
        for s in &img.biases {
            if let Some(slot) = b.get_mut(usize::from(s.id)) {
                // The chip runs on the code's current, as the emulator does.
                *slot = crate::bias::code_current(s.code.coarse, s.code.fine).unwrap_or(s.current);
            }
        }
        Self::from_biases(&b)
    }

    /// The physical parameters the model reads.
    pub fn params(&self) -> &PhysicalParams {
        &self.p
    }

    /// Mean soma input current (A above I_0, may be negative) of `drives`.
    pub fn mean_input(&self, drives: &[Drive]) -> f64 {
        let p = &self.p;
        let dpi_mean = |k: usize, i_w: f64, rate: f64| {
            let d = &p.dpi[k];
            let pulse = (d.t_pulse / TICK - 1e-9).ceil().max(0.0) * TICK;
            d.i_th / d.i_tau.max(I_0) * i_w * rate * pulse
        };
        let mut sum = p.soma.i_dc;
        for d in drives {
            match *d {
                Drive::Virtual {
                    polarity,
                    row,
                    rate_hz,
                } => {
                    let g = VIRTUAL_ROW_GAIN
                        .get(usize::from(row))
                        .copied()
                        .unwrap_or(0.0);
                    match polarity {
                        Polarity::Exc => sum += dpi_mean(3, g * p.virt.exc, rate_hz),
                        Polarity::Inh => sum -= dpi_mean(4, g * p.virt.inh, rate_hz),
                    }
                }
                Drive::Static { level, rate_hz } => {
                    let Some(l) = StpLevel::from_level(level) else {
                        continue;
                    };
                    let i_w = p.stp.level(l.exc, l.w0, l.w1);
                    if level > 0 {
                        sum += dpi_mean(0, i_w, rate_hz);
                    } else if level < 0 {
                        sum -= dpi_mean(1, i_w, rate_hz);
                    }
                }
                Drive::Plastic { high, rate_hz } => {
                    if high {
                        sum += dpi_mean(2, p.learn.i_w_high, rate_hz);
                    }
                }
            }
        }
        sum
    }

    /// Steady rate (Hz) of a neuron on leak `tau` under a constant input `i_in` (A above I_0).
    pub fn rate_for_input(&self, tau: TauSelect, i_in: f64) -> f64 {
        let s = &self.p.soma;
        let i_tau = match tau {
            TauSelect::Default => s.i_tau2,
            TauSelect::Alternative => s.i_tau1,
        }
        .max(I_0);
        let iin = (I_0 + i_in).max(I_0);
        let gain = s.i_th / i_tau;
        let tau_s = C_MEM * U_T / (KAPPA * i_tau);
        let ia = |x: f64| I_AGAIN / (1.0 + (-(x - I_ATH) / I_ANORM).exp());
        // dx/dt = (A - B x) / τ_eff, as in the emulator's soma.
        let slope = |x: f64| {
            let a = gain * (iin + I_0 + ia(x)) - s.i_th;
            let b = 1.0 - ia(x) / i_tau;
            let te = tau_s * (1.0 + s.i_th / (x + I_0));
            (a - b * x) / te
        };
        let lo = s.i_reset.max(I_0).ln();
        let hi = I_SPKTHR.ln();
        let n = ((hi - lo) / std::f64::consts::LN_10 * STEPS_PER_DECADE as f64).ceil() as usize;
        let n = n.max(16);
        let h = (hi - lo) / n as f64;
        // dt = dx / slope = x du / slope in u = ln x; midpoint rule.
        let mut t = 0.0;
        for k in 0..n {
            let x = (lo + (k as f64 + 0.5) * h).exp();
            let v = slope(x);
            if v <= 0.0 {
                return 0.0;
            }
            t += x * h / v;
        }
        // The threshold is seen at a tick's end; the refractory period is whole ticks.
        let t_ref = (s.t_ref / TICK - 1e-9).ceil().max(0.0) * TICK;
        1.0 / (t + TICK / 2.0 + t_ref)
    }
}

impl RateModel for RollsRates {
    fn rate_hz(&self, tau: TauSelect, drives: &[Drive]) -> f64 {
        self.rate_for_input(tau, self.mean_input(drives))
    }

    fn max_rate_hz(&self) -> f64 {
        let t_ref = (self.p.soma.t_ref / TICK - 1e-9).ceil().max(1.0) * TICK;
        1.0 / t_ref
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> RollsRates {
        RollsRates {
            p: PhysicalParams::default(),
        }
    }

    fn row(row: u8, rate_hz: f64) -> Drive {
        Drive::Virtual {
            polarity: Polarity::Exc,
            row,
            rate_hz,
        }
    }

    #[test]
    fn rates_grow_with_the_drive_and_stay_below_the_refractory_limit() {
        let m = model();
        let mut last = 0.0;
        for r in [100.0, 200.0, 400.0, 800.0, 1600.0] {
            let v = m.rate_hz(TauSelect::Default, &[row(3, r)]);
            assert!(v >= last && v < m.max_rate_hz(), "{r} Hz: {v}");
            last = v;
        }
        assert!(last > 0.0);
        assert_eq!(m.rate_hz(TauSelect::Default, &[row(0, 50.0)]), 0.0);
    }

    #[test]
    fn inhibition_silences_and_rows_scale_by_their_gain() {
        let m = model();
        let a = m.mean_input(&[row(1, 400.0)]);
        let b = m.mean_input(&[row(3, 100.0)]);
        assert!((a - b).abs() < 1e-9 * a.abs(), "{a} vs {b}");
        let gated = [
            row(3, 400.0),
            Drive::Virtual {
                polarity: Polarity::Inh,
                row: 3,
                rate_hz: 400.0,
            },
        ];
        assert_eq!(m.rate_hz(TauSelect::Default, &gated), 0.0);
    }
}
