//! The paper's controller image under its closed-loop input (issue #5's benchmark).
//!
//! `examples/controller.snn` is compiled for chip N with that chip's profile (the paper's
//! protocol, mismatch-aware placement: what `snn run --chip N` does) and loaded through its AER
//! words. One closed-loop run of an experiment (`examples/experiments/{learning,sweep}.toml`,
//! plant + interface + chip, fast integrator) is timed as the user sees it and **records**
//! every `advance` call of the loop (its slice end and the stimuli the interface sent) and the
//! learning switches. The recording is then **replayed open loop** into a fresh chip: timed
//! with the fast integrator, and once with the reference integrator, and the per-neuron spike
//! counts are compared. Open loop is what makes the comparison meaningful: in closed loop the
//! plant amplifies any moved spike into a different trajectory.
//!
//! Knobs: `EMU_CTRL_S=s` replays only the first `s` simulated seconds (default: the whole
//! experiment), `EMU_CTRL_EXP=learning,sweep` the experiments, `EMU_CTRL_CHIPS=1-5` (or a
//! comma list) the chips of the error table, `EMU_REPEAT` the timed repetitions (best of).
//! `EMU_CTRL_DIFF=1` lists the neurons whose spike counts differ from the reference's.
//! `EMU_CONDITIONING=1` adds, per chip, a reference replay whose input has every 100th event
//! moved one tick (10 µs) later where the slice stays sorted (the line gives how many moved):
//! how far the reference moves from itself under a change of its input far below the chip's
//! own timing precision, against the fast path's error.
//! `EMU_REF_SUBSTEPS=2` (or a comma list, `2,4`) adds, per chip and experiment, a replay with
//! the reference at that many forward-Euler substeps per tick (`Integrator::ReferenceSub`),
//! and prints the fast replay and the (one-step) reference replay against it, in the form of
//! the fast-vs-reference line: a convergence study of the reference's own Euler error.

use std::sync::OnceLock;
use std::time::Instant;

use rayon::prelude::*;
use snn_compiler::PlaceStrategy;
use snn_rolls::ChipImage;
use snn_runtime::SimPushbot;
use snn_runtime::emu::{Chip, ChipConfig};
use snn_runtime::session;
use snn_runtime::{ChipError, SpikingChip, StimulusTrains};
use snn_runtime::{Experiment, ImageDescription, Runner};

use super::common::{compile_for, read};
use super::cpu_s;

/// One call of the closed loop into the chip.
#[derive(Clone, Debug)]
enum Op {
    /// `advance_trains(until_us, stimuli)` (the loop's form: the replay takes the train path).
    Advance(u64, StimulusTrains),
    /// `set_learning(on)`.
    Learning(bool),
}

/// A chip that records what the loop sends it.
struct Recorder {
    chip: Chip,
    ops: Vec<Op>,
}

impl SpikingChip for Recorder {
    fn advance(
        &mut self,
        until_us: u64,
        stimuli: &[(u64, u32)],
        out: &mut Vec<(u64, u8)>,
    ) -> Result<(), ChipError> {
        self.ops.push(Op::Advance(until_us, singles(stimuli)));
        self.chip.advance(until_us, stimuli, out)
    }

    fn advance_trains(
        &mut self,
        until_us: u64,
        stimuli: &StimulusTrains,
        out: &mut Vec<(u64, u8)>,
    ) -> Result<(), ChipError> {
        self.ops.push(Op::Advance(until_us, stimuli.clone()));
        self.chip.advance_trains(until_us, stimuli, out)
    }

    fn set_learning(&mut self, enabled: bool) {
        self.ops.push(Op::Learning(enabled));
        self.chip.set_learning(enabled);
    }
}

/// Events as trains of one spike each (their expanded form is `events`).
fn singles(events: &[(u64, u32)]) -> StimulusTrains {
    let mut s = StimulusTrains::new();
    for &(t, a) in events {
        s.push(t, 0, 1, &[a]);
    }
    s
}

/// A recorded closed-loop run of one experiment on one chip.
pub struct Workload {
    pub seed: u64,
    pub image: ChipImage,
    ops: Vec<Op>,
    /// Simulated length of the experiment (µs).
    pub duration_us: u64,
    /// Closed-loop wall time (s) of the recording run, and its spike count.
    pub closed_wall_s: f64,
    pub closed_spikes: usize,
    /// Stimulus events sent to the chip.
    pub stimuli: usize,
}

