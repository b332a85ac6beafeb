//! `snn suite`: the 20-chip comparison of `docs/results.md` in one command.
//!
//! For every chip: profile it once (the paper's protocol, under the program's biases unless
//! `--profile-biases default`), compile `controller.snn` with that profile for each placement
//! asked for, and run the sweep (repeated `--sweeps` times back to
//! back), stop-and-go and learning experiments on it, as `snn demo` does for one chip. Each
//! run's `summary.json` goes to `OUT/<placement>-<chip>/<experiment>/`; the pass criteria
//! (`snn_runtime::suite`) are evaluated on the summaries and printed one line per chip, then a table per
//! placement; `OUT/suite.json` holds the per-chip results. Runs are independent and are spread
//! over `--jobs` threads through a shared work queue; each run depends only on its inputs
//! (chip seed, image, experiment), so the results do not depend on the number of jobs.
//!
//! Exit codes: 0 when the suite ran (criteria that fail are results, not errors), 1 for a bad
//! argument, a wrong input file or a run that could not be done, 2 for an unreadable file, 130
//! after Ctrl-C (nothing written).

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use clap::ValueEnum;
use serde_json::json;
use snn_rolls::ChipImage;
use snn_runtime::Summary;
use snn_runtime::session;
use snn_runtime::suite::{RunQueue, TABLE_HEADER, Tally, Verdict, repeat_goal_events};
use snn_runtime::{Action, Experiment};

use crate::image_cmds::Placement;
use crate::pipeline::{self, Failure};
use crate::run_cmds::{self, DEMO_EXPERIMENTS, ExperimentFile};

/// Which placements `snn suite` compares.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SuitePlacement {
    /// Mismatch-aware placement only.
    Mismatch,
    /// Naive placement only.
    Naive,
    /// Both, mismatch-aware first.
    Both,
}

impl SuitePlacement {
    /// The placements to run, in report order.
    pub fn placements(self) -> Vec<Placement> {
        match self {
            SuitePlacement::Mismatch => vec![Placement::Mismatch],
            SuitePlacement::Naive => vec![Placement::Naive],
            SuitePlacement::Both => vec![Placement::Mismatch, Placement::Naive],
        }
    }
}

/// The short name of a placement (folder names, per-chip lines, `suite.json`).
pub fn placement_name(p: Placement) -> &'static str {
    match p {
        Placement::Mismatch => "mismatch",
        Placement::Naive => "naive",
    }
}

/// The name of a placement in the table.
fn placement_label(p: Placement) -> &'static str {
    match p {
        Placement::Mismatch => "mismatch-aware",
        Placement::Naive => "naive",
    }
}

/// Options of `snn suite`.
pub struct SuiteArgs<'a> {
    /// The chips, as given (`1..=20`, `1,2,5`, `7`, or a mix: `1..=3,9`).
    pub chips: &'a str,
    /// Which placements.
    pub placement: SuitePlacement,
    /// How many times the sweep is repeated back to back.
    pub sweeps: u32,
    /// Where `controller.snn` and `experiments/` are (default as `snn demo`).
    pub examples: Option<&'a Path>,
    /// Output folder.
    pub out: &'a Path,
    /// Worker threads; default: the available parallelism.
    pub jobs: Option<usize>,
    /// Which biases each chip is profiled under.
    pub profile_biases: run_cmds::ProfileBiases,
    /// Replaces the experiments' `plant_seed`.
    pub plant_seed: Option<u64>,
}

/// Parses a chip list: comma-separated chip seeds and inclusive ranges `A..=B`; the result is
/// sorted. An empty list, an empty range, a chip listed twice or anything else is an error.
pub fn parse_chips(text: &str) -> Result<Vec<u64>, String> {
    let num = |t: &str| {
        t.trim()
            .parse::<u64>()
            .map_err(|_| format!("`{}` is not a chip number", t.trim()))
    };
    let mut chips = Vec::new();
    for item in text.split(',') {
        let item = item.trim();
        if item.is_empty() {
            return Err(format!("`{text}`: empty item in the chip list"));
        }
        if let Some((a, b)) = item.split_once("..=") {
            let (a, b) = (num(a)?, num(b)?);
            if a > b {
                return Err(format!("`{item}` is an empty range (from {a} down to {b})"));
            }
            chips.extend(a..=b);
        } else if item.contains("..") {
            return Err(format!(
                "`{item}`: write an inclusive range as `A..=B` (e.g. `1..=20`)"
            ));
        } else {
            chips.push(num(item)?);
        }
    }
    chips.sort_unstable();
    if let Some(w) = chips.windows(2).find(|w| w[0] == w[1]) {
        return Err(format!("chip {} is listed twice", w[0]));
    }
    Ok(chips)
}

