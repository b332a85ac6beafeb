//! `snn profile`, `snn run` and `snn demo`: measuring an emulated chip, running experiments in
//! closed loop on it, and the paper's three experiments end to end.
//!
//! Every check happens before anything is simulated or written: an experiment file that does
//! not parse, or that names commands or values the image does not have, is rendered like a
//! source diagnostic (`file:line:col`, the line, a caret) with code `E4001` (the file on its own)
//! or `E4002` (the file against the image), and the command exits 1 without creating output
//! files. Runs are deterministic: the chip seed fixes the mismatch, the experiment's plant seed
//! the noise; only wall-clock fields differ between two runs.

use std::io::IsTerminal;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use snn_compiler::PlaceStrategy;
use snn_lang::codes;
use snn_lang::{Diagnostic, Span};
use snn_rolls::ChipImage;
use snn_runtime::Summary;
use snn_runtime::emu::ChipConfig;
use snn_runtime::profile::{ChipProfile, ProfileProtocol, profile_chip, profile_chip_under};
use snn_runtime::session::{self, SessionError};
use snn_runtime::{Experiment, ExperimentErrors, ImageDescription, Progress};
use snn_runtime::{FigureSpec, PanelGroup};

use crate::image_cmds::Placement;
use crate::pipeline::{self, Failure};

pub(crate) mod report;

pub use report::{DemoContext, demo_table, run_table};

// ------------------------------------------------------------------------------ snn profile

/// Options of `snn profile`.
pub struct ProfileArgs<'a> {
    /// The emulated chip instance.
    pub chip: u64,
    /// Where to write the profile TOML (atomically); none: only print the summary.
    pub out: Option<&'a Path>,
    /// Print a JSON summary instead of text.
    pub json: bool,
    /// Measure under the bias set of this program (`.snn` or `.rolls`) instead of the defaults.
    pub biases: Option<&'a Path>,
}

/// Runs the paper's mismatch protocol on chip `seed` (default biases and protocol).
pub fn measure_chip(seed: u64) -> Result<ChipProfile, Failure> {
    profile_chip(seed, ChipConfig::default(), &ProfileProtocol::default())
        .map_err(|e| Failure::msg(format!("cannot profile chip {seed}: {e}")))
}

/// Runs the paper's protocol on chip `seed` under the bias set of `image`.
pub fn measure_chip_under(seed: u64, image: &ChipImage) -> Result<ChipProfile, Failure> {
    profile_chip_under(
        seed,
        ChipConfig::default(),
        &ProfileProtocol::default(),
        image,
    )
    .map_err(|e| Failure::msg(format!("cannot profile chip {seed}: {e}")))
}

/// Which biases a chip is profiled under before a program is placed on it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ProfileBiases {
    /// The program's own bias set: the profile predicts the neurons at the operating point
    /// the program runs at.
    Program,
    /// The chip's default biases (the paper's protocol and figure).
    Default,
}

impl ProfileBiases {
    /// For messages: "the program's biases" / "the default biases".
    pub fn describe(self) -> &'static str {
        match self {
            ProfileBiases::Program => "the program's biases",
            ProfileBiases::Default => "the default biases",
        }
    }
}

/// Profiles chip `seed` for placing the program `src` (read from `path`): under the program's
/// biases (compiled once without a profile for them: biases do not depend on placement) or
/// under the chip's defaults.
pub fn measure_chip_for(
    path: &Path,
    src: &str,
    seed: u64,
    biases: ProfileBiases,
) -> Result<ChipProfile, Failure> {
    match biases {
        ProfileBiases::Default => measure_chip(seed),
        ProfileBiases::Program => {
            let ideal = pipeline::load_profile(None)?;
            let built = pipeline::build(path, src, ideal, PlaceStrategy::Naive, 0)?;
            measure_chip_under(seed, &built.image)
        }
    }
}

/// The one-line text summary of a profile.
pub fn profile_line(p: &ChipProfile) -> String {
    format!(
        "chip {} ({}): {} neurons at {} Hz for {} s: mean {:.2} Hz, std {:.2} Hz, {} hot, {} dead",
        p.chip_seed,
        p.to_mismatch_profile().chip,
        p.rates_hz.len(),
        p.protocol.rate_hz,
        p.protocol.duration_s,
        p.mean_hz(),
        p.std_hz(),
        p.hot.len(),
        p.dead.len()
    )
}

