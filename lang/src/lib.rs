//! The `.snn` language front end.
//!
//! Module plan (`snn-lang` knows nothing about chips):
//! - `codes`: the registry of diagnostic codes and their meanings ([`codes::Code`]).
//! - `diag`: diagnostics as data ([`Diagnostic`], [`Span`]).
//! - `grammar/snn.pest` + `parser`: pest grammar and the conversion to the owned AST.
//! - `ast`: the owned syntax tree with byte spans (no pest types in public signatures).
//! - `dump`: the stable text form of the AST used by snapshot tests.
//! - `check`: name resolution and semantic checks reporting every error at once.
//! - `eval`: constant evaluation and [`Resolved`] (constant values, population sizes),
//!   shared with the lowering so integer semantics live in one place.
//! - `report`: [`Report`], the adapter that lets miette render a diagnostic.
//! - `fmt`: the canonical pretty printer used by `snn fmt`.
//!
//! Two modules are public namespaces: [`ast`] (the syntax tree's many types) and [`codes`] (one
//! constant per diagnostic code). Everything else a user needs is re-exported below, flat.

pub mod ast;
mod check;
pub mod codes;
mod diag;
mod dump;
mod eval;
mod fmt;
mod parser;
mod report;

pub use check::{
    MAX_LEVEL, MAX_RATE_HZ, MOTOR_LIMIT, SENSOR_RANGE_LIMIT, WINDOW_RANGE_S, analyse, check,
    resolve,
};
pub use codes::Code;
pub use diag::{Diagnostic, Label, Severity, Span, line_col};
pub use eval::{
    DEFAULT_WTA_POOL, DeclaredPopId, MAX_ELABORATION, PopInfo, PopKind, ReadoutSynapse, Resolved,
    check_within,
};
pub use fmt::{format_file, format_source};
pub use parser::{MAX_DEPTH, parse};
pub use report::{LONG_LINE, LONG_WORD, Report};
