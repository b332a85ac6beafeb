//! The ROLLS back end.
//!
//! Module plan (`snn-rolls` runs nothing):
//! - `spec`: the chip's facts (256 neurons, arrays, 67 biases, address map); `impl Target for Rolls`.
//! - `aer`: the AER programming words (bias words, latch writes, stimuli), encode and decode.
//! - `image`: `ChipImage`, plain data.
//! - `emit`: from the compiler's outputs to a checked image.
//! - `binary`, `text`: the `.rolls` file and the readable text form, both read and write.

pub mod aer;
pub mod bias;
pub mod binary;
pub mod circuit;
pub mod emit;
pub mod image;
pub mod inspect;
pub mod program;
pub mod spec;
pub mod text;
