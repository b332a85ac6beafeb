//! Argument parsing and dispatch of the `snn` subcommands.
//!
//! Exit codes: 0 success, 1 anything wrong: the input (diagnostics printed), the arguments
//! (clap's message), a file that cannot be read or written, a failed run; 130 a run, demo or
//! suite stopped by Ctrl-C. Every subcommand is documented in `docs/cli.md`.

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

use clap::{Parser, Subcommand};

use crate::source_cmds::FmtMode;
use crate::{image_cmds, run_cmds, snapshot_cmd, source_cmds, suite_cmd};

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
    /// Print the version, the file formats it reads and writes and the target it knows
    /// (`--version` prints only the version).
    Version,
    /// Check that `.snn` files compile: every check of `snn compile` (default target, no
    /// `--profile`), no image written.
    Check {
        /// The files to check.
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
    /// Print a `.snn` file in canonical formatting, or check or rewrite files in place.
    Fmt {
        /// The files to format (one without `--check`/`--write`).
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Write nothing; list the files not in canonical formatting and exit 1 if any.
        #[arg(long, conflicts_with = "write")]
        check: bool,
        /// Rewrite the files not in canonical formatting in place (atomically) and list them.
        #[arg(long)]
        write: bool,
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
        /// With `--emit aer`: the words as text, one `index  0xWORD  meaning` line each
        /// (stdout, or `-o`), instead of the binary stream.
        #[arg(long)]
        listing: bool,
    },
    /// Print a readable summary of a `.rolls` image (or its JSON form).
    Inspect {
        /// The image.
        image: PathBuf,
        /// Print JSON (documented in docs/image-format.md).
        #[arg(long)]
        json: bool,
    },
    /// Show what changed between two `.rolls` images, or between sources (`.snn`) and
    /// placement snapshots (`.snap`) in logical terms (exit 0 if identical, 1 if not).
    Diff {
        /// The old image, source or snapshot.
        a: PathBuf,
        /// The new image, source or snapshot.
        b: PathBuf,
        /// Compile settings for `.snn` inputs.
        #[command(flatten)]
        settings: snapshot_cmd::SettingsFlags,
    },
    /// Snapshot tests of placements: compile every `.snn` under the paths and compare with
    /// `snapshots/NAME.snap` beside it (exit 0 if all match, 1 if not; docs/snapshots.md).
    Snapshot {
        /// Files and folders to search for `.snn` programs.
        #[arg(required = true)]
        paths: Vec<PathBuf>,
        /// Compile settings for `.snn` inputs.
        #[command(flatten)]
        settings: snapshot_cmd::SettingsFlags,
        /// Write every snapshot that differs or is missing.
        #[arg(long, conflicts_with_all = ["accept", "reject"])]
        update: bool,
        /// With `--update`: remove snapshots whose program is gone.
        #[arg(long, requires = "update")]
        prune: bool,
        /// Keep every pending `NAME.snap.new` as the snapshot.
        #[arg(long, conflicts_with = "reject")]
        accept: bool,
        /// Remove every pending `NAME.snap.new`.
        #[arg(long)]
        reject: bool,
        /// Write no `NAME.snap.new` for a differing or missing snapshot (also when `CI` is set).
        #[arg(long)]
        no_pending: bool,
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
        /// Measure under the bias set of this program (`.snn` or `.rolls`) instead of the
        /// chip's defaults; only its biases are programmed, every neuron still gets the same
        /// settings and the protocol's input.
        #[arg(long, value_name = "PROGRAM")]
        biases: Option<PathBuf>,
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
        /// Which biases the chip is profiled under before placement: the program's own
        /// (`program`) or the chip's defaults (`default`, the paper's figure).
        #[arg(long, value_enum, default_value = "program")]
        profile_biases: run_cmds::ProfileBiases,
        /// Replaces the experiment files' `plant_seed` (the simulated robot's noise).
        #[arg(long)]
        plant_seed: Option<u64>,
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
        /// Which biases the chip is profiled under before placement: the program's own
        /// (`program`) or the chip's defaults (`default`, the paper's figure).
        #[arg(long, value_enum, default_value = "program")]
        profile_biases: run_cmds::ProfileBiases,
        /// Replaces the experiment files' `plant_seed` (the simulated robot's noise).
        #[arg(long)]
        plant_seed: Option<u64>,
    },
    /// The comparison across chips (docs/results.md) in one command: for every chip and
    /// placement, profile, compile and run the repeated sweep, stop-and-go and learning, then
    /// print which chips meet the paper's criteria and a table per placement.
    Suite {
        /// The chips: `1..=20`, `1,2,5`, or a mix such as `1..=3,9`.
        #[arg(long, default_value = "1..=20")]
        chips: String,
        /// Which placements to compare.
        #[arg(long, value_enum, default_value = "both")]
        placement: suite_cmd::SuitePlacement,
        /// How many times the sweep is repeated back to back in one run.
        #[arg(long, default_value_t = 10)]
        sweeps: u32,
        /// Folder with `controller.snn` and `experiments/`; default as `snn demo`.
        #[arg(long)]
        examples: Option<PathBuf>,
        /// Output folder (`suite.json` and one subfolder per placement and chip).
        #[arg(long, default_value = "out/suite")]
        out: PathBuf,
        /// Worker threads; default: the available parallelism.
        #[arg(long)]
        jobs: Option<usize>,
        /// Which biases the chip is profiled under before placement: the program's own
        /// (`program`) or the chip's defaults (`default`, the paper's figure).
        #[arg(long, value_enum, default_value = "program")]
        profile_biases: run_cmds::ProfileBiases,
        /// Replaces the experiment files' `plant_seed` (the simulated robot's noise).
        #[arg(long)]
        plant_seed: Option<u64>,
    },
}

