//! Argument parsing and dispatch of the `snn` subcommands.
//!
//! Exit codes: 0 success, 1 the input was wrong (diagnostics printed) or a run failed,
//! 2 usage error or unreadable file. Every subcommand is documented in `docs/cli.md`.

use std::path::PathBuf;

use clap::{Parser, Subcommand};

use crate::pipeline;
use crate::render::render_diagnostics;
use crate::{image_cmds, run_cmds};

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
    /// Check `.snn` files: parse, resolve names, check sizes, weights and units.
    Check {
        /// The files to check.
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
    /// Print a `.snn` file in canonical formatting.
    Fmt {
        /// The file to format.
        file: PathBuf,
        /// Print nothing; exit 1 if the file is not in canonical formatting.
        #[arg(long)]
        check: bool,
    },
    /// Compile a `.snn` file into a ROLLS chip image (or print a stage with `--emit`).
    Compile {
        /// The `.snn` source.
        file: PathBuf,
        /// Measured mismatch profile of the target chip (`snn profile`); default: an ideal chip.
        #[arg(long)]
        profile: Option<PathBuf>,
        /// How logical neurons are placed on physical ones.
        #[arg(long, value_enum, default_value = "mismatch")]
        placement: image_cmds::Placement,
        /// Placement seed (breaks ties between equal measured rates).
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Output file (written atomically).
        #[arg(short, long)]
        out: Option<PathBuf>,
        /// What to produce.
        #[arg(long, value_enum, default_value = "image")]
        emit: image_cmds::Emit,
    },
    /// Print a readable summary of a `.rolls` image (or its JSON form).
    Inspect {
        /// The image.
        image: PathBuf,
        /// Print JSON (documented in docs/image-format.md).
        #[arg(long)]
        json: bool,
    },
    /// Show what changed between two `.rolls` images (exit 0 if identical, 1 if not).
    Diff {
        /// The old image.
        a: PathBuf,
        /// The new image.
        b: PathBuf,
    },
    /// Measure an emulated chip's mismatch with the paper's protocol (every neuron at 200 Hz
    /// for 2 s) and write the profile the compiler reads.
    Profile {
        /// The emulated chip instance (its frozen mismatch).
        #[arg(long)]
        chip: u64,
        /// Output profile (TOML, written atomically).
        #[arg(short, long)]
        out: Option<PathBuf>,
        /// Print a JSON summary on stdout instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Run an experiment in closed loop: a `.rolls` image, or a `.snn` file (profiled on the
    /// chip and compiled with that profile first), on an emulated chip with the Pushbot.
    Run {
        /// A `.rolls` image or a `.snn` source.
        input: PathBuf,
        /// The emulated chip instance; default: the experiment's `chip_seed`.
        #[arg(long)]
        chip: Option<u64>,
        /// The experiment file (TOML, docs/experiments.md).
        #[arg(long)]
        experiment: PathBuf,
        /// Output folder for traces, summary and figures.
        #[arg(long)]
        out: PathBuf,
        /// Placement strategy (for a `.snn` input).
        #[arg(long, value_enum, default_value = "mismatch")]
        placement: image_cmds::Placement,
        /// Placement seed (for a `.snn` input).
        #[arg(long, default_value_t = 0)]
        seed: u64,
    },
    /// Reproduce the paper: profile a chip, compile examples/controller.snn for it, run the
    /// sweep, stop-and-go and learning experiments and print the results next to the paper's.
    Demo {
        /// The emulated chip instance.
        #[arg(long, default_value_t = 1)]
        chip: u64,
        /// Output folder (one subfolder per experiment).
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Folder with `controller.snn` and `experiments/`; default: `examples/` here, else the
        /// source tree's.
        #[arg(long)]
        examples: Option<PathBuf>,
        /// How the controller is placed (`naive` for the comparison with mismatch-aware).
        #[arg(long, value_enum, default_value = "mismatch")]
        placement: image_cmds::Placement,
    },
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
        Command::Check { files } => run_check(&files),
        Command::Fmt { file, check } => run_fmt(&file, check),
        Command::Compile {
            file,
            profile,
            placement,
            seed,
            out,
            emit,
        } => image_cmds::compile(&image_cmds::CompileArgs {
            file: &file,
            profile: profile.as_deref(),
            placement,
            seed,
            out: out.as_deref(),
            emit,
        }),
        Command::Inspect { image, json } => image_cmds::inspect(&image, json),
        Command::Diff { a, b } => image_cmds::diff(&a, &b),
        Command::Profile { chip, out, json } => run_cmds::profile(&run_cmds::ProfileArgs {
            chip,
            out: out.as_deref(),
            json,
        }),
        Command::Run {
            input,
            chip,
            experiment,
            out,
            placement,
            seed,
        } => run_cmds::run(&run_cmds::RunArgs {
            input: &input,
            chip,
            experiment: &experiment,
            out: &out,
            placement,
            seed,
        }),
        Command::Demo {
            chip,
            out,
            examples,
            placement,
        } => run_cmds::demo(&run_cmds::DemoArgs {
            chip,
            out: &out,
            examples: examples.as_deref(),
            placement,
        }),
    }
}

/// Reads a source file through [`pipeline::read_source`]: `Ok(text)`, or the exit code after
/// printing why not (2: cannot read, 1: not UTF-8).
fn read_source(path: &std::path::Path) -> Result<String, i32> {
    pipeline::read_source(path).map_err(|f| {
        eprint!("{}", f.report);
        f.code
    })
}

/// `snn check FILE...`: 0 if every file is clean, 1 if any has diagnostics, 2 if unreadable.
fn run_check(files: &[PathBuf]) -> i32 {
    let mut worst = 0;
    for path in files {
        let name = path.display().to_string();
        let src = match read_source(path) {
            Ok(s) => s,
            Err(code) => {
                worst = worst.max(code);
                continue;
            }
        };
        let diags = match snn_lang::parse(&src) {
            Ok(file) => {
                let (res, diags) = snn_lang::analyse(&file);
                if diags.is_empty() {
                    println!("{name}: ok ({} neurons)", res.neuron_count());
                }
                diags
            }
            Err(diags) => diags,
        };
        if !diags.is_empty() {
            eprint!("{}", render_diagnostics(&name, &src, &diags));
            let n = diags.len();
            eprintln!("{name}: {n} error{}", if n == 1 { "" } else { "s" });
            worst = worst.max(1);
        }
    }
    worst
}

/// `snn fmt FILE [--check]`: prints the canonical form (or checks that the file is in it).
fn run_fmt(path: &std::path::Path, check: bool) -> i32 {
    let src = match read_source(path) {
        Ok(s) => s,
        Err(code) => return code,
    };
    match snn_lang::format_source(&src) {
        Ok(text) if check => {
            if text == src {
                0
            } else {
                eprintln!(
                    "{}: not in canonical formatting (run `snn fmt`)",
                    path.display()
                );
                1
            }
        }
        Ok(text) => {
            print!("{text}");
            0
        }
        Err(diags) => {
            eprint!(
                "{}",
                render_diagnostics(&path.display().to_string(), &src, &diags)
            );
            1
        }
    }
}
