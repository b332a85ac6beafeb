//! The `.snn` language front end.
//!
//! Module plan (`snn-lang` knows nothing about chips):
//! - `codes`: the registry of diagnostic codes and their meanings ([`codes::Code`]).
//! - `diag`: diagnostics as data ([`diag::Diagnostic`], [`diag::Span`]).
//! - `grammar/snn.pest` + `parser`: pest grammar and the conversion to the owned AST.
//! - `ast`: the owned syntax tree with byte spans (no pest types in public signatures).
//! - `dump`: the stable text form of the AST used by snapshot tests.
//! - `check`: name resolution and semantic checks reporting every error at once.
//! - `eval`: constant evaluation and [`eval::Resolved`] (constant values, population sizes),
//!   shared with the lowering so integer semantics live in one place.
//! - `report`: [`report::Report`], the adapter that lets miette render a diagnostic.
//! - `fmt`: the canonical pretty printer used by `snn fmt`.

pub mod ast;
pub mod check;
pub mod codes;
pub mod diag;
pub mod dump;
pub mod eval;
pub mod fmt;
pub mod parser;
pub mod report;

pub use check::{analyse, check, resolve};
pub use codes::Code;
pub use diag::{Diagnostic, Label, Severity, Span};
pub use eval::{DeclaredPopId, PopInfo, PopKind, Resolved};
pub use fmt::{format_file, format_source};
pub use parser::parse;
