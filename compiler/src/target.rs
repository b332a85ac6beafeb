//! What a compilation target offers, as plain data: the compiler validates, places and quantises
//! against a [`TargetSpec`] and never names a particular chip.
//!
//! Designed so that a multi-core chip with per-core shared parameters and limited fan-in
//! (DYNAP-SE: 4 cores of 256 neurons, 64 input CAM entries per neuron) fits without a rewrite:
//! parameter-sharing domains are [`TargetSpec::cores`], and fan-in limits are per array.

use std::ops::Range;

/// A compilation target (implemented by each back end, e.g. `snn_rolls::Rolls`).
pub trait Target {
    /// The facts the compiler needs about this target.
    fn spec(&self) -> &TargetSpec;
}

/// The resources of one target.
#[derive(Clone, Debug, PartialEq)]
pub struct TargetSpec {
    /// Short name used in messages, e.g. `ROLLS`.
    pub name: String,
    /// Number of physical neurons, numbered `0..neurons`.
    pub neurons: u32,
    /// Parameter-sharing domains: every analog parameter is shared by the neurons of one core.
    /// ROLLS has one core `0..256`.
    pub cores: Vec<Range<u32>>,
    /// The non-plastic (static) synapse array between on-chip neurons.
    pub static_array: ArraySpec,
    /// The plastic (learning) synapse array, if the target has one.
    pub plastic_array: Option<ArraySpec>,
    /// Number of distinct excitatory weight levels of the static array (ROLLS: 4).
    pub exc_levels: u8,
    /// Number of distinct inhibitory weight levels of the static array (ROLLS: 4).
    pub inh_levels: u8,
    /// Virtual (external-input) excitatory synapse rows per neuron (ROLLS: 4).
    pub virtual_exc_rows: u8,
    /// Virtual (external-input) inhibitory synapse rows per neuron (ROLLS: 4).
    pub virtual_inh_rows: u8,
    /// Whether each neuron can select one of two leak time constants (ROLLS: τ1/τ2).
    pub per_neuron_tau_select: bool,
}

/// One synapse array.
#[derive(Clone, Debug, PartialEq)]
pub struct ArraySpec {
    /// Name used in messages and dumps, e.g. `non-plastic`.
    pub name: String,
    /// Maximum number of distinct pre-synaptic neurons per post neuron; `None` = all-to-all
    /// (one synapse for every (pre, post) pair, as on ROLLS).
    pub max_fan_in: Option<u32>,
    /// True if the array only has excitatory synapses (ROLLS plastic array).
    pub excitatory_only: bool,
    /// True if the array's synapses are plastic (bistable, learned on chip).
    pub plastic: bool,
}