/// The JSON summary printed by `snn profile --json`.
pub fn profile_json(p: &ChipProfile, out: Option<&Path>) -> serde_json::Value {
    serde_json::json!({
        "chip_seed": p.chip_seed,
        "chip": p.to_mismatch_profile().chip,
        "neurons": p.rates_hz.len(),
        "protocol": {
            "input_rate_hz": p.protocol.rate_hz,
            "row": p.protocol.row,
            "duration_s": p.protocol.duration_s,
            "quiet_s": p.protocol.quiet_s,
        },
        "bias_hash": p.bias_hash,
        "mean_hz": p.mean_hz(),
        "std_hz": p.std_hz(),
        "min_hz": p.rates_hz.iter().copied().fold(f64::INFINITY, f64::min),
        "max_hz": p.rates_hz.iter().copied().fold(0.0, f64::max),
        "hot": p.hot,
        "dead": p.dead,
        "output": out.map(|o| o.display().to_string()),
    })
}

/// Runs `snn profile`; returns the exit code.
pub fn profile(a: &ProfileArgs<'_>) -> i32 {
    // Before measuring: `--biases x.snn -o x.snn` would replace the program with its profile.
    if let (Some(out), Some(b)) = (a.out, a.biases)
        && let Err(e) = crate::fsio::refuse_input_as_output(out, &[b])
    {
        eprintln!("error: {e}");
        return 1;
    }
    let measured = match a.biases {
        None => measure_chip(a.chip),
        Some(path) => read_input(path).and_then(|input| match input {
            Input::Image(img) => measure_chip_under(a.chip, &img),
            Input::Source(src) => measure_chip_for(path, &src, a.chip, ProfileBiases::Program),
        }),
    };
    let p = match measured {
        Ok(p) => p,
        Err(f) => return f.exit(),
    };
    if let Some(out) = a.out {
        let text = p.to_mismatch_profile().to_toml();
        if let Err(e) = crate::fsio::write_atomic(out, text.as_bytes()) {
            eprintln!("error: {e}");
            return 1;
        }
    }
    if a.json {
        let mut doc = profile_json(&p, a.out);
        doc["biases"] = a
            .biases
            .map_or("default".into(), |b| b.display().to_string())
            .into();
        if pipeline::print_json(&doc) != 0 {
            return 1;
        }
    } else {
        match a.biases {
            Some(b) => outln!("{}; biases of {}", profile_line(&p), b.display()),
            None => outln!("{}", profile_line(&p)),
        }
        if let Some(out) = a.out {
            outln!("wrote {}", out.display());
        }
    }
    0
}

// ------------------------------------------------------------------------------ experiments

/// An experiment file, parsed, with its text (for rendering later errors).
pub struct ExperimentFile {
    /// Where it was read from.
    pub path: PathBuf,
    /// Its text.
    pub src: String,
    /// The parsed experiment.
    pub exp: Experiment,
}

impl ExperimentFile {
    /// The same file with its plant seed replaced by `seed`, if given (`--plant-seed`).
    pub fn with_plant_seed(mut self, seed: Option<u64>) -> ExperimentFile {
        if let Some(s) = seed {
            self.exp.set_plant_seed(s);
        }
        self
    }
}

/// Renders located experiment errors like source diagnostics.
fn experiment_failure(
    path: &Path,
    src: &str,
    errs: &ExperimentErrors,
    code: codes::Code,
) -> Failure {
    let label = if code == codes::E4001 {
        "here"
    } else {
        "does not match the chip image"
    };
    let diags: Vec<Diagnostic> = errs
        .0
        .iter()
        .map(|e| {
            let span = Span::new(e.span.start, e.span.end.max(e.span.start));
            let d = Diagnostic::error(code, e.message.clone(), span, label);
            e.notes.iter().fold(d, |d, n| d.with_note(n.clone()))
        })
        .collect();
    let name = path.display().to_string();
    let n = diags.len();
    Failure {
        report: format!(
            "{}{name}: {n} error{}\n",
            crate::render::render_diagnostics(&name, src, &diags),
            if n == 1 { "" } else { "s" }
        ),
        code: 1,
    }
}