/// Runs `examples/experiments/{experiment}.toml` in closed loop on chip `seed` (fast
/// integrator, default configuration) and records the chip's input.
pub fn record(experiment: &str, seed: u64, image: ChipImage) -> Workload {
    let exp = Experiment::parse(&read(&format!("examples/experiments/{experiment}.toml")))
        .unwrap_or_else(|e| panic!("{experiment}: {e:?}"));
    let desc = ImageDescription::from_chip_image(&image).expect("the controller's interface");
    exp.check(&desc)
        .expect("the experiment fits the controller");
    let chip = session::load(&image, seed, ChipConfig::default()).expect("loads");
    let mut rec = Recorder {
        chip,
        ops: Vec::new(),
    };
    let mut robot = SimPushbot::new(&exp.plant, exp.plant_seed).expect("plant");
    let out = Runner::new(&exp, &desc)
        .run(&mut rec, &mut robot)
        .expect("runs");
    let stimuli = rec
        .ops
        .iter()
        .map(|o| match o {
            Op::Advance(_, s) => s.events(),
            Op::Learning(_) => 0,
        })
        .sum();
    Workload {
        seed,
        image,
        ops: rec.ops,
        duration_us: exp.duration.us(),
        closed_wall_s: out.wall_s,
        closed_spikes: out.trace.spikes.len(),
        stimuli,
    }
}

/// Wall and CPU time (s) of one closed-loop run of `experiment` on chip `seed`, without the
/// recorder (as `snn run` runs it).
pub fn closed_loop(experiment: &str, seed: u64, image: &ChipImage) -> (f64, Option<f64>) {
    let exp = Experiment::parse(&read(&format!("examples/experiments/{experiment}.toml")))
        .unwrap_or_else(|e| panic!("{experiment}: {e:?}"));
    let c0 = cpu_s();
    let out = session::run_experiment_quiet(image, seed, &exp).expect("runs");
    (out.wall_s, c0.zip(cpu_s()).map(|(a, b)| b - a))
}

/// The result of one open-loop replay.
pub struct Replay {
    /// Spikes per neuron.
    pub counts: Vec<u64>,
    pub wall_s: f64,
    pub cpu_s: Option<f64>,
    pub soma_steps: u64,
    /// Simulated length (s).
    pub sim_s: f64,
    /// The plastic synapses (pre, post) in the high state at the end.
    pub high: Vec<(u8, u8)>,
}

/// Replays the first `limit_us` of `w` open loop into a fresh chip with `cfg` (loading is not
/// timed; pushing the stimuli and running are).
pub fn replay(w: &Workload, cfg: ChipConfig, limit_us: u64) -> Replay {
    let mut chip = session::load(&w.image, w.seed, cfg).expect("loads");
    let mut out = Vec::new();
    let mut counts = vec![0u64; snn_rolls::NEURONS];
    let mut end = 0;
    let c0 = cpu_s();
    let t0 = Instant::now();
    for op in &w.ops {
        match op {
            Op::Advance(until, stim) => {
                if *until > limit_us {
                    break;
                }
                out.clear();
                chip.advance_trains(*until, stim, &mut out)
                    .expect("replays");
                for &(_, n) in &out {
                    counts[usize::from(n)] += 1;
                }
                end = *until;
            }
            Op::Learning(on) => chip.set_learning(*on),
        }
    }
    let wall_s = t0.elapsed().as_secs_f64();
    let cpu = c0.zip(cpu_s()).map(|(a, b)| b - a);
    if std::env::var_os("EMU_CTRL_STEPS").is_some() {
        // Per-neuron soma steps and spikes (where the integrator spends its steps).
        let c = &chip;
        let mut v: Vec<(u64, u64, usize)> = (0..snn_rolls::NEURONS)
            .map(|n| (c.neuron_state(n as u8).steps(), counts[n], n))
            .filter(|x| x.0 > 0)
            .collect();
        v.sort_unstable_by(|a, b| b.cmp(a));
        for (st, sp, n) in v {
            let s = c.neuron_state(n as u8);
            println!(
                "    neuron {n:3}: {:8.0} steps/s {:7.1} Hz  {:6.1} steps/spike; now I_mem {:.3e}, DPIs {:?}",
                st as f64 / (end as f64 * 1e-6),
                sp as f64 / (end as f64 * 1e-6),
                st as f64 / sp.max(1) as f64,
                s.i_mem(),
                s.dpis()
                    .iter()
                    .map(|d| format!("{:.2e}", d.current()))
                    .collect::<Vec<_>>()
            );
        }
    }
    let c = &chip;
    let high = (0..=u8::MAX)
        .flat_map(|pre| (0..=u8::MAX).map(move |post| (pre, post)))
        .filter(|&(pre, post)| c.plastic_state(pre, post))
        .collect();
    Replay {
        counts,
        wall_s,
        cpu_s: cpu,
        soma_steps: c.soma_steps(),
        sim_s: end as f64 * 1e-6,
        high,
    }
}

