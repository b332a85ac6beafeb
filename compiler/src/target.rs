//! What a compilation target offers, as plain data: the compiler validates, places and quantises
//! against a [`TargetSpec`] and never names a particular chip.
//!
//! Designed so that a multi-core chip with per-core shared parameters and limited fan-in
//! (DYNAP-SE: 4 cores of 256 neurons, 64 input CAM entries per neuron) fits without a rewrite:
//! parameter-sharing domains are [`TargetSpec::cores`], and fan-in limits are per array.

use std::ops::Range;

use crate::ir::{Network, Quantized};
use crate::rates::RateModel;

/// A compilation target (implemented by each back end, e.g. `snn_rolls::Rolls`).
pub trait Target {
    /// The facts the compiler needs about this target.
    fn spec(&self) -> &TargetSpec;

    /// The target's rate model at the program's parameters and quantised levels, if it has
    /// one; `None` (the default, or parameters the back end will reject) skips the rate checks.
    fn rate_model(&self, _net: &Network, _q: &Quantized) -> Option<Box<dyn RateModel>> {
        None
    }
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
    /// Largest synaptic current any weight level can be set to, in unit weights (one unit =
    /// the current of level 1 at the default level currents 1, 2, 3, 4). Real weights whose
    /// magnitude exceeds it are rejected by quantisation. Added for `quant`; a back end derives
    /// it from its bias generator range (ROLLS-like test target: 8.0).
    pub max_level_current: f64,
}

/// A spec is itself a target: handy for tests, benchmarks and targets described by data.
impl Target for TargetSpec {
    fn spec(&self) -> &TargetSpec {
        self
    }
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

impl TargetSpec {
    /// Number of weight levels of one sign on the static array.
    pub fn levels(&self, inhibitory: bool) -> u8 {
        if inhibitory {
            self.inh_levels
        } else {
            self.exc_levels
        }
    }

    /// Number of virtual input rows of one sign per neuron.
    pub fn virtual_rows(&self, inhibitory: bool) -> u8 {
        if inhibitory {
            self.virtual_inh_rows
        } else {
            self.virtual_exc_rows
        }
    }
}

/// A single-core target with an all-to-all static array (both signs) and an all-to-all,
/// excitatory-only plastic array, 4 + 4 weight levels, 4 + 4 virtual rows, per-neuron τ select
/// and levels up to 8 unit weights: the shape of ROLLS. The ROLLS back end builds its spec from
/// this, and the compiler's unit tests, integration tests and benches use it as their test
/// target (so the compiler never depends on a back end).
impl TargetSpec {
    /// That target, named `name`, with `neurons` neurons in the one core `0..neurons`.
    pub fn single_core(name: &str, neurons: u32) -> TargetSpec {
        TargetSpec {
            name: name.into(),
            neurons,
            cores: std::iter::once(0..neurons).collect(),
            static_array: ArraySpec {
                name: "non-plastic".into(),
                max_fan_in: None,
                excitatory_only: false,
                plastic: false,
            },
            plastic_array: Some(ArraySpec {
                name: "plastic".into(),
                max_fan_in: None,
                excitatory_only: true,
                plastic: true,
            }),
            exc_levels: 4,
            inh_levels: 4,
            virtual_exc_rows: 4,
            virtual_inh_rows: 4,
            per_neuron_tau_select: true,
            max_level_current: 8.0,
        }
    }
}

/// The unit tests' target: [`TargetSpec::single_core`] named `TEST`.
#[cfg(test)]
pub(crate) fn test_spec(neurons: u32) -> TargetSpec {
    TargetSpec::single_core("TEST", neurons)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spec_is_a_target_and_reports_per_sign_resources() {
        let spec = test_spec(256);
        let t: &dyn Target = &spec;
        assert_eq!(t.spec().neurons, 256);
        assert_eq!(spec.levels(false), 4);
        assert_eq!(spec.virtual_rows(true), 4);
    }
}