/// Reads and parses an experiment file (exit 1: unreadable, or located errors).
pub fn read_experiment(path: &Path) -> Result<ExperimentFile, Failure> {
    let src = pipeline::read_source(path)?;
    match Experiment::parse(&src) {
        Ok(exp) => Ok(ExperimentFile {
            path: path.to_path_buf(),
            src,
            exp,
        }),
        Err(errs) => Err(experiment_failure(path, &src, &errs, codes::E4001)),
    }
}

/// The interface description of `image`, and the experiment checked against it.
pub fn check_against(
    file: &ExperimentFile,
    image: &ChipImage,
) -> Result<ImageDescription, Failure> {
    let desc = ImageDescription::from_chip_image(image)
        .map_err(|e| Failure::msg(format!("the chip image's interface is unusable: {e}")))?;
    file.exp
        .check(&desc)
        .map_err(|errs| experiment_failure(&file.path, &file.src, &errs, codes::E4002))?;
    Ok(desc)
}

/// A run's input: a compiled image, or `.snn` source to profile the chip for and compile.
pub enum Input {
    /// A `.rolls` image.
    Image(Box<ChipImage>),
    /// `.snn` source text.
    Source(String),
}

/// Reads `path` as a `.rolls` image if it starts with the image magic (or is named `.rolls`),
/// otherwise as `.snn` source.
pub fn read_input(path: &Path) -> Result<Input, Failure> {
    let named_rolls = path.extension().is_some_and(|e| e == "rolls");
    let is_image = |b: &[u8]| b.starts_with(&snn_rolls::binary::MAGIC) || named_rolls;
    let bytes = crate::limits::read_image_or_text(path, is_image).map_err(|e| Failure {
        report: format!("error: {e}\n"),
        code: 1,
    })?;
    if is_image(&bytes) {
        return snn_rolls::binary::decode(&bytes)
            .map(|i| Input::Image(Box::new(i)))
            .map_err(|e| {
                Failure::msg(format!("{}: not a valid ROLLS image: {e}", path.display()))
            });
    }
    crate::render::decode_source(bytes)
        .map(Input::Source)
        .map_err(|e| {
            let (lossy, d) = *e;
            Failure {
                report: crate::render::render_diagnostics(
                    &path.display().to_string(),
                    &lossy,
                    &[d],
                ),
                code: 1,
            }
        })
}

/// The figure layout: the paper's panels for the populations the image has, then one panel
/// per remaining (non-auxiliary) population of the image, so any network gets its rasters.
pub fn figure_spec(image: &ChipImage, title: &str) -> FigureSpec {
    const PALETTE: [[u8; 3]; 8] = [
        [31, 119, 180],
        [44, 160, 44],
        [214, 39, 40],
        [148, 103, 189],
        [255, 127, 14],
        [140, 86, 75],
        [23, 190, 207],
        [227, 119, 194],
    ];
    let has = |name: &str| image.meta.populations.iter().any(|p| p.name == name);
    let mut spec = FigureSpec::paper(title);
    for g in &mut spec.groups {
        g.populations.retain(|(name, _)| has(name));
    }
    spec.groups.retain(|g| !g.populations.is_empty());
    let covered: Vec<String> = spec
        .groups
        .iter()
        .flat_map(|g| g.populations.iter().map(|(n, _)| n.clone()))
        .collect();
    for (k, p) in image
        .meta
        .populations
        .iter()
        .filter(|p| !p.auxiliary && !covered.contains(&p.name))
        .enumerate()
    {
        spec.groups.push(PanelGroup {
            title: p.name.clone(),
            populations: vec![(p.name.clone(), PALETTE[k % PALETTE.len()])],
        });
    }
    spec
}

/// A progress bar on standard error if it is a terminal, a hidden one otherwise.
fn progress_bar(duration_us: u64, label: &str) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(duration_us / 100_000);
    let style = ProgressStyle::with_template(
        "{prefix:>12} [{bar:30}] {msg} simulated, {elapsed} wall, eta {eta}",
    )
    .map(|s| s.progress_chars("=> "))
    .unwrap_or_else(|_| ProgressStyle::default_bar());
    bar.set_style(style);
    bar.set_prefix(label.to_string());
    bar
}

