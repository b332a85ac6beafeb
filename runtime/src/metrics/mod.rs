//! Metrics of a closed-loop run, computed from its [`Trace`] alone (`summary.json`).
//!
//! Definitions (also in `docs/experiments.md`):
//! - **Binned gyro.** The gyro averaged over consecutive windows of `smoothing` (default 100 ms,
//!   the motor window) aligned to t = 0, each mean put into the sensor's bins. Raw samples are not
//!   binned directly: with the plant's noise (std ≈ 84 units in 400-unit bins) single samples leave
//!   the centre bin every few hundred milliseconds even when the speed is right.
//! - **Step.** A change of the goal value to a set value, lasting until the next change; steps that
//!   start inside a probe window are reported as probes instead.
//! - **Settling time** (`settling_s`): from the goal change to the start of the first run of binned
//!   windows that are all in the goal's bin and last at least `settle_hold` (default 1 s).
//!   `reached` is whether such a run exists within the step.
//! - **Overshoot** (units, ≥ 0): for a rising step the largest window mean above the goal bin's
//!   upper edge, for a falling step the largest deficit below its lower edge; `overshoot_bins` the
//!   same in whole bins. Rising/falling is decided by the previous goal (or, for the first goal, by
//!   where the gyro is at the goal change).
//! - **Steady mean / std**: of the raw gyro samples from the settling point to the step's end (the
//!   step's second half if it never settled).
//! - **Hold recovery** (`recovery_s`): from the end of the hold to the start of the first
//!   `settle_hold` run in the goal bin.
//! - **Probe** `time_s`: from the last goal change inside the window (else the window start) to the
//!   start of the first `settle_hold` run in the goal bin within the window.

use serde::{Deserialize, Serialize};

use crate::interface::MotorUpdate;
use crate::plant::Time;
use crate::trace::Trace;

mod open;
mod stream;

pub use open::{OpenLoopSummary, OpenProbe, OpenStats, PopulationSpikes};
pub use stream::MetricsStream;

/// Metric parameters (`[metrics]` in an experiment file).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MetricsConfig {
    /// How long the binned gyro must stay in the goal bin to count as settled (default 1 s).
    pub settle_hold: Time,
    /// Averaging window of the binned gyro (default 100 ms).
    pub smoothing: Time,
}

impl Default for MetricsConfig {
    fn default() -> Self {
        MetricsConfig {
            settle_hold: Time::from_ms(1000),
            smoothing: Time::from_ms(100),
        }
    }
}

/// One goal step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepMetrics {
    /// Goal change time, s.
    pub t_s: f64,
    /// Previous goal value (none for the first).
    pub from: Option<usize>,
    /// Goal value (= goal bin).
    pub goal: usize,
    /// True if the goal is above the previous one (or above the gyro, for the first goal).
    pub rising: bool,
    /// Whether the binned gyro settled in the goal bin.
    pub reached: bool,
    /// Settling time, s (none if not reached).
    pub settling_s: Option<f64>,
    /// Overshoot beyond the goal bin, raw units.
    pub overshoot: f64,
    /// Overshoot in whole bins.
    pub overshoot_bins: usize,
    /// Steady mean of the raw gyro.
    pub mean: f64,
    /// Steady standard deviation of the raw gyro.
    pub std: f64,
    /// Length of the step, s.
    pub length_s: f64,
    /// The plant's own gyro noise std at `mean` (no controller), if known
    /// ([`Summary::with_plant_noise`]); `std / plant_std` is the controller's added fluctuation.
    #[serde(default)]
    pub plant_std: Option<f64>,
}

/// One hold-back.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HoldMetrics {
    /// Start, s.
    pub start_s: f64,
    /// Length, s.
    pub length_s: f64,
    /// The goal during the hold.
    pub goal: Option<usize>,
    /// Command sent just before the hold.
    pub command_before: i32,
    /// Highest command sent during the hold.
    pub command_peak: i32,
    /// Whether the gyro came back to the goal bin after release.
    pub reached: bool,
    /// Time from release to the start of the first settled run, s.
    pub recovery_s: Option<f64>,
}

