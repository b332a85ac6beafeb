//! The runtime: an emulated ROLLS chip in closed loop with a Pushbot plant.
//!
//! Module plan (`snn-runtime` never parses `.snn` source):
//! - `emu/`: the emulated chip (DPI neurons, synapse arrays, bistable plastic synapses,
//!   mismatch frozen per chip seed), programmed only by replaying AER words.
//! - `profile`: the paper's mismatch-measurement protocol.
//! - `plant`: the Pushbot turning in place; `robot`: the `Robot` boundary (Pushbot command set).
//! - `interface`: IMU bins to stimulation, spike counts to motor commands.
//! - `experiment`, `metrics`, `trace`, `plot`: closed-loop runs and what they produce.
//! - `session`: an image loaded on the emulated chip through AER, run in an experiment.

pub mod emu;
pub mod experiment;
pub mod interface;
pub mod learned;
pub mod metrics;
pub mod output;
pub mod plant;
pub mod plot;
pub mod profile;
pub mod robot;
pub mod session;
pub mod suite;
pub mod trace;