/// The progress callback of a run: moves `bar` along the simulated time.
fn simulate(bar: &ProgressBar) -> impl FnMut(&Progress) -> ControlFlow<()> + '_ {
    move |p| {
        bar.set_position(p.t_us / 100_000);
        bar.set_message(format!("{:.1} s", p.t_us as f64 / 1e6));
        // Ctrl-C: stop here; the runner writes what was simulated so far, marked interrupted.
        if crate::cli::interrupted() {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
}

/// Runs `exp` on `image` and writes every output into `dir` as the run goes (memory bounded
/// whatever the duration; 2-D populations' spikes indexed `"row,col"`); returns the summary.
pub fn run_into(
    image: &ChipImage,
    chip: u64,
    file: &ExperimentFile,
    dir: &Path,
    title: &str,
    bar: &ProgressBar,
) -> Result<Summary, Failure> {
    check_against(file, image)?;
    let spec = figure_spec(image, title);
    let out = session::run_experiment_to(dir, image, chip, &file.exp, &spec, simulate(bar));
    bar.finish_and_clear();
    out.map_err(|e| match e {
        SessionError::Experiment(errs) => Failure::msg(errs.to_string()),
        SessionError::Output(e) => Failure::msg(format!("{}: {e}", dir.display())),
        other => Failure::msg(other.to_string()),
    })
}

/// Profiles chip `chip` (under `biases`) and compiles `src` with its profile (as a user would
/// before a run).
pub fn compile_for_chip(
    path: &Path,
    src: &str,
    chip: u64,
    placement: Placement,
    seed: u64,
    biases: ProfileBiases,
) -> Result<(ChipImage, ChipProfile), Failure> {
    let measured = measure_chip_for(path, src, chip, biases)?;
    let strategy: PlaceStrategy = placement.into();
    let built = pipeline::build(path, src, measured.to_mismatch_profile(), strategy, seed)?;
    eprint!("{}", built.warnings);
    Ok((built.image, measured))
}

// ------------------------------------------------------------------------------ snn run

/// Options of `snn run`.
pub struct RunArgs<'a> {
    /// A `.rolls` image or a `.snn` source.
    pub input: &'a Path,
    /// The chip instance; default: the experiment's `chip_seed`.
    pub chip: Option<u64>,
    /// The experiment file.
    pub experiment: &'a Path,
    /// The output folder.
    pub out: &'a Path,
    /// Placement strategy for a `.snn` input.
    pub placement: Placement,
    /// Placement seed for a `.snn` input.
    pub seed: u64,
    /// Which biases the chip is profiled under (for a `.snn` input).
    pub profile_biases: ProfileBiases,
    /// Replaces the experiment's `plant_seed`.
    pub plant_seed: Option<u64>,
}

/// Runs `snn run`; returns the exit code.
pub fn run(a: &RunArgs<'_>) -> i32 {
    match run_inner(a) {
        Ok(()) if crate::cli::interrupted() => crate::cli::EXIT_INTERRUPTED,
        Ok(()) => 0,
        Err(f) => f.exit(),
    }
}

/// The failure of a command stopped by Ctrl-C before its runs started.
fn interrupted_before(out: &Path) -> Failure {
    Failure {
        report: format!(
            "interrupted before the run started; {} is unchanged\n",
            out.display()
        ),
        code: crate::cli::EXIT_INTERRUPTED,
    }
}

/// Stages a run's output folder, through [`crate::outdir::Staging::prepare`].
fn stage(out: &Path, inputs: &[&Path]) -> Result<crate::outdir::Staging, Failure> {
    crate::outdir::Staging::prepare(out, inputs).map_err(|e| Failure::msg(e.to_string()))
}