/// One probe window.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProbeMetrics {
    /// The probe's name.
    pub name: String,
    /// The probed command, `goal=<value>`.
    pub command: String,
    /// The goal value during the probe.
    pub goal: Option<usize>,
    /// Start of the window, s.
    pub start_s: f64,
    /// Whether the binned gyro settled in the goal bin inside the window.
    pub reached: bool,
    /// Time from the goal onset to the settled run, s.
    pub time_s: Option<f64>,
}

/// The steady fluctuation pooled over several steps ([`Summary::pooled_fluctuation`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fluctuation {
    /// Number of steps pooled.
    pub steps: usize,
    /// Mean of the steady means (weighted by steady length).
    pub mean: f64,
    /// Pooled within-step standard deviation of the raw gyro.
    pub std: f64,
    /// The plant's own noise std pooled the same way at the steps' means.
    pub plant_std: f64,
}

/// `summary.json`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Simulated time, s.
    pub duration_s: f64,
    /// Goal steps.
    pub steps: Vec<StepMetrics>,
    /// The first hold (the paper's stop-and-go has one).
    pub hold: Option<HoldMetrics>,
    /// All holds.
    pub holds: Vec<HoldMetrics>,
    /// Probes.
    pub probes: Vec<ProbeMetrics>,
    /// Physical neurons used by the image.
    pub neurons_used: usize,
    /// Output spikes recorded.
    pub spikes: usize,
    /// Wall-clock time of the run, s.
    pub wall_s: f64,
    /// Simulated seconds per wall second.
    pub real_time_factor: f64,
    /// Whether the run was stopped before its end.
    pub interrupted: bool,
    /// An open-loop run's spike counts (absent in closed loop).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub open_loop: Option<OpenLoopSummary>,
    /// The plastic synapses' states at the end of the run (`weights.csv` lists each one).
    #[serde(default)]
    pub plastic: PlasticCounts,
}

impl Summary {
    /// A closed-loop run of `end_us` µs (no open-loop counts, no plastic counts yet): the one
    /// place [`summarize`] and the streamed metrics build their summary.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn closed_loop(
        end_us: u64,
        steps: Vec<StepMetrics>,
        holds: Vec<HoldMetrics>,
        probes: Vec<ProbeMetrics>,
        neurons_used: usize,
        spikes: usize,
        wall_s: f64,
        interrupted: bool,
    ) -> Summary {
        let duration_s = secs(end_us);
        Summary {
            duration_s,
            steps,
            hold: holds.first().cloned(),
            holds,
            probes,
            neurons_used,
            spikes,
            wall_s,
            real_time_factor: if wall_s > 0.0 {
                duration_s / wall_s
            } else {
                0.0
            },
            interrupted,
            open_loop: None,
            plastic: PlasticCounts::default(),
        }
    }
}

/// How many plastic synapses end the run high and low, and how many of them changed state.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct PlasticCounts {
    /// Synapses high (potentiated) at the end.
    pub high: usize,
    /// Synapses low (depressed) at the end.
    pub low: usize,
    /// Synapses whose final state differs from their initial one.
    pub changed: usize,
}

