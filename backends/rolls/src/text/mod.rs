//! The readable text form of a [`ChipImage`]: used in snapshots, reviews and `snn inspect`, and
//! read back by [`from_text`] (text → image → text is the identity for text this module wrote).
//!
//! One line per item, sections in a fixed order, items in a stable order (populations and
//! routes in image order, biases by id, neurons by physical index, synapses by (post, pre)).
//! Strings are double-quoted with `\"`, `\\`, `\n`, `\t` escapes; numbers are printed in Rust's
//! shortest round-trip form, so parsing gives the same bits back. `#` starts a comment; the
//! writer adds comments (logical names, levels) that the parser ignores. Parse errors and
//! invalid images are reported as `line:col: message`.
//!
//! ```text
//! rolls-image 2
//! [meta]          compiler, source (blake3 hex), profile, seed, placement
//! [populations]   pop "NAME" 1d N | 2d R C [aux] phys P0 P1 ...
//! [biases]        bias ID NAME coarse C fine F high|low normal|cascode n|p on|off current I default|param|weights
//! [neurons]       neuron N used|unused tau1|tau2           (neurons that are used or on τ1)
//! [non-plastic]   syn pre J post I connect exc w0 w1 broadcast   (the latches that are set)
//! [plastic]       syn pre J post I connect broadcast high
//! [sensors]       sensor "NAME" channel "CH" lo X hi Y bins B
//! [commands]      command "NAME" select N | switch
//! [routes]        route tonic | sensor "S" BIN | command "C" [VALUE]  neuron N row R rate HZ
//! [taps]          tap "MOTOR" window S gain G [clamp LO HI] neurons N0 N1 ...
//! ```

/// Section headers in their required order.
pub const SECTIONS: [&str; 10] = [
    "meta",
    "populations",
    "biases",
    "neurons",
    "non-plastic",
    "plastic",
    "sensors",
    "commands",
    "routes",
    "taps",
];

/// A located text error: 1-based line and column (in characters).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{line}:{col}: {message}")]
pub struct TextError {
    /// 1-based line.
    pub line: usize,
    /// 1-based column.
    pub col: usize,
    /// What is wrong.
    pub message: String,
}

mod parse;
mod write;

pub use parse::from_text;
pub(crate) use write::hex;
pub use write::to_text;
