//! The ROLLS back end (`snn-rolls` runs nothing; the emulator lives in `snn-runtime`).
//!
//! - [`spec`]: the chip's facts (256 neurons, rows, levels, address map, default biases);
//!   `impl Target for Rolls`.
//! - [`bias`]: the 67 biases (ids, names, groups) and their coarse/fine current codes.
//! - [`circuit`]: circuit constants and the bias <-> physical parameter mapping.
//! - [`aer`]: the typed AER words (stimuli, latch writes, τ selects, bias words), exact encode
//!   and decode of the 32-bit word.
//! - [`image`]: [`image::ChipImage`], plain data, with its invariants.
//! - [`emit`]: from the compiler's outputs to a checked image (design rules, params -> biases).
//! - [`binary`], [`text`]: the `.rolls` file and the readable text form, both read and write.
//! - [`rates`]: the rate model the compiler's rate checks use (`Target::rate_model`).
//! - [`program`]: the AER programming stream of an image and its decoder (the load path).
//! - [`inspect`]: summary, JSON and diff for `snn inspect` / `snn diff`.
//!
//! Data flow: `emit` → `ChipImage` → `binary::encode` (file) / `text::to_text` (review) /
//! `program::encode` (chip); loading goes `binary::decode` → `program::replay`.

pub mod aer;
pub mod bias;
pub mod binary;
pub mod circuit;
pub mod emit;
pub mod image;
pub mod inspect;
pub mod program;
pub mod rates;
pub mod spec;
pub mod text;
