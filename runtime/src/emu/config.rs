//! The configuration of an emulated chip: mismatch strengths and the integrator.

use super::mismatch::MismatchSpec;
use super::neuron::FastTol;

/// Which integrator the chip uses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Integrator {
    /// Forward Euler at the 10 µs tick (the numpy reference).
    Reference,
    /// The reference with `k` forward-Euler substeps of `DT/k` per tick (events, pulse ends,
    /// refractory counts and spike times stay on the tick grid;
    /// `NeuronState::step_reference_sub`): a convergence study of the reference's own
    /// first-order error. `ReferenceSub(1)` is `Reference`, bit for bit.
    ReferenceSub(u32),
    /// Exact synapses; soma exact where separable, Dormand–Prince 5(4) around I_ath.
    Fast(FastTol),
}

/// Configuration of an emulated chip instance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChipConfig {
    /// Mismatch strengths.
    pub mismatch: MismatchSpec,
    /// Integrator.
    pub integrator: Integrator,
    /// Fast integrator: recurrent spikes are exchanged every this many ticks, and a neuron with
    /// recurrent inputs never steps further than this (so a recurrent spike reaches its post's
    /// soma at most this late; its synapse gets it exactly).
    pub window_ticks: u64,
}

impl Default for ChipConfig {
    fn default() -> Self {
        ChipConfig {
            mismatch: MismatchSpec::default(),
            integrator: Integrator::Fast(FastTol::default()),
            window_ticks: 128,
        }
    }
}

impl ChipConfig {
    /// The default configuration with the reference integrator.
    pub fn reference() -> Self {
        ChipConfig {
            integrator: Integrator::Reference,
            ..Self::default()
        }
    }

    /// The default configuration with the reference integrator at `k` substeps per tick
    /// ([`Integrator::ReferenceSub`]).
    pub fn reference_sub(k: u32) -> Self {
        ChipConfig {
            integrator: Integrator::ReferenceSub(k),
            ..Self::default()
        }
    }
}
