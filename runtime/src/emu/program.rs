//! Programming the chip: AER words and the low-level API they dispatch to (latches, leak
//! selects, biases, learning).

use snn_rolls::bias::BIAS_COUNT;
use snn_rolls::circuit::PhysicalParams;
use snn_rolls::{AerWord, LtpLatch, StpLatch};

use super::neuron::{LEAK_TAU1, LEAK_TAU2, NeuronConsts};
use super::plastic::SynParams;
use super::{Chip, EmuError, NEURONS, Stimulus, address, synapse};

impl Chip {
    /// Apply one typed AER word at the current time. Stimulus words spike now; monitor,
    /// multiplexer and reset-line words are accepted and have no effect on the dynamics.
    pub fn apply(&mut self, word: AerWord) -> Result<(), EmuError> {
        match word {
            AerWord::Stimulus { row, neuron } => self.push_stimulus(Stimulus {
                t_us: self.now_us(),
                addr: address(u32::from(row), u32::from(neuron)),
            }),
            AerWord::StpLatch {
                latch,
                value,
                pre,
                post,
            } => {
                self.write_stp_latch(latch, value, pre, post);
                Ok(())
            }
            AerWord::LtpLatch {
                latch,
                value,
                pre,
                post,
            } => {
                self.write_ltp_latch(latch, value, pre, post);
                Ok(())
            }
            AerWord::LtpState { high, pre, post } => {
                self.write_ltp_state(high, pre, post);
                Ok(())
            }
            AerWord::SetTau1 { neuron } => {
                self.set_tau1(neuron);
                Ok(())
            }
            AerWord::ResetTau2Assert => {
                self.reset_tau2();
                Ok(())
            }
            AerWord::Bias { id, .. } => match word.bias_current() {
                Some(i) => self.set_bias(id, i),
                // SSP/SSN: reference settings of the bias generator, not modelled.
                None => Ok(()),
            },
            AerWord::MonitorSynapse { .. }
            | AerWord::MonitorDpi { .. }
            | AerWord::ResetAssert
            | AerWord::ResetDeassert
            | AerWord::ResetTau2Deassert
            | AerWord::MonitorMembrane { .. }
            | AerWord::Mux { .. } => Ok(()),
        }
    }

    /// Decode and apply one raw 32-bit word (as replayed from NCSRobotLib traffic).
    pub fn apply_raw(&mut self, word: u32) -> Result<(), EmuError> {
        let w = AerWord::decode(word).map_err(|error| EmuError::Decode { word, error })?;
        self.apply(w)
    }

    /// Write one latch of the non-plastic synapse (row 256 + pre of neuron post).
    pub fn write_stp_latch(&mut self, latch: StpLatch, value: bool, pre: u8, post: u8) {
        let idx = synapse(usize::from(pre), usize::from(post));
        write_bit(&mut self.stp[idx], latch.index(), value);
        // The polarity and weight latches enter `exc_bound` too.
        self.fan_dirty = true;
    }

    /// Write one latch of the plastic synapse (row pre of neuron post).
    pub fn write_ltp_latch(&mut self, latch: LtpLatch, value: bool, pre: u8, post: u8) {
        let idx = synapse(usize::from(pre), usize::from(post));
        write_bit(&mut self.ltp[idx], latch.index(), value);
        if latch == LtpLatch::Connect {
            self.fan_dirty = true;
        }
    }

    /// Write the digital weight state of a plastic synapse (w = 1 or 0).
    pub fn write_ltp_state(&mut self, high: bool, pre: u8, post: u8) {
        let idx = synapse(usize::from(pre), usize::from(post));
        self.plastic.write_state(idx, high, self.now);
    }

    /// Switch `neuron` to leak bias τ1.
    pub fn set_tau1(&mut self, neuron: u8) {
        self.state[usize::from(neuron)].leak = LEAK_TAU1;
        self.wake_now(neuron);
    }

    /// Put every neuron back on leak bias τ2.
    pub fn reset_tau2(&mut self) {
        for s in self.state.iter_mut() {
            s.leak = LEAK_TAU2;
        }
    }

    /// Program bias `id` to `current` A (the current a bias word's coarse/fine code gives).
    pub fn set_bias(&mut self, id: u8, current: f64) -> Result<(), EmuError> {
        let i = usize::from(id);
        if i >= BIAS_COUNT {
            return Err(EmuError::BadBiasId(id));
        }
        let mut b = self.biases;
        b[i] = current;
        self.set_biases(&b)
    }

    /// Program all 67 biases at once (currents in A by id).
    pub fn set_biases(&mut self, b: &[f64; BIAS_COUNT]) -> Result<(), EmuError> {
        let params = PhysicalParams::from_biases(b)?;
        self.biases = *b;
        self.params = params;
        for n in 0..NEURONS {
            self.consts[n] = NeuronConsts::rebuild(&self.params, &self.mm, n, &mut self.consts[n]);
        }
        // Weights, gains and refractory periods enter `exc_bound`.
        self.fan_dirty = true;
        // A bias change can move the rest point (I_dc): let every neuron re-check.
        for n in 0..NEURONS {
            self.wake_now(n as u8);
        }
        Ok(())
    }

    /// Freeze (false) or resume (true) learning in the plastic array.
    pub fn set_learning(&mut self, on: bool) {
        let (l, mm) = (&self.params.learn, &self.mm);
        self.plastic
            .set_learning(on, self.now, |idx| SynParams::new(l, &mm.ltp[idx]));
    }

    /// Whether learning is on.
    pub fn learning(&self) -> bool {
        self.plastic.learning()
    }
}

/// Sets (`value`) or clears bit `index` of a latch byte.
fn write_bit(byte: &mut u8, index: u8, value: bool) {
    let bit = 1u8 << index;
    if value {
        *byte |= bit;
    } else {
        *byte &= !bit;
    }
}