/// Window means of the gyro: `(window start µs, mean, bin)`.
fn windows(trace: &Trace, width_us: u64) -> Vec<(u64, f64, usize)> {
    let mut out: Vec<(u64, f64, usize)> = Vec::new();
    let w = width_us.max(1);
    let mut cur: Option<(u64, f64, usize)> = None;
    for r in &trace.rows {
        // A sample at the end of a window (t = k·w) belongs to the window ending there.
        let k = r.t_us.saturating_sub(1) / w;
        match &mut cur {
            Some((kk, sum, n)) if *kk == k => {
                *sum += f64::from(r.gyro);
                *n += 1;
            }
            _ => {
                if let Some((kk, sum, n)) = cur.take() {
                    out.push((kk * w, sum / n as f64, 0));
                }
                cur = Some((k, f64::from(r.gyro), 1));
            }
        }
    }
    if let Some((kk, sum, n)) = cur {
        out.push((kk * w, sum / n as f64, 0));
    }
    for win in &mut out {
        win.2 = bin_of(&trace.bins, win.1);
    }
    out
}

fn bin_of(bins: &[(f64, f64)], v: f64) -> usize {
    match bins.iter().position(|&(lo, hi)| v < hi && v >= lo) {
        Some(b) => b,
        None if bins.first().is_some_and(|b| v < b.0) => 0,
        None => bins.len().saturating_sub(1),
    }
}

/// Start (µs) of the first run of windows in `[from, to)` all in `goal` lasting ≥ `hold` µs.
fn settled_run(
    wins: &[(u64, f64, usize)],
    w: u64,
    from: u64,
    to: u64,
    goal: usize,
    hold: u64,
) -> Option<u64> {
    let mut run_start: Option<u64> = None;
    for &(t, _, b) in wins.iter().filter(|x| x.0 >= from && x.0 + w <= to) {
        if b == goal {
            let s = *run_start.get_or_insert(t);
            if t + w - s >= hold {
                return Some(s);
            }
        } else {
            run_start = None;
        }
    }
    None
}