/// The plastic synapses high in one replay and not in the other.
pub fn learned_differences(a: &Replay, b: &Replay) -> usize {
    let (x, y): (std::collections::BTreeSet<_>, std::collections::BTreeSet<_>) =
        (a.high.iter().collect(), b.high.iter().collect());
    x.symmetric_difference(&y).count()
}

/// `w` with every `every`-th input event moved one tick (10 µs) later where that keeps the
/// slice sorted and inside its end: a timing jitter far below the chip's, on a fraction of
/// the input. Returns the workload and how many events moved.
pub fn nudged(w: &Workload, every: usize) -> (Workload, usize) {
    let mut ops = w.ops.clone();
    let (mut k, mut moved) = (0usize, 0usize);
    for op in &mut ops {
        if let Op::Advance(until, trains) = op {
            let mut stim = Vec::new();
            trains.expand(&mut stim);
            for i in 0..stim.len() {
                k += 1;
                if k % every != 0 {
                    continue;
                }
                let t = stim[i].0 + 10;
                if t < *until && stim.get(i + 1).is_none_or(|n| n.0 >= t) {
                    stim[i].0 = t;
                    moved += 1;
                }
            }
            *trains = singles(&stim);
        }
    }
    (
        Workload {
            seed: w.seed,
            image: w.image.clone(),
            ops,
            duration_us: w.duration_us,
            closed_wall_s: w.closed_wall_s,
            closed_spikes: w.closed_spikes,
            stimuli: w.stimuli,
        },
        moved,
    )
}

/// Rate errors of `fast` against `reference`: (mean rate of the neurons active in the
/// reference (>= 5 Hz), total spike count, mean |per-neuron error| over those neurons), in %,
/// and the number of active neurons.
pub fn errors(fast: &Replay, reference: &Replay) -> (f64, f64, f64, usize) {
    let dur = reference.sim_s.max(1e-9);
    let active: Vec<usize> = (0..snn_rolls::NEURONS)
        .filter(|&n| reference.counts[n] as f64 / dur >= 5.0)
        .collect();
    let sum = |c: &[u64], set: &[usize]| set.iter().map(|&n| c[n]).sum::<u64>() as f64;
    let mean_err = 100.0 * (sum(&fast.counts, &active) / sum(&reference.counts, &active) - 1.0);
    let tf: u64 = fast.counts.iter().sum();
    let tr: u64 = reference.counts.iter().sum();
    let total_err = 100.0 * (tf as f64 / tr as f64 - 1.0);
    let per = active
        .iter()
        .map(|&n| (fast.counts[n] as f64 / reference.counts[n] as f64 - 1.0).abs())
        .sum::<f64>()
        / active.len().max(1) as f64;
    (mean_err, total_err, 100.0 * per, active.len())
}

/// The neurons whose spike counts differ from the reference's by more than 2 % (and 2
/// spikes), one line each (`EMU_CTRL_DIFF=1`).
pub fn differing_neurons(fast: &Replay, reference: &Replay) -> String {
    let mut out = String::new();
    for n in 0..snn_rolls::NEURONS {
        let (a, b) = (fast.counts[n], reference.counts[n]);
        if a.abs_diff(b) > 2 && a.abs_diff(b) as f64 > 0.02 * b as f64 {
            out.push_str(&format!(
                "    neuron {n:3}: {a:7} spikes, reference {b:7} ({:+.1} %)\n",
                100.0 * (a as f64 / b.max(1) as f64 - 1.0)
            ));
        }
    }
    out
}

