//! The `snn` command line: argument parsing, files, rendering diagnostics, progress.
//! All logic lives in the library crates; this crate only does I/O at the edges.
#![allow(clippy::print_stdout, clippy::print_stderr)]

pub mod cli;
pub mod fsio;
pub mod image_cmds;
pub mod pipeline;
pub mod render;
pub mod run_cmds;
pub mod source_cmds;
pub mod suite_cmd;