fn run_inner(a: &RunArgs<'_>) -> Result<(), Failure> {
    // Cheap checks first: the experiment on its own, then the input, before any simulation.
    let file = read_experiment(a.experiment)?.with_plant_seed(a.plant_seed);
    let chip = a.chip.unwrap_or(file.exp.chip_seed);
    let input = read_input(a.input)?;
    // The output folder is built aside and moved into place at the end (`outdir`); whether
    // `--out` can take it is known now, before anything is profiled or simulated.
    let staging = stage(a.out, &[a.input, a.experiment])?;
    let (image, measured) = match input {
        Input::Image(img) => (*img, None),
        Input::Source(src) => {
            let (img, p) =
                compile_for_chip(a.input, &src, chip, a.placement, a.seed, a.profile_biases)?;
            eprintln!(
                "profiled {} under {}",
                profile_line(&p),
                a.profile_biases.describe()
            );
            (img, Some(p))
        }
    };
    check_against(&file, &image)?;
    let chip_id = format!("rolls-{chip:04}");
    if measured.is_none() && image.meta.profile_chip_id != chip_id {
        eprintln!(
            "note: the image was placed for `{}` and runs on {chip_id}; compile it with \
             `--profile` of this chip (`snn profile --chip {chip}`) for mismatch-aware placement",
            image.meta.profile_chip_id
        );
    }
    let name = experiment_name(a.experiment);
    let title = format!("{name} on chip {chip}");
    let bar = progress_bar(file.exp.duration.us(), &name);
    if crate::cli::interrupted() {
        return Err(interrupted_before(a.out));
    }
    let dir = staging.path();
    let summary = run_into(&image, chip, &file, dir, &title, &bar)?;
    if let Some(p) = &measured {
        pipeline::write_profile_and_image(dir, &p.to_mismatch_profile(), &image, "image.rolls")?;
    }
    crate::outdir::add_manifest_to_summary(dir).map_err(|e| Failure::msg(e.to_string()))?;
    staging.commit().map_err(|e| Failure::msg(e.to_string()))?;
    out!("{}", run_table(&title, &summary));
    outln!("outputs in {}", a.out.display());
    if summary.interrupted {
        eprintln!(
            "interrupted at {:.1} s of {:.1} s: {} holds the run so far (\"interrupted\": true)",
            summary.duration_s,
            file.exp.duration.us() as f64 / 1e6,
            a.out.display()
        );
    }
    Ok(())
}

/// The file stem of an experiment (`sweep` for `examples/experiments/sweep.toml`).
pub fn experiment_name(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "experiment".into())
}

// ------------------------------------------------------------------------------ snn demo

/// Options of `snn demo`.
pub struct DemoArgs<'a> {
    /// The chip instance (overrides the experiments' `chip_seed`).
    pub chip: u64,
    /// The output folder (one subfolder per experiment).
    pub out: &'a Path,
    /// Where `controller.snn` and `experiments/` are.
    pub examples: Option<&'a Path>,
    /// Placement strategy (mismatch-aware by default; `naive` for the comparison).
    pub placement: Placement,
    /// Which biases the chip is profiled under.
    pub profile_biases: ProfileBiases,
    /// Replaces the experiments' `plant_seed`.
    pub plant_seed: Option<u64>,
}

/// The paper's three experiments, in the order the demo reports them.
pub const DEMO_EXPERIMENTS: [&str; 3] = ["sweep", "stop_and_go", "learning"];

/// `examples/` in the working folder if it has the controller, else the source tree's.
pub fn examples_dir(given: Option<&Path>) -> PathBuf {
    if let Some(g) = given {
        return g.to_path_buf();
    }
    let local = PathBuf::from("examples");
    if local.join("controller.snn").is_file() {
        local
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("examples")
    }
}

/// Runs `snn demo`; returns the exit code.
pub fn demo(a: &DemoArgs<'_>) -> i32 {
    match demo_inner(a) {
        Ok(code) => code,
        Err(f) => f.exit(),
    }
}