fn env_list(key: &str, default: &str) -> Vec<String> {
    std::env::var(key)
        .unwrap_or_else(|_| default.to_string())
        .split(',')
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .collect()
}

fn chips_from_env() -> Vec<u64> {
    let spec = std::env::var("EMU_CTRL_CHIPS").unwrap_or_else(|_| "1-5".into());
    if let Some((a, b)) = spec.split_once('-') {
        let (a, b): (u64, u64) = (a.parse().expect("chip"), b.parse().expect("chip"));
        (a..=b).collect()
    } else {
        spec.split(',').map(|s| s.parse().expect("chip")).collect()
    }
}

fn limit_us() -> u64 {
    std::env::var("EMU_CTRL_S")
        .ok()
        .and_then(|s| s.parse::<f64>().ok())
        .map_or(u64::MAX, |s| (s * 1e6) as u64)
}

/// The controller image of chip `seed`, compiled once per process.
fn image(seed: u64) -> ChipImage {
    static IMAGES: OnceLock<std::sync::Mutex<Vec<(u64, ChipImage)>>> = OnceLock::new();
    let m = IMAGES.get_or_init(Default::default);
    if let Some((_, i)) = m.lock().expect("lock").iter().find(|(s, _)| *s == seed) {
        return i.clone();
    }
    let img = compile_for(seed, PlaceStrategy::Mismatch);
    m.lock().expect("lock").push((seed, img.clone()));
    img
}

/// Every how many input events [`nudged`] moves one (`EMU_CONDITIONING`).
const NUDGE_EVERY: usize = 100;

/// Plastic synapses in another state than the reference's, and with `EMU_CONDITIONING` the
/// nudged reference's errors, differing synapses and moved events against the reference.
type Conditioning = (usize, Option<((f64, f64, f64, usize), usize, usize)>);

/// The [`errors`] of one replay against another.
type Errors = (f64, f64, f64, usize);

/// With `EMU_REF_SUBSTEPS`, per substep count k: k, the fast replay's [`errors`] and plastic
/// synapses in another state against the k-substep reference, the same for the one-step
/// reference against it, and for the previous substep count of the list (if any).
type SubRow = (
    u32,
    Errors,
    usize,
    Errors,
    usize,
    Option<(u32, Errors, usize)>,
);

/// One chip's line of the error table: seed, [`errors`], [`Conditioning`], the [`SubRow`]s
/// and, with `EMU_CTRL_DIFF`, the [`differing_neurons`].
type Row = (u64, Errors, Conditioning, Vec<SubRow>, String);

/// The substep counts of `EMU_REF_SUBSTEPS` (none without it).
fn substeps_from_env() -> Vec<u32> {
    env_list("EMU_REF_SUBSTEPS", "")
        .iter()
        .map(|s| {
            s.parse()
                .expect("EMU_REF_SUBSTEPS: substep counts, e.g. 2,4")
        })
        .collect()
}

/// The error-table row of chip `w.seed` from its fast and reference replays `f` and `r`
/// (with `EMU_CONDITIONING`, one more reference replay of the nudged recording; with
/// `EMU_REF_SUBSTEPS`, one sub-stepped reference replay per substep count).
fn row(w: &Workload, f: &Replay, r: &Replay, limit: u64) -> Row {
    let nudge = std::env::var_os("EMU_CONDITIONING").map(|_| {
        let (nw, moved) = nudged(w, NUDGE_EVERY);
        let q = replay(&nw, ChipConfig::reference(), limit);
        (errors(&q, r), learned_differences(&q, r), moved)
    });
    let mut prev: Option<(u32, Replay)> = None;
    let mut sub = Vec::new();
    for k in substeps_from_env() {
        let q = replay(w, ChipConfig::reference_sub(k), limit);
        let p = prev
            .as_ref()
            .map(|(j, p)| (*j, errors(p, &q), learned_differences(p, &q)));
        sub.push((
            k,
            errors(f, &q),
            learned_differences(f, &q),
            errors(r, &q),
            learned_differences(r, &q),
            p,
        ));
        prev = Some((k, q));
    }
    let diff = match std::env::var_os("EMU_CTRL_DIFF") {
        Some(_) => differing_neurons(f, r),
        None => String::new(),
    };
    (
        w.seed,
        errors(f, r),
        (learned_differences(f, r), nudge),
        sub,
        diff,
    )
}