/// The sweep file repeated `n` times, as a file of its own (its TOML text re-parsed, so its
/// spans and source agree); `path` names it `sweep.toml x N` in messages.
pub fn repeated_file(sweep: &ExperimentFile, n: u32) -> Result<ExperimentFile, Failure> {
    let src = repeat_goal_events(&sweep.exp, n).to_toml();
    let exp = Experiment::parse(&src).map_err(|e| {
        Failure::msg(format!(
            "{} repeated {n} times does not read back: {e}",
            sweep.path.display()
        ))
    })?;
    Ok(ExperimentFile {
        path: PathBuf::from(format!("{} x {n}", sweep.path.display())),
        src,
        exp,
    })
}

/// One chip's images, compiled from one profile.
struct Prepared {
    chip: u64,
    /// Per placement asked for, in order.
    images: Vec<ChipImage>,
}

/// The folder of one (placement, chip).
fn chip_dir(out: &Path, p: Placement, chip: u64) -> PathBuf {
    out.join(format!("{}-{chip}", placement_name(p)))
}

/// Runs one experiment and writes its `summary.json` (no traces or figures: a suite is many
/// long runs, and the criteria only read the summaries).
fn run_summary(
    image: &ChipImage,
    chip: u64,
    file: &ExperimentFile,
    dir: &Path,
) -> Result<Summary, Failure> {
    run_cmds::check_against(file, image)?;
    let summary = session::run_experiment_summary(image, chip, &file.exp, |_| {
        if crate::cli::interrupted() {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    })
    .map_err(|e| Failure::msg(format!("{}: {e}", dir.display())))?;
    if summary.interrupted {
        return Err(stopped());
    }
    crate::fsio::create_dir_all(dir).map_err(|e| Failure::msg(e.to_string()))?;
    summary
        .write(dir)
        .map_err(|e| Failure::msg(format!("{}: {e}", dir.display())))?;
    Ok(summary)
}

/// A job not done because of Ctrl-C: the suite then writes nothing.
fn stopped() -> Failure {
    Failure {
        report: "interrupted: no results; the output folder is unchanged\n".into(),
        code: crate::cli::EXIT_INTERRUPTED,
    }
}

/// Runs `snn suite`; returns the exit code.
pub fn suite(a: &SuiteArgs<'_>) -> i32 {
    pipeline::exit_code(suite_inner(a))
}

/// What `snn suite` reads and checks before the first simulated millisecond.
struct Inputs {
    chips: Vec<u64>,
    jobs: usize,
    placements: Vec<Placement>,
    /// The examples folder.
    dir: PathBuf,
    source_path: PathBuf,
    /// The controller source.
    src: String,
    /// The experiments in [`DEMO_EXPERIMENTS`] order, the sweep repeated `--sweeps` times.
    files: Vec<ExperimentFile>,
    /// The sweep file as written (errors point into it).
    single_sweep: ExperimentFile,
    /// Probes in the learning file.
    probes_per_chip: usize,
}

fn read_inputs(a: &SuiteArgs<'_>) -> Result<Inputs, Failure> {
    let chips = parse_chips(a.chips).map_err(|e| Failure::usage(format!("--chips: {e}")))?;
    if a.sweeps == 0 {
        return Err(Failure::usage("--sweeps must be at least 1"));
    }
    let jobs = match a.jobs {
        Some(0) => return Err(Failure::usage("--jobs must be at least 1")),
        Some(j) => j,
        None => std::thread::available_parallelism().map_or(1, usize::from),
    };
    let placements = a.placement.placements();
    let dir = run_cmds::examples_dir(a.examples);
    let source_path = dir.join("controller.snn");
    let mut files = DEMO_EXPERIMENTS
        .iter()
        .map(|n| {
            run_cmds::read_experiment(&dir.join("experiments").join(format!("{n}.toml")))
                .map(|f| f.with_plant_seed(a.plant_seed))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let single_sweep = files.remove(0);
    files.insert(0, repeated_file(&single_sweep, a.sweeps)?);
    let probes_per_chip = files[2]
        .exp
        .events
        .iter()
        .filter(|e| matches!(e.action, Action::Probe { .. }))
        .count();
    let src = pipeline::read_source(&source_path)?;
    Ok(Inputs {
        chips,
        jobs,
        placements,
        dir,
        source_path,
        src,
        files,
        single_sweep,
        probes_per_chip,
    })
}

/// The suite's parallel map; a thread pool that cannot start is a failure of the run.
fn par_map<T: Sync, R: Send>(
    items: &[T],
    jobs: usize,
    f: impl Fn(&T) -> R + Sync + Send,
) -> Result<Vec<R>, Failure> {
    snn_runtime::suite::par_map(items, jobs, f)
        .map_err(|e| Failure::msg(format!("cannot start {jobs} threads: {e}")))
}

/// Phase 1: profiles each chip once and compiles it for every placement from that profile,
/// writing `profile.toml` and `controller.rolls` under `root`.
fn prepare_chips(inp: &Inputs, a: &SuiteArgs<'_>, root: &Path) -> Result<Vec<Prepared>, Failure> {
    par_map(&inp.chips, inp.jobs, |&chip| -> Result<Prepared, Failure> {
        if crate::cli::interrupted() {
            return Err(stopped());
        }
        let measured =
            run_cmds::measure_chip_for(&inp.source_path, &inp.src, chip, a.profile_biases)?;
        let images = inp
            .placements
            .iter()
            .map(|&p| {
                let built = pipeline::build(
                    &inp.source_path,
                    &inp.src,
                    measured.to_mismatch_profile(),
                    p.into(),
                    0,
                )?;
                // The file on its own first, so errors point into the file the user wrote.
                run_cmds::check_against(&inp.single_sweep, &built.image)?;
                for f in &inp.files[1..] {
                    run_cmds::check_against(f, &built.image)?;
                }
                let d = chip_dir(root, p, chip);
                crate::fsio::create_dir_all(&d).map_err(|e| Failure::msg(e.to_string()))?;
                pipeline::write_profile_and_image(
                    &d,
                    &measured.to_mismatch_profile(),
                    &built.image,
                    "controller.rolls",
                )?;
                if chip == inp.chips[0] {
                    eprint!("{}", built.warnings);
                }
                Ok(built.image)
            })
            .collect::<Result<Vec<_>, Failure>>()?;
        eprintln!("  profiled and compiled chip {chip}");
        Ok(Prepared { chip, images })
    })?
    .into_iter()
    .collect()
}

/// Phase 2: every run of `queue`, each writing its `summary.json` under `root`; each run's
/// result in queue order.
fn run_queue(
    inp: &Inputs,
    prepared: &[Prepared],
    queue: &RunQueue,
    root: &Path,
) -> Result<Vec<Result<Summary, Failure>>, Failure> {
    let done = AtomicUsize::new(0);
    par_map(&queue.runs, inp.jobs, |j| {
        // After Ctrl-C no new run starts; running ones stop at their next slice.
        if crate::cli::interrupted() {
            return Err(stopped());
        }
        let prep = &prepared[j.chip];
        let (p, name) = (inp.placements[j.placement], DEMO_EXPERIMENTS[j.experiment]);
        let d = chip_dir(root, p, prep.chip).join(name);
        let t = Instant::now();
        let r = run_summary(
            &prep.images[j.placement],
            prep.chip,
            &inp.files[j.experiment],
            &d,
        );
        if r.is_ok() && j.experiment == 0 {
            // The repeated sweep as a file, so `snn run` can reproduce this run.
            pipeline::write_file(&d.join("experiment.toml"), inp.files[0].src.as_bytes())?;
        }
        let k = done.fetch_add(1, Ordering::Relaxed) + 1;
        eprintln!(
            "  [{k}/{}] {} chip {} {name}: {:.1} s",
            queue.runs.len(),
            placement_name(p),
            prep.chip,
            t.elapsed().as_secs_f64()
        );
        r
    })
}

/// The summaries of every run, or (after reporting each failed run) the suite's failure.
fn collect_summaries(
    inp: &Inputs,
    prepared: &[Prepared],
    queue: &RunQueue,
    results: Vec<Result<Summary, Failure>>,
) -> Result<Vec<Summary>, Failure> {
    let mut summaries: Vec<Summary> = Vec::with_capacity(results.len());
    let mut failed = 0;
    for (r, j) in results.into_iter().zip(&queue.runs) {
        match r {
            Ok(s) => summaries.push(s),
            Err(f) => {
                eprint!(
                    "{} chip {} {}: {}",
                    placement_name(inp.placements[j.placement]),
                    prepared[j.chip].chip,
                    DEMO_EXPERIMENTS[j.experiment],
                    f.report
                );
                failed += 1;
                summaries.push(Summary::default());
            }
        }
    }
    if failed > 0 {
        return Err(Failure::msg(format!(
            "{failed} of {} runs failed; no results",
            queue.runs.len()
        )));
    }
    Ok(summaries)
}

/// The per-chip lines and the table (standard output), and `suite.json` without its
/// manifest, in placement and chip order.
fn report(
    inp: &Inputs,
    a: &SuiteArgs<'_>,
    prepared: &[Prepared],
    queue: &RunQueue,
    summaries: &[Summary],
) -> (String, serde_json::Value) {
    let mut text = String::new();
    let mut rows = Vec::new();
    let mut per_chip = Vec::new();
    let mut tallies = Vec::new();
    for (pi, &p) in inp.placements.iter().enumerate() {
        let verdicts: Vec<Verdict> = (0..prepared.len())
            .map(|c| {
                let s = |e| &summaries[queue.index(c, pi, e)];
                Verdict::of(s(0), s(1), s(2))
            })
            .collect();
        for (prep, v) in prepared.iter().zip(&verdicts) {
            let name = placement_name(p);
            if v.pass() {
                text.push_str(&format!("{name} chip {:>2}: pass\n", prep.chip));
            } else {
                text.push_str(&format!(
                    "{name} chip {:>2}: fail {} ({})\n",
                    prep.chip,
                    v.failed().join(" "),
                    v.details()
                ));
            }
            let mut entry = json!({
                "placement": name,
                "chip": prep.chip,
                "pass": v.pass(),
                "failed": v.failed(),
                "outputs": chip_dir(a.out, p, prep.chip).display().to_string(),
            });
            entry["criteria"] = v.to_json();
            per_chip.push(entry);
        }
        let refs: Vec<&Verdict> = verdicts.iter().collect();
        let tally = Tally::of(&refs, inp.probes_per_chip);
        rows.push(tally.row(placement_label(p)));
        tallies.push(tally.to_json(placement_name(p)));
    }
    text.push('\n');
    text.push_str(TABLE_HEADER);
    for r in rows {
        text.push_str(&r);
        text.push('\n');
    }
    let doc = json!({
        "chips": inp.chips,
        "placements": inp.placements.iter().map(|&p| placement_name(p)).collect::<Vec<_>>(),
        "sweeps": a.sweeps,
        "profile_biases": a.profile_biases.to_possible_value().map(|v| v.get_name().to_string()),
        "plant_seed": a.plant_seed,
        "examples": inp.dir.display().to_string(),
        "table": tallies,
        "results": per_chip,
    });
    (text, doc)
}

fn suite_inner(a: &SuiteArgs<'_>) -> Result<(), Failure> {
    let started = Instant::now();
    let inp = read_inputs(a)?;
    // The whole suite folder is staged and moved into place once every run is done; a suite
    // that fails or is interrupted leaves `--out` as it was.
    let mut inputs: Vec<&Path> = inp.files[1..].iter().map(|f| f.path.as_path()).collect();
    inputs.extend([inp.single_sweep.path.as_path(), inp.source_path.as_path()]);
    let staging =
        crate::outdir::Staging::prepare(a.out, &inputs).map_err(|e| Failure::msg(e.to_string()))?;
    let root = staging.path();
    let (chips, placements, jobs) = (inp.chips.len(), inp.placements.len(), inp.jobs);
    eprintln!(
        "suite: {chips} chip{} x {placements} placement{}, sweep x {}, on {jobs} thread{}; \
         profiles under {}",
        if chips == 1 { "" } else { "s" },
        if placements == 1 { "" } else { "s" },
        a.sweeps,
        if jobs == 1 { "" } else { "s" },
        a.profile_biases.describe(),
    );
    let prepared = prepare_chips(&inp, a, root)?;
    let durations: Vec<_> = inp.files.iter().map(|f| f.exp.duration).collect();
    let queue = RunQueue::new(prepared.len(), placements, &durations);
    let sim_started = Instant::now();
    let results = run_queue(&inp, &prepared, &queue, root)?;
    let sim_wall = sim_started.elapsed().as_secs_f64();
    if crate::cli::interrupted() {
        return Err(Failure {
            report: format!(
                "interrupted: no results; {} is unchanged\n",
                a.out.display()
            ),
            code: crate::cli::EXIT_INTERRUPTED,
        });
    }
    let summaries = collect_summaries(&inp, &prepared, &queue, results)?;
    let (text, mut doc) = report(&inp, a, &prepared, &queue, &summaries);
    doc["manifest"] =
        crate::outdir::manifest(root, "suite.json").map_err(|e| Failure::msg(e.to_string()))?;
    let json_text = serde_json::to_string_pretty(&doc)
        .map_err(|e| Failure::msg(format!("cannot write JSON: {e}")))?;
    pipeline::write_file(
        &root.join("suite.json"),
        format!("{json_text}\n").as_bytes(),
    )?;
    staging.commit().map_err(|e| Failure::msg(e.to_string()))?;
    out!("{text}");
    outln!();
    outln!(
        "outputs in {}/: suite.json; <placement>-<chip>/ with profile.toml, controller.rolls, \
         {{{}}}/summary.json",
        a.out.display(),
        DEMO_EXPERIMENTS.join(",")
    );
    eprintln!(
        "suite took {:.1} s wall ({:.1} s simulating {} runs)",
        started.elapsed().as_secs_f64(),
        sim_wall,
        queue.runs.len()
    );
    Ok(())
}