/// The exit code of a command stopped by Ctrl-C (128 + SIGINT, as shells report it).
pub const EXIT_INTERRUPTED: i32 = 130;

/// The exit code of a wrong command line: clap's own errors (unknown option, missing or
/// malformed value, conflicting flags) and argument values a command refuses before it reads
/// an input. Wrong inputs and failed checks exit 1.
pub const EXIT_USAGE: i32 = 2;

/// How many times Ctrl-C (SIGINT) was received since the handler was installed.
static INTERRUPTS: AtomicUsize = AtomicUsize::new(0);

/// Whether Ctrl-C was pressed: long simulations stop at their next slice and write what they
/// simulated so far.
pub fn interrupted() -> bool {
    INTERRUPTS.load(Ordering::SeqCst) > 0
}

/// Ctrl-C for the commands that simulate for long (`run`, `demo`, `suite`): the first one asks
/// the run to stop at its next slice and write what it has; a second one exits at once (the
/// output folder is then untouched, only a staging folder is left for the next run to remove).
fn install_interrupt_handler() {
    let installed = ctrlc::set_handler(|| {
        if INTERRUPTS.fetch_add(1, Ordering::SeqCst) > 0 {
            std::process::exit(EXIT_INTERRUPTED);
        }
        eprintln!("\ninterrupted: stopping at the next slice (Ctrl-C again to quit at once)");
    });
    if let Err(e) = installed {
        eprintln!("warning: Ctrl-C will not stop cleanly: {e}");
    }
}