fn rtf(sim: f64, t: Option<f64>) -> String {
    t.map_or("n/a".into(), |t| format!("{:.1}x", sim / t))
}

/// Prints the controller summary: closed-loop and replay RTF on chip 1, errors on chips 1-5.
pub fn summary(cfg: ChipConfig) {
    let reps: usize = std::env::var("EMU_REPEAT")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3);
    let limit = limit_us();
    for exp in env_list("EMU_CTRL_EXP", "learning,sweep") {
        let w = record(&exp, 1, image(1));
        let dur = w.duration_us as f64 * 1e-6;
        println!(
            "controller {exp}, chip 1: {} stimulus events ({:.0}/s), {} spikes in {dur} s closed loop",
            w.stimuli,
            w.stimuli as f64 / dur,
            w.closed_spikes
        );
        let (cw, cc) = closed_loop(&exp, 1, &w.image);
        println!(
            "  closed loop (plant + interface + chip): {:.1}x real time ({cw:.3} s wall; per CPU s {}; with the recorder {:.1}x)",
            dur / cw,
            rtf(dur, cc),
            dur / w.closed_wall_s,
        );
        let mut best: Option<Replay> = None;
        for _ in 0..reps.max(1) {
            let r = replay(&w, cfg, limit);
            if best.as_ref().is_none_or(|b| r.wall_s < b.wall_s) {
                best = Some(r);
            }
        }
        // At least one repetition ran.
        let f = best.expect("one run");
        let spikes: u64 = f.counts.iter().sum();
        println!(
            "  fast replay:  {:8.1}x real time ({:.3} s wall; per CPU s {}; {:.0} soma steps per simulated s; {spikes} spikes{})",
            f.sim_s / f.wall_s,
            f.wall_s,
            rtf(f.sim_s, f.cpu_s),
            f.soma_steps as f64 / f.sim_s,
            if limit == u64::MAX && spikes as usize != w.closed_spikes {
                " -- differs from the closed loop!"
            } else {
                ""
            }
        );
        // The reference replay of chip 1 gives the reference integrator's speed.
        let r = replay(&w, ChipConfig::reference(), limit);
        println!(
            "  reference replay: {:.1}x real time ({:.3} s wall; per CPU s {}; {:.0} soma steps per simulated s)",
            r.sim_s / r.wall_s,
            r.wall_s,
            rtf(r.sim_s, r.cpu_s),
            r.soma_steps as f64 / r.sim_s
        );
        let (m, t, p, n) = errors(&f, &r);
        println!(
            "  chip 1 rate error vs reference: mean rate of {n} active neurons {m:+.2} %, total spikes {t:+.2} %, mean |per-neuron| {p:.2} %"
        );
        // (Chip 1's row only if it is listed: its extra replays are dear.)
        let chip1 = chips_from_env()
            .contains(&1)
            .then(|| row(&w, &f, &r, limit));
        drop(w);
        // The other chips: each its own image and recording; fast and reference replays are
        // not timed, so they run on both cores.
        let chips: Vec<u64> = chips_from_env().into_iter().filter(|&s| s != 1).collect();
        for &s in &chips {
            image(s);
        }
        let mut rows: Vec<Row> = chips
            .par_iter()
            .map(|&seed| {
                let w = record(&exp, seed, image(seed));
                let (f, r) = rayon::join(
                    || replay(&w, cfg, limit),
                    || replay(&w, ChipConfig::reference(), limit),
                );
                row(&w, &f, &r, limit)
            })
            .collect();
        if let Some(chip1) = chip1 {
            rows.insert(0, chip1);
        }
        for (seed, (m, t, p, n), (flips, nudge), sub, d) in &rows {
            println!(
                "  chip {seed}: mean rate ({n} active) {m:+.2} %, total spikes {t:+.2} %, mean |per-neuron| {p:.2} %; {flips} plastic synapses in another state"
            );
            if let Some(((m, t, p, _), flips, moved)) = nudge {
                println!(
                    "    reference with {moved} events 10 µs later, vs reference: mean rate {m:+.2} %, total spikes {t:+.2} %, mean |per-neuron| {p:.2} %; {flips} plastic synapses in another state"
                );
            }
            for (k, (m, t, p, n), flips, (rm, rt, rp, _), rflips, prev) in sub {
                println!(
                    "    fast vs reference at {k} substeps: mean rate ({n} active) {m:+.2} %, total spikes {t:+.2} %, mean |per-neuron| {p:.2} %; {flips} plastic synapses in another state"
                );
                println!(
                    "    reference vs reference at {k} substeps: mean rate {rm:+.2} %, total spikes {rt:+.2} %, mean |per-neuron| {rp:.2} %; {rflips} plastic synapses in another state"
                );
                if let Some((j, (m, t, p, _), flips)) = prev {
                    println!(
                        "    reference at {j} substeps vs at {k}: mean rate {m:+.2} %, total spikes {t:+.2} %, mean |per-neuron| {p:.2} %; {flips} plastic synapses in another state"
                    );
                }
            }
            print!("{d}");
        }
        for (i, k) in substeps_from_env().into_iter().enumerate() {
            // Replays within 1 % of the k-substep reference (mean rate and total spikes).
            let within = |e: &Errors| e.0.abs() <= 1.0 && e.1.abs() <= 1.0;
            let (mut nf, mut nr, mut fa, mut ra) = (0, 0, [0.0; 2], [0.0; 2]);
            for (_, _, _, sub, _) in &rows {
                let (_, ef, _, er, ..) = &sub[i];
                nf += usize::from(within(ef));
                nr += usize::from(within(er));
                fa = [fa[0] + ef.0.abs(), fa[1] + ef.1.abs()];
                ra = [ra[0] + er.0.abs(), ra[1] + er.1.abs()];
            }
            let k_rows = rows.len().max(1) as f64;
            println!(
                "  against the reference at {k} substeps: fast within 1 % on {nf} of {}, mean |error| mean rate {:.2} %, total spikes {:.2} %; reference within 1 % on {nr}, mean |error| {:.2} %, {:.2} %",
                rows.len(),
                fa[0] / k_rows,
                fa[1] / k_rows,
                ra[0] / k_rows,
                ra[1] / k_rows,
            );
        }
        let k = rows.len().max(1) as f64;
        let rows: Vec<_> = rows.iter().map(|r| (r.0, r.1)).collect();
        let ma = rows.iter().map(|r| r.1.0.abs()).sum::<f64>() / k;
        let ta = rows.iter().map(|r| r.1.1.abs()).sum::<f64>() / k;
        println!("  chips mean |error|: mean rate {ma:.2} %, total spikes {ta:.2} %");
    }
}

