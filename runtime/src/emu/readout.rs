//! Reading the chip's state: debug read-outs of the neurons and plastic synapses, and the
//! plastic array read back by spikes as a host does it on the real chip.

use snn_rolls::bias;

use super::neuron::NeuronState;
use super::plastic::SynParams;
use super::{Chip, EmuError, NEURONS, address, regular_train, stp_bit, synapse};

/// Sub-threshold common input used by [`Chip::read_plastic_by_spikes`] (A): alone it brings
/// I_mem to ≈0.3 nA, below the positive-feedback threshold; one high plastic synapse driven at
/// 1 kHz adds ≈0.13 nA of input and makes the neuron fire.
pub const READOUT_DC: f64 = 80e-12;

impl Chip {
    /// Debug read-out of a plastic synapse: its analog state w ∈ [0, 1] now.
    pub fn plastic_weight(&self, pre: u8, post: u8) -> f64 {
        let idx = synapse(usize::from(pre), usize::from(post));
        self.plastic.weight(idx, self.now, &self.syn_params(idx))
    }

    /// Debug read-out of a plastic synapse's digital state (w > θ_w).
    pub fn plastic_state(&self, pre: u8, post: u8) -> bool {
        let idx = synapse(usize::from(pre), usize::from(post));
        let p = self.syn_params(idx);
        self.plastic.weight(idx, self.now, &p) > p.theta_w
    }

    pub(super) fn syn_params(&self, idx: usize) -> SynParams {
        SynParams::new(&self.params.learn, &self.mm.ltp[idx])
    }

    /// The full dynamic state of `neuron` (debugging and white-box tests).
    pub fn neuron_state(&self, neuron: u8) -> &NeuronState {
        &self.state[usize::from(neuron)]
    }

    /// Membrane current I_mem of `neuron` (A) at its own time.
    pub fn membrane(&self, neuron: u8) -> f64 {
        self.state[usize::from(neuron)].i_mem
    }

    /// Current of DPI class `k` ([`dpi`](super::neuron::dpi): 0 NPDPIE .. 4 VDPII) of
    /// `neuron` (A) at its own time; `None` for a `k` that is no DPI class.
    pub fn dpi_current(&self, neuron: u8, k: usize) -> Option<f64> {
        self.state[usize::from(neuron)].dpi.get(k).map(|d| d.i)
    }

    /// Soma integration steps taken so far by all neurons (statistics for the benchmarks).
    pub fn soma_steps(&self) -> u64 {
        self.state.iter().map(|s| s.steps).sum()
    }

    /// Rejected step attempts of the fast integrator so far (statistics for the benchmarks).
    pub fn rejected_steps(&self) -> u64 {
        self.state.iter().map(|s| s.rejects).sum()
    }

    /// Calcium of `neuron` now (A).
    pub fn calcium(&self, neuron: u8) -> f64 {
        let n = usize::from(neuron);
        self.state[n].ca_at(&self.consts[n], self.now)
    }

    /// The slow spike-based read-out of the plastic array, as a host must do it on the real
    /// chip (which has no digital read-back of the weight states): for each requested row
    /// (pre-synaptic index j), every neuron gets a 1 kHz burst of 150 ms on its plastic row j
    /// while a common sub-threshold current I_dc = [`READOUT_DC`] is on; a neuron whose synapse
    /// j is high then fires (≥ 3 spikes), one with a low synapse stays silent.
    ///
    /// Learning is frozen and the connect latches of both arrays are cleared during the
    /// read-out (on a chip: 2 × 65536 latch words before and after), then everything is
    /// restored, including the biases; the membrane and synaptic state and the chip clock are
    /// not (the read-out takes 0.47 s of chip time per row). Returns one 256-entry row of
    /// states per requested row, in request order.
    pub fn read_plastic_by_spikes(&mut self, rows: &[u8]) -> Result<Vec<Vec<bool>>, EmuError> {
        let saved_biases = self.biases;
        let saved_learning = self.learning();
        let saved_stp = self.stp.clone();
        let saved_ltp = self.ltp.clone();
        self.set_learning(false);
        for b in self.stp.iter_mut() {
            *b &= !stp_bit::CONNECT;
        }
        for b in self.ltp.iter_mut() {
            *b &= !1;
        }
        self.fan_dirty = true;
        self.set_bias(bias::id::IF_DC_P, READOUT_DC)?;
        let mut result = Vec::with_capacity(rows.len());
        let mut out = Vec::new();
        for &row in rows {
            let t0 = self.now_us() + 50_000;
            let t1 = t0 + 150_000;
            self.run_until(t0, &mut out);
            for n in 0..NEURONS as u32 {
                self.push_stimuli(regular_train(
                    address(u32::from(row), n),
                    1000.0,
                    0.0,
                    t0,
                    t1,
                ))?;
            }
            out.clear();
            self.run_until(t1 + 20_000, &mut out);
            let mut counts = vec![0u32; NEURONS];
            for e in &out {
                counts[usize::from(e.neuron)] += 1;
            }
            result.push(counts.iter().map(|&c| c >= 3).collect());
            out.clear();
            self.run_until(t1 + 270_000, &mut out);
        }
        self.stp = saved_stp;
        self.ltp = saved_ltp;
        self.fan_dirty = true;
        self.set_biases(&saved_biases)?;
        self.set_learning(saved_learning);
        Ok(result)
    }
}