fn demo_inner(a: &DemoArgs<'_>) -> Result<i32, Failure> {
    let started = Instant::now();
    let dir = examples_dir(a.examples);
    let source_path = dir.join("controller.snn");
    // Read and parse everything before the first simulated millisecond.
    let files = DEMO_EXPERIMENTS
        .iter()
        .map(|n| {
            read_experiment(&dir.join("experiments").join(format!("{n}.toml")))
                .map(|f| f.with_plant_seed(a.plant_seed))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let src = pipeline::read_source(&source_path)?;
    let mut inputs: Vec<&Path> = files.iter().map(|f| f.path.as_path()).collect();
    inputs.push(&source_path);
    // The whole demo folder is staged and moved into place at the end.
    let staging = stage(a.out, &inputs)?;
    eprintln!(
        "profiling chip {} under {} ...",
        a.chip,
        a.profile_biases.describe()
    );
    let (image, measured) =
        compile_for_chip(&source_path, &src, a.chip, a.placement, 0, a.profile_biases)?;
    let neurons = image.neurons.iter().filter(|n| n.used).count();
    eprintln!(
        "compiled {} for {}: {neurons} neurons",
        source_path.display(),
        measured.to_mismatch_profile().chip
    );
    if crate::cli::interrupted() {
        return Err(interrupted_before(a.out));
    }
    let root = staging.path();
    pipeline::write_profile_and_image(
        root,
        &measured.to_mismatch_profile(),
        &image,
        "controller.rolls",
    )?;
    let multi = indicatif::MultiProgress::new();
    let bars: Vec<ProgressBar> = files
        .iter()
        .zip(DEMO_EXPERIMENTS)
        .map(|(f, n)| multi.add(progress_bar(f.exp.duration.us(), n)))
        .collect();
    let sim_started = Instant::now();
    // The three experiments are independent (own chip instance, own robot): run them side by
    // side. Each result depends only on its inputs, never on scheduling.
    let results: Vec<Result<Summary, Failure>> = std::thread::scope(|s| {
        let handles: Vec<_> = files
            .iter()
            .zip(DEMO_EXPERIMENTS)
            .zip(&bars)
            .map(|((f, n), bar)| {
                let (image, out) = (&image, root.join(n));
                let title = format!("{n} on chip {}", a.chip);
                // An experiment that does not fit the image fails here, before simulating,
                // with its located errors; the others still run.
                s.spawn(move || {
                    let r = run_into(image, a.chip, f, &out, &title, bar);
                    bar.finish_and_clear();
                    r
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err(Failure::msg("an experiment thread panicked")))
            })
            .collect()
    });
    let sim_wall = sim_started.elapsed().as_secs_f64();
    let mut summaries = Vec::new();
    let mut code = 0;
    for (r, n) in results.into_iter().zip(DEMO_EXPERIMENTS) {
        match r {
            Ok(s) => {
                crate::outdir::add_manifest_to_summary(&root.join(n))
                    .map_err(|e| Failure::msg(e.to_string()))?;
                summaries.push((n, Some(s)));
            }
            Err(f) => {
                eprint!("{n}: {}", f.report);
                code = 1;
                summaries.push((n, None));
            }
        }
    }
    crate::outdir::write_manifest_json(root).map_err(|e| Failure::msg(e.to_string()))?;
    staging.commit().map_err(|e| Failure::msg(e.to_string()))?;
    let stopped = crate::cli::interrupted();
    // The paper's figure is measured at the default biases; the placement's profile may not be.
    // Not after Ctrl-C: the table then shows the placement's profile.
    let paper = match a.profile_biases {
        ProfileBiases::Program if !stopped => Some(measure_chip(a.chip)?),
        _ => None,
    };
    let ctx = DemoContext {
        chip: a.chip,
        source: source_path.display().to_string(),
        profile: paper.as_ref().unwrap_or(&measured),
        placed_with: paper.as_ref().map(|_| &measured),
        neurons,
        total_wall_s: started.elapsed().as_secs_f64(),
        sim_wall_s: sim_wall,
    };
    out!("{}", demo_table(&ctx, &summaries));
    for (n, s) in &summaries {
        if let Some(s) = s {
            outln!();
            out!("{}", run_table(n, s));
        }
    }
    let ran: Vec<&str> = summaries
        .iter()
        .filter(|(_, s)| s.is_some())
        .map(|(n, _)| *n)
        .collect();
    outln!();
    outln!(
        "outputs in {}/: profile.toml, controller.rolls, manifest.json{}",
        a.out.display(),
        if ran.is_empty() {
            String::new()
        } else {
            format!(
                "; {}/ with trace.csv, spikes.csv, weights.csv, summary.json, \
                 figure.png/svg, settling.png/svg",
                ran.join("/, ")
            )
        }
    );
    if stopped {
        eprintln!(
            "interrupted: {} holds the runs so far (\"interrupted\": true)",
            a.out.display()
        );
        return Ok(crate::cli::EXIT_INTERRUPTED);
    }
    Ok(code)
}
