//! The snn compiler: from the `.snn` AST to placed, quantised neurons and synapses.
//!
//! `snn-compiler` never names a particular chip. What a user of the crate needs is re-exported
//! here:
//! - [`compile()`]: lower, validate, place, quantise and run the rate checks in one call
//!   ([`Compiled`]); or the steps one by one: [`lower()`], [`validate()`] ([`NetworkInfo`]),
//!   [`place()`] ([`PlaceConfig`], [`PlaceStrategy`]), [`quantise()`].
//! - the target a back end offers: [`Target`], [`TargetSpec`], [`ArraySpec`], and its rate model
//!   ([`RateModel`], [`Drive`]).
//! - the network IR ([`Network`], [`Population`], [`Synapse`], …, typed handles [`Handle`] in
//!   [`Arena`]s), and the placement and quantisation results ([`Placement`], [`Quantized`]).
//! - the measured mismatch profile of one chip ([`MismatchProfile`], TOML).
//! - the population graph ([`NetGraph`], `petgraph`): components, excitatory loops, synapses
//!   between populations, Graphviz `dot`.
//!
//! [`dump`] stays a module, a namespace of functions: stable text dumps of IR, placement and
//! quantisation.

mod arena;
mod build;
mod compile;
pub mod dump;
mod graph;
mod ir;
mod lower;
mod place;
mod profile;
mod quant;
mod rates;
mod target;
mod validate;

pub use arena::{Arena, Handle};
pub use compile::{Compiled, compile};
pub use graph::{Edge, NetGraph};
pub use ir::{
    ArrayKind, AuxKind, ChipParam, Command, CommandId, CommandKind, GateId, GateMode, InputId,
    InputRoute, InputSource, LevelCurrents, MotorOutput, Network, Neuron, NeuronId, NeuronSettings,
    OutputId, ParamId, Pin, PlaceStrategy, Placement, PlasticGate, PlasticState, Polarity, PopCost,
    PopId, PopRole, Population, Projection, ProjectionId, ProjectionKind, QuantReport, Quantized,
    RateStats, Sensor, SensorId, Shape, Synapse, SynapseId, TauSelect, Weight,
};
pub use lower::{INVERTER_TONIC_HZ, MAX_NEURONS, MAX_SYNAPSES, lower, lower_resolved};
pub use place::{PlaceConfig, place, rate_stats};
pub use profile::{
    FORMAT_VERSION as PROFILE_FORMAT_VERSION, MAX_DURATION_S as PROFILE_MAX_DURATION_S,
    MAX_RATE_HZ as PROFILE_MAX_RATE_HZ, MismatchProfile, NeuronProfile, Protocol,
};
pub use quant::{EXACT_MAX, ROUNDING_WARN_REL, plastic_units, quantise, rounding_warnings};
pub use rates::{
    Drive, GATE_ASSUMED_HZ, INVERTER_RATES_HZ, MIN_FIRING_HZ, MISMATCH_MARGIN, RateModel,
    SATURATION,
};
pub use target::{ArraySpec, Target, TargetSpec};
pub use validate::{NetworkInfo, SynapseCounts, neuron_name, source_name, validate};