/// Parses the process arguments, runs the subcommand and returns the exit code.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // `--help` and `--version` are not errors (exit 0, on stdout).
            let code = if e.use_stderr() { EXIT_USAGE } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    if matches!(
        cli.command,
        Command::Run { .. } | Command::Demo { .. } | Command::Suite { .. }
    ) {
        install_interrupt_handler();
    }
    match cli.command {
        Command::Version => {
            out!("{}", version_text());
            0
        }
        Command::Check { files } => source_cmds::check(&files),
        Command::Fmt {
            files,
            check,
            write,
        } => {
            let mode = match (check, write) {
                (true, _) => FmtMode::Check,
                (_, true) => FmtMode::Write,
                _ => FmtMode::Print,
            };
            source_cmds::fmt(&files, mode)
        }
        Command::Compile {
            file,
            profile,
            placement,
            seed,
            out,
            emit,
            listing,
        } => image_cmds::compile(&image_cmds::CompileArgs {
            file: &file,
            profile: profile.as_deref(),
            placement,
            seed,
            out: out.as_deref(),
            emit,
            listing,
        }),
        Command::Inspect { image, json } => image_cmds::inspect(&image, json),
        Command::Diff { a, b, settings } => snapshot_cmd::diff(&snapshot_cmd::DiffArgs {
            a: &a,
            b: &b,
            flags: settings.into(),
        }),
        Command::Snapshot {
            paths,
            settings,
            update,
            prune,
            accept,
            reject,
            no_pending,
        } => snapshot_cmd::snapshot(&snapshot_cmd::SnapshotArgs {
            paths: &paths,
            flags: settings.into(),
            mode: snapshot_cmd::Mode::from_flags(update, accept, reject),
            prune,
            no_pending,
        }),
        Command::Profile {
            chip,
            out,
            json,
            biases,
        } => run_cmds::profile(&run_cmds::ProfileArgs {
            chip,
            out: out.as_deref(),
            json,
            biases: biases.as_deref(),
        }),
        Command::Run {
            input,
            chip,
            experiment,
            out,
            placement,
            seed,
            profile_biases,
            plant_seed,
        } => run_cmds::run(&run_cmds::RunArgs {
            input: &input,
            chip,
            experiment: &experiment,
            out: &out,
            placement,
            seed,
            profile_biases,
            plant_seed,
        }),
        Command::Demo {
            chip,
            out,
            examples,
            placement,
            profile_biases,
            plant_seed,
        } => run_cmds::demo(&run_cmds::DemoArgs {
            chip,
            out: &out,
            examples: examples.as_deref(),
            placement,
            profile_biases,
            plant_seed,
        }),
        Command::Suite {
            chips,
            placement,
            sweeps,
            examples,
            out,
            jobs,
            profile_biases,
            plant_seed,
        } => suite_cmd::suite(&suite_cmd::SuiteArgs {
            chips: &chips,
            placement,
            sweeps,
            examples: examples.as_deref(),
            out: &out,
            jobs,
            profile_biases,
            plant_seed,
        }),
    }
}

/// The text of `snn version`: the crate version, the versions of the file formats this build
/// reads and writes, and the target it compiles for. Each line is `key: value`, so scripts can
/// pick one. The rustc that built the binary is not included: Cargo does not pass it to the
/// crate without a build script.
pub fn version_text() -> String {
    use snn_compiler::Target;
    let rolls = snn_rolls::Rolls::new();
    let t = rolls.spec();
    let plastic = if t.plastic_array.is_some() {
        ", plastic array"
    } else {
        ""
    };
    [
        format!("snn {}", env!("CARGO_PKG_VERSION")),
        format!(
            "image format: {} (`.rolls` binary and `snn compile --emit text`; reads and writes \
             only this version)",
            snn_rolls::FORMAT_VERSION
        ),
        format!(
            "profile format: {} (`snn profile` TOML, `format = {0}`)",
            snn_compiler::PROFILE_FORMAT_VERSION
        ),
        format!(
            "target: {} ({} neurons, {} core{}, {} excitatory + {} inhibitory weight levels{plastic})",
            t.name,
            t.neurons,
            t.cores.len(),
            if t.cores.len() == 1 { "" } else { "s" },
            t.exc_levels,
            t.inh_levels,
        ),
        format!(
            "language: .snn as of snn {} (no separate language version)",
            env!("CARGO_PKG_VERSION")
        ),
        format!(
            "rust-version: {} (the minimum supported rustc)",
            env!("CARGO_PKG_RUST_VERSION")
        ),
    ]
    .iter()
    .map(|l| format!("{l}\n"))
    .collect()
}
