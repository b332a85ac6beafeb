//! `snn suite`: the 20-chip comparison of `docs/results.md` in one command.
//!
//! For every chip: profile it once (the paper's protocol, under the program's biases unless
//! `--profile-biases default`), compile `controller.snn` with that profile for each placement
//! asked for, and run the sweep (repeated `--sweeps` times back to
//! back), stop-and-go and learning experiments on it, as `snn demo` does for one chip. Each
//! run's `summary.json` goes to `OUT/<placement>-<chip>/<experiment>/`; the pass criteria
//! (`criteria`) are evaluated on the summaries and printed one line per chip, then a table per
//! placement; `OUT/suite.json` holds the per-chip results. Runs are independent and are spread
//! over `--jobs` threads through a shared work queue; each run depends only on its inputs
//! (chip seed, image, experiment), so the results do not depend on the number of jobs.
//!
//! Exit codes: 0 when the suite ran (criteria that fail are results, not errors), 1 for a bad
//! argument, a wrong input file or a run that could not be done, 2 for an unreadable file, 130
//! after Ctrl-C (nothing written).

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use clap::ValueEnum;
use serde_json::json;
use snn_rolls::ChipImage;
use snn_runtime::experiment::{Action, Experiment};
use snn_runtime::metrics::Summary;
use snn_runtime::plant::Time;
use snn_runtime::session;

use crate::image_cmds::Placement;
use crate::pipeline::{self, Failure};
use crate::run_cmds::{self, DEMO_EXPERIMENTS, ExperimentFile};

pub mod criteria;

use criteria::{TABLE_HEADER, Tally, Verdict};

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

/// `exp` repeated `n` times back to back: the goal events (`set`/`off` of the goal command)
/// shifted by `k * duration` for `k = 0..n`, every other event (e.g. `learning = false` at
/// 0 s) once, and the duration `n * duration`. `n = 10` of `sweep.toml` is
/// `sweep10.toml`.
pub fn repeat_goal_events(exp: &Experiment, n: u32) -> Experiment {
    let d = exp.duration.us();
    let is_goal = |a: &Action| match a {
        Action::Set { command, .. } | Action::Off { command } => *command == exp.goal,
        _ => false,
    };
    let mut out = exp.clone();
    out.events = (0..u64::from(n))
        .flat_map(|k| {
            exp.events
                .iter()
                .filter(move |e| k == 0 || is_goal(&e.action))
                .map(move |e| {
                    let mut e = e.clone();
                    e.at = Time(e.at.us() + k * d);
                    e
                })
        })
        .collect();
    // Each repetition's events lie before its end, so this only orders ties; stable keeps
    // the file's order among events at the same time.
    out.events.sort_by_key(|e| e.at);
    out.duration = Time(d * u64::from(n));
    out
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

/// Runs `items` through `f` on `jobs` threads that take the next item from a shared queue;
/// the results come back in the order of `items`, whatever thread ran them.
pub fn par_map<T: Sync, R: Send>(items: &[T], jobs: usize, f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let next = AtomicUsize::new(0);
    let slots: Vec<Mutex<Option<R>>> = items.iter().map(|_| Mutex::new(None)).collect();
    std::thread::scope(|s| {
        for _ in 0..jobs.clamp(1, items.len().max(1)) {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(item) = items.get(i) else { break };
                    let r = f(item);
                    *slots[i].lock().unwrap_or_else(|e| e.into_inner()) = Some(r);
                }
            });
        }
    });
    // A worker that panicked re-raises its panic when the scope ends, so every slot is filled.
    slots
        .into_iter()
        .map(|m| m.into_inner().unwrap_or_else(|e| e.into_inner()))
        .map(|r| r.expect("every queued item was run"))
        .collect()
}

/// One chip's images, compiled from one profile.
struct Prepared {
    chip: u64,
    /// Per placement asked for, in order.
    images: Vec<ChipImage>,
}

/// One simulation to do.
struct Job {
    /// Index into the prepared chips.
    chip: usize,
    /// Index into the placements.
    placement: usize,
    /// Index into [`DEMO_EXPERIMENTS`].
    experiment: usize,
}

/// The folder of one (placement, chip).
fn chip_dir(out: &Path, p: Placement, chip: u64) -> PathBuf {
    out.join(format!("{}-{chip}", placement_name(p)))
}

fn write_file(path: &Path, data: &[u8]) -> Result<(), Failure> {
    crate::fsio::write_atomic(path, data).map_err(|e| Failure::msg(e.to_string()))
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
    match suite_inner(a) {
        Ok(()) => 0,
        Err(f) => {
            eprint!("{}", f.report);
            f.code
        }
    }
}