/// The recorded closed-loop input of `experiment` ("learning" or "sweep") on chip 1, once per
/// process (for the divan benchmarks).
pub fn chip1_workload(experiment: &'static str) -> &'static Workload {
    static LEARNING: OnceLock<Workload> = OnceLock::new();
    static SWEEP: OnceLock<Workload> = OnceLock::new();
    let cell = if experiment == "learning" {
        &LEARNING
    } else {
        &SWEEP
    };
    cell.get_or_init(|| record(experiment, 1, image(1)))
}

/// Records the first experiment on chip 1 and replays `EMU_PROFILE_S` simulated seconds of it
/// (default 10) `EMU_PROFILE_REP` times (default 1) with the fast integrator (for `perf` /
/// `valgrind`: the instructions of one replay are those of 2 repetitions minus those of 1).
pub fn profile_fast(cfg: ChipConfig) {
    let secs: f64 = std::env::var("EMU_PROFILE_S")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10.0);
    let exp = env_list("EMU_CTRL_EXP", "learning").remove(0);
    let reps: usize = std::env::var("EMU_PROFILE_REP")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let w = record(&exp, 1, image(1));
    let mut r = replay(&w, cfg, (secs * 1e6) as u64);
    for _ in 1..reps {
        r = replay(&w, cfg, (secs * 1e6) as u64);
    }
    println!(
        "controller {exp} chip 1, {} s replayed: {} spikes, {:.1}x real time, {} per CPU s, {} soma steps",
        r.sim_s,
        r.counts.iter().sum::<u64>(),
        r.sim_s / r.wall_s,
        rtf(r.sim_s, r.cpu_s),
        r.soma_steps
    );
}
