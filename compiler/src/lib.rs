//! The snn compiler: from the `.snn` AST to placed, quantised neurons and synapses.
//!
//! Module plan (`snn-compiler` never names a particular chip):
//! - `target`: [`target::Target`] / [`target::TargetSpec`], what a back end offers.
//! - `arena`: typed handles and arenas.
//! - `ir`: the network IR (typed handle arenas, spans beside items), placement and quantisation
//!   results.
//! - `lower/`: one lowering module per language construct.
//! - `validate`: checks against a target, all errors at once; returns `NetworkInfo`.
//! - `profile`: the measured mismatch profile (TOML) of one chip.
//! - `place/`: mismatch-aware placement and the naive baseline.
//! - `quant`: weight quantisation to the target's levels.
//! - `rates`: the target's rate model: gate-inverter drives, predicted silent/saturated drives.
//! - `graph`: the population graph ([`graph::NetGraph`], `petgraph`): components, excitatory
//!   loops, synapses between populations, Graphviz `dot`.
//! - `dump`: stable text dumps of IR, placement and quantisation.

pub mod arena;
mod build;
pub mod compile;
pub mod dump;
pub mod graph;
pub mod ir;
pub mod lower;
pub mod place;
pub mod profile;
pub mod quant;
pub mod rates;
pub mod target;
pub mod validate;

pub use compile::{Compiled, compile};