fn suite_inner(a: &SuiteArgs<'_>) -> Result<(), Failure> {
    let started = Instant::now();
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
    // Read and check everything cheap before the first simulated millisecond.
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
    // The whole suite folder is staged and moved into place once every run is done; a suite
    // that fails or is interrupted leaves `--out` as it was.
    let mut inputs: Vec<&Path> = files[1..].iter().map(|f| f.path.as_path()).collect();
    inputs.extend([single_sweep.path.as_path(), source_path.as_path()]);
    let staging =
        crate::outdir::Staging::prepare(a.out, &inputs).map_err(|e| Failure::msg(e.to_string()))?;
    let root = staging.path();
    eprintln!(
        "suite: {} chip{} x {} placement{}, sweep x {}, on {jobs} thread{}; profiles under {}",
        chips.len(),
        if chips.len() == 1 { "" } else { "s" },
        placements.len(),
        if placements.len() == 1 { "" } else { "s" },
        a.sweeps,
        if jobs == 1 { "" } else { "s" },
        a.profile_biases.describe(),
    );

    // Phase 1: profile each chip once and compile for every placement from that profile.
    let prepared = par_map(&chips, jobs, |&chip| -> Result<Prepared, Failure> {
        if crate::cli::interrupted() {
            return Err(stopped());
        }
        let measured = run_cmds::measure_chip_for(&source_path, &src, chip, a.profile_biases)?;
        let images = placements
            .iter()
            .map(|&p| {
                let built = pipeline::build(
                    &source_path,
                    &src,
                    measured.to_mismatch_profile(),
                    p.into(),
                    0,
                )?;
                // The file on its own first, so errors point into the file the user wrote.
                run_cmds::check_against(&single_sweep, &built.image)?;
                for f in &files[1..] {
                    run_cmds::check_against(f, &built.image)?;
                }
                let d = chip_dir(root, p, chip);
                crate::fsio::create_dir_all(&d).map_err(|e| Failure::msg(e.to_string()))?;
                write_file(
                    &d.join("profile.toml"),
                    measured.to_mismatch_profile().to_toml().as_bytes(),
                )?;
                let bytes = snn_rolls::binary::encode(&built.image)
                    .map_err(|e| Failure::msg(format!("cannot encode image: {e}")))?;
                write_file(&d.join("controller.rolls"), &bytes)?;
                if chip == chips[0] {
                    eprint!("{}", built.warnings);
                }
                Ok(built.image)
            })
            .collect::<Result<Vec<_>, Failure>>()?;
        eprintln!("  profiled and compiled chip {chip}");
        Ok(Prepared { chip, images })
    })
    .into_iter()
    .collect::<Result<Vec<_>, _>>()?;

    // Phase 2: every run, the longest experiments first so the queue ends with short runs.
    let mut by_length: Vec<usize> = (0..files.len()).collect();
    by_length.sort_by_key(|&e| std::cmp::Reverse(files[e].exp.duration));
    let mut queue = Vec::new();
    for &experiment in &by_length {
        for chip in 0..prepared.len() {
            for placement in 0..placements.len() {
                queue.push(Job {
                    chip,
                    placement,
                    experiment,
                });
            }
        }
    }
    let done = AtomicUsize::new(0);
    let sim_started = Instant::now();
    let results = par_map(&queue, jobs, |j| {
        // After Ctrl-C no new run starts; running ones stop at their next slice.
        if crate::cli::interrupted() {
            return Err(stopped());
        }
        let prep = &prepared[j.chip];
        let (p, name) = (placements[j.placement], DEMO_EXPERIMENTS[j.experiment]);
        let d = chip_dir(root, p, prep.chip).join(name);
        let t = Instant::now();
        let r = run_summary(
            &prep.images[j.placement],
            prep.chip,
            &files[j.experiment],
            &d,
        );
        if r.is_ok() && j.experiment == 0 {
            // The repeated sweep as a file, so `snn run` can reproduce this run.
            write_file(&d.join("experiment.toml"), files[0].src.as_bytes())?;
        }
        let k = done.fetch_add(1, Ordering::Relaxed) + 1;
        eprintln!(
            "  [{k}/{}] {} chip {} {name}: {:.1} s",
            queue.len(),
            placement_name(p),
            prep.chip,
            t.elapsed().as_secs_f64()
        );
        r
    });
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
    let mut summaries: Vec<Summary> = Vec::with_capacity(results.len());
    let mut failed = 0;
    for (r, j) in results.into_iter().zip(&queue) {
        match r {
            Ok(s) => summaries.push(s),
            Err(f) => {
                eprint!(
                    "{} chip {} {}: {}",
                    placement_name(placements[j.placement]),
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
            queue.len()
        )));
    }

    // Results, in placement and chip order.
    let mut index_of = vec![0; files.len()];
    for (k, &e) in by_length.iter().enumerate() {
        index_of[e] = k;
    }
    let index =
        |c: usize, p: usize, e: usize| (index_of[e] * prepared.len() + c) * placements.len() + p;
    let mut text = String::new();
    let mut rows = Vec::new();
    let mut per_chip = Vec::new();
    let mut tallies = Vec::new();
    for (pi, &p) in placements.iter().enumerate() {
        let verdicts: Vec<Verdict> = (0..prepared.len())
            .map(|c| {
                let s = |e| &summaries[index(c, pi, e)];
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
        let tally = Tally::of(&refs, probes_per_chip);
        rows.push(tally.row(placement_label(p)));
        tallies.push(tally.to_json(placement_name(p)));
    }
    text.push('\n');
    text.push_str(TABLE_HEADER);
    for r in rows {
        text.push_str(&r);
        text.push('\n');
    }
    let mut doc = json!({
        "chips": chips,
        "placements": placements.iter().map(|&p| placement_name(p)).collect::<Vec<_>>(),
        "sweeps": a.sweeps,
        "profile_biases": a.profile_biases.to_possible_value().map(|v| v.get_name().to_string()),
        "plant_seed": a.plant_seed,
        "examples": dir.display().to_string(),
        "table": tallies,
        "results": per_chip,
    });
    doc["manifest"] =
        crate::outdir::manifest(root, "suite.json").map_err(|e| Failure::msg(e.to_string()))?;
    let json_text = serde_json::to_string_pretty(&doc)
        .map_err(|e| Failure::msg(format!("cannot write JSON: {e}")))?;
    write_file(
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
        queue.len()
    );
    Ok(())
}
