//! The `.snn` language front end.
//!
//! Module plan (`snn-lang` knows nothing about chips):
//! - `diag`: diagnostics as data ([`diag::Diagnostic`], [`diag::Span`]).
//! - `grammar/snn.pest` + `parser`: pest grammar and the conversion to the owned AST.
//! - `ast`: the owned syntax tree with byte spans (no pest types in public signatures).
//! - `dump`: the stable text form of the AST used by snapshot tests.
//! - `check`: name resolution and semantic checks reporting every error at once.
//! - `fmt`: the canonical pretty printer used by `snn fmt`.

pub mod ast;
pub mod diag;
pub mod dump;
pub mod parser;

pub use diag::{Diagnostic, Label, Severity, Span};
pub use parser::parse;