fn mean_std(xs: &[f64]) -> (f64, f64) {
    if xs.is_empty() {
        return (0.0, 0.0);
    }
    let n = xs.len() as f64;
    let m = xs.iter().sum::<f64>() / n;
    let var = if xs.len() > 1 {
        xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (m, var.sqrt())
}

fn secs(us: u64) -> f64 {
    us as f64 * 1e-6
}

/// Goal changes `(t_us, previous goal, new goal)` from the trace rows.
fn goal_changes(trace: &Trace) -> Vec<(u64, Option<usize>, Option<usize>)> {
    let mut out = Vec::new();
    let mut prev: Option<Option<usize>> = None;
    let mut last_set: Option<usize> = None;
    for r in &trace.rows {
        if prev != Some(r.goal) {
            out.push((r.t_us, last_set, r.goal));
            prev = Some(r.goal);
            if r.goal.is_some() {
                last_set = r.goal;
            }
        }
    }
    out
}

/// The sample-aligned time of a goal change: the sample just before the first one showing it.
fn change_time(trace: &Trace, t_first: u64) -> u64 {
    let i = trace.rows.partition_point(|r| r.t_us < t_first);
    if i == 0 { 0 } else { trace.rows[i - 1].t_us }
}

/// Computes the summary of a trace. `neurons_used` comes from the image, `wall_s` from the run.
pub fn summarize(
    trace: &Trace,
    cfg: &MetricsConfig,
    neurons_used: usize,
    wall_s: f64,
    interrupted: bool,
) -> Summary {
    let w = cfg.smoothing.us().max(1);
    let hold = cfg.settle_hold.us();
    let wins = windows(trace, w);
    let end = trace.duration_us;
    let in_probe = |t: u64| {
        trace
            .probes
            .iter()
            .any(|p| t >= p.start_us && t < p.start_us + p.length_us)
    };
    let changes = goal_changes(trace);
    let mut steps = Vec::new();
    for (k, &(t_first, from, goal)) in changes.iter().enumerate() {
        let Some(goal) = goal else { continue };
        let t0 = change_time(trace, t_first);
        if in_probe(t0) {
            continue;
        }
        let t1 = changes.get(k + 1).map_or(end, |c| change_time(trace, c.0));
        steps.push(step_metrics(trace, &wins, w, hold, t0, t1, from, goal));
    }
    let holds: Vec<HoldMetrics> = trace
        .holds
        .iter()
        .map(|&(a, b)| hold_metrics(trace, &wins, w, hold, a, b))
        .collect();
    let probes = trace
        .probes
        .iter()
        .map(|p| {
            let (a, b) = (p.start_us, (p.start_us + p.length_us).min(end));
            let rows: Vec<_> = trace
                .rows
                .iter()
                .filter(|r| r.t_us > a && r.t_us <= b)
                .collect();
            let goal = rows.last().and_then(|r| r.goal);
            let onset = rows
                .windows(2)
                .filter(|x| x[0].goal != x[1].goal)
                .map(|x| x[0].t_us)
                .next_back()
                .unwrap_or(a);
            let run = goal.and_then(|g| settled_run(&wins, w, onset, b, g, hold));
            ProbeMetrics {
                name: p.name.clone(),
                command: goal.map_or("goal=off".into(), |g| format!("goal={g}")),
                goal,
                start_s: secs(a),
                reached: run.is_some(),
                time_s: run.map(|s| secs(s.saturating_sub(onset))),
            }
        })
        .collect();
    Summary::closed_loop(
        end,
        steps,
        holds,
        probes,
        neurons_used,
        trace.spikes.len(),
        wall_s,
        interrupted,
    )
}

#[allow(clippy::too_many_arguments)]
fn step_metrics(
    trace: &Trace,
    wins: &[(u64, f64, usize)],
    w: u64,
    hold: u64,
    t0: u64,
    t1: u64,
    from: Option<usize>,
    goal: usize,
) -> StepMetrics {
    let (lo, hi) = trace.bins.get(goal).copied().unwrap_or((0.0, 0.0));
    let rising = match from {
        Some(f) => goal > f,
        None => trace
            .rows
            .iter()
            .find(|r| r.t_us >= t0)
            .is_none_or(|r| f64::from(r.gyro) < hi),
    };
    let run = settled_run(wins, w, t0, t1, goal, hold);
    let step_wins: Vec<_> = wins.iter().filter(|x| x.0 >= t0 && x.0 + w <= t1).collect();
    let (overshoot, overshoot_bins) = if rising {
        let m = step_wins
            .iter()
            .map(|x| x.1)
            .fold(f64::NEG_INFINITY, f64::max);
        let b = step_wins.iter().map(|x| x.2).max().unwrap_or(goal);
        ((m - hi).max(0.0), b.saturating_sub(goal))
    } else {
        let m = step_wins.iter().map(|x| x.1).fold(f64::INFINITY, f64::min);
        let b = step_wins.iter().map(|x| x.2).min().unwrap_or(goal);
        ((lo - m).max(0.0), goal.saturating_sub(b))
    };
    let steady_from = run.unwrap_or(t0 + (t1 - t0) / 2);
    let xs: Vec<f64> = trace
        .rows
        .iter()
        .filter(|r| r.t_us > steady_from && r.t_us <= t1)
        .map(|r| f64::from(r.gyro))
        .collect();
    let (mean, std) = mean_std(&xs);
    StepFacts {
        t0,
        t1,
        from,
        goal,
        rising,
        run,
        overshoot,
        overshoot_bins,
        mean,
        std,
    }
    .into()
}

/// What a step's metrics are derived from, gathered by [`summarize`] from the whole trace and
/// by [`MetricsStream`] as the run goes; the derivation is written once, here.
struct StepFacts {
    t0: u64,
    t1: u64,
    from: Option<usize>,
    goal: usize,
    rising: bool,
    /// Start of the settled run, if any.
    run: Option<u64>,
    /// Largest excursion past the goal bin (−∞ or +∞ when the step has no whole window).
    overshoot: f64,
    overshoot_bins: usize,
    mean: f64,
    std: f64,
}

impl From<StepFacts> for StepMetrics {
    fn from(f: StepFacts) -> StepMetrics {
        StepMetrics {
            t_s: secs(f.t0),
            from: f.from,
            goal: f.goal,
            rising: f.rising,
            reached: f.run.is_some(),
            settling_s: f.run.map(|s| secs(s - f.t0)),
            overshoot: if f.overshoot.is_finite() {
                f.overshoot
            } else {
                0.0
            },
            overshoot_bins: f.overshoot_bins,
            mean: f.mean,
            std: f.std,
            length_s: secs(f.t1 - f.t0),
            plant_std: None,
        }
    }
}

fn hold_metrics(
    trace: &Trace,
    wins: &[(u64, f64, usize)],
    w: u64,
    hold: u64,
    a: u64,
    b: u64,
) -> HoldMetrics {
    let before = trace.rows.iter().take_while(|r| r.t_us <= a).last();
    let goal = before.and_then(|r| r.goal);
    let command_peak = trace
        .rows
        .iter()
        .filter(|r| r.t_us > a && r.t_us <= b)
        .map(|r| r.command)
        .max()
        .unwrap_or(0);
    let next_change = trace
        .rows
        .iter()
        .find(|r| r.t_us > b && r.goal != goal)
        .map_or(trace.duration_us, |r| r.t_us);
    let run = goal.and_then(|g| settled_run(wins, w, b, next_change, g, hold));
    HoldMetrics {
        start_s: secs(a),
        length_s: secs(b - a),
        goal,
        command_before: before.map_or(0, |r| r.command),
        command_peak,
        reached: run.is_some(),
        recovery_s: run.map(|s| secs(s - b)),
    }
}

impl Summary {
    /// Fills each step's `plant_std`: the std the plant's gyro shows at the step's steady mean with
    /// a constant command and no controller (`PlantConfig::noise_std`).
    pub fn with_plant_noise(mut self, plant: &crate::plant::PlantConfig) -> Summary {
        for s in &mut self.steps {
            s.plant_std = Some(plant.noise_std(s.mean));
        }
        self
    }

    /// Sets the plastic synapses' counts (`"plastic"`, from the run's learned state).
    pub fn with_plastic(mut self, plastic: PlasticCounts) -> Summary {
        self.plastic = plastic;
        self
    }

    /// The steady fluctuation pooled over every settled step whose steady mean lies in
    /// `lo..hi` (e.g. the goal bin of the paper's operating point, 800..1200): the within-step
    /// variances and the plant's own variances at the steps' means, each weighted by the step's
    /// steady length (its samples are evenly spaced). `None` if no step qualifies or the plant
    /// noise is unknown. This is the "steady gyro fluctuation over the sweeps" of the paper's
    /// comparison; the per-step stds stay in `steps`.
    pub fn pooled_fluctuation(&self, lo: f64, hi: f64) -> Option<Fluctuation> {
        let (mut w, mut m, mut v, mut pv, mut n) = (0.0, 0.0, 0.0, 0.0, 0);
        for s in &self.steps {
            let (Some(settle), Some(ps)) = (s.settling_s, s.plant_std) else {
                continue;
            };
            let len = s.length_s - settle;
            if !s.reached || !(lo..hi).contains(&s.mean) || len <= 0.0 {
                continue;
            }
            w += len;
            m += len * s.mean;
            v += len * s.std * s.std;
            pv += len * ps * ps;
            n += 1;
        }
        (n > 0).then(|| Fluctuation {
            steps: n,
            mean: m / w,
            std: (v / w).sqrt(),
            plant_std: (pv / w).sqrt(),
        })
    }

    /// The `summary.json` text (pretty-printed, stable field order).
    pub fn to_json(&self) -> String {
        // Plain data with finite floats: serialisation cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Writes `summary.json` into `dir` atomically.
    pub fn write(&self, dir: &std::path::Path) -> std::io::Result<()> {
        crate::output::write_in(dir, "summary.json", self.to_json().as_bytes())
    }
}
