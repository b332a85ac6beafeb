//! The recurrent fan-out: per pre neuron the posts its spikes reach through the connect
//! latches, per post neuron its input flags and the bound of its excitatory input.

use super::neuron::{dpi, stp_weight};
use super::{Chip, NEURONS, stp_bit, synapse};

/// The bits of [`Chip`]'s per-neuron input flags (rebuilt with the fan-out).
pub(super) mod in_flag {
    /// Any recurrent input (its soma steps are capped at the window).
    pub const FAN: u8 = 1;
    /// An excitatory (or plastic) recurrent input: only these need the window cap while
    /// the soma is pinned at the floor (a late inhibitory spike changes nothing there but
    /// the DPI, which gets it exactly).
    pub const EXC: u8 = 2;
    /// A recurrent plastic input (the fast integrator records the membrane).
    pub const LTP: u8 = 4;
}

impl Chip {
    pub(super) fn rebuild_fanout(&mut self) {
        for f in self.fan_stp.iter_mut().chain(self.fan_ltp.iter_mut()) {
            f.clear();
        }
        self.inputs.iter_mut().for_each(|x| *x = 0);
        for post in 0..NEURONS {
            for pre in 0..NEURONS {
                let idx = synapse(pre, post);
                if self.stp[idx] & stp_bit::CONNECT != 0 {
                    self.fan_stp[pre].push(post as u8);
                    self.inputs[post] |= in_flag::FAN;
                    if self.stp[idx] & stp_bit::EXC != 0 {
                        self.inputs[post] |= in_flag::EXC;
                    }
                }
                if self.ltp[idx] & 1 != 0 {
                    self.fan_ltp[pre].push(post as u8);
                    self.inputs[post] |= in_flag::FAN | in_flag::EXC | in_flag::LTP;
                }
            }
        }
        for post in 0..NEURONS {
            self.exc_bound[post] = self.exc_bound_of(post);
        }
        self.fan_dirty = false;
    }

    /// [`Chip::exc_bound`] of neuron `post` (the latches and constants as they are now).
    fn exc_bound_of(&self, post: usize) -> ([f64; 5], u64) {
        let c = &self.consts[post];
        let rise = |k: usize| c.gain[k] * (1.0 - c.decay_pow(k, c.pulse[k]));
        let (mut npdpie, mut pdpie, mut gap) = (0.0, 0.0, u64::MAX);
        for pre in 0..NEURONS {
            let idx = synapse(pre, post);
            let bits = self.stp[idx];
            let exc = bits & stp_bit::CONNECT != 0 && bits & stp_bit::EXC != 0;
            let ltp = self.ltp[idx] & 1 != 0;
            if exc {
                npdpie += stp_weight(bits, &self.mm.stp[idx], &self.params);
            }
            if ltp {
                pdpie += self.syn_params(idx).i_w_high;
            }
            if exc || ltp {
                gap = gap.min(self.consts[pre].n_ref.saturating_add(1));
            }
        }
        let mut unit = [0.0; 5];
        unit[dpi::NPDPIE] = rise(dpi::NPDPIE) * npdpie;
        unit[dpi::PDPIE] = rise(dpi::PDPIE) * pdpie;
        (unit, gap)
    }
}
