//! The `.snn` language front end.
//!
//! Module plan (`snn-lang` knows nothing about chips):
//! - `diag`: diagnostics as data ([`diag::Diagnostic`], [`diag::Span`]).
//! - `grammar/snn.pest` + `parser`: pest grammar and the conversion to the owned AST.
//! - `ast`: the owned syntax tree with byte spans (no pest types in public signatures).
//! - `check`: name resolution and semantic checks reporting every error at once.
//! - `fmt`: the canonical pretty printer used by `snn fmt`.

pub mod diag;

pub use diag::{Diagnostic, Label, Severity, Span};
