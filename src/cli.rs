//! Argument parsing and dispatch of the `snn` subcommands.
//!
//! Exit codes: 0 success, 1 the input was wrong (diagnostics printed), 2 usage error.

use clap::{Parser, Subcommand};

/// snn: compile spiking controllers to ROLLS chip images and run them on an emulated chip.
#[derive(Parser, Debug)]
#[command(name = "snn", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Print the version of every stage of the toolchain.
    Version,
}

/// Parses the process arguments, runs the subcommand and returns the exit code.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    match cli.command {
        Command::Version => {
            println!("snn {}", env!("CARGO_PKG_VERSION"));
            0
        }
    }
}
