//! `snn suite`'s evaluation: the pass criteria on the `summary.json` of one chip's three runs
//! (sweep, stop-and-go, learning), the text and JSON they are reported in, the goal
//! repetition of the sweep, and the order-keeping parallel map the suite runs its chips on.
//!
//! The criteria (also in `docs/cli.md`, "snn suite"):
//! - S "sweep: every goal reached": every step of the repeated sweep has `reached`.
//! - M "sweep: median settling": median `settling_s` of the reached rising steps <= 5 s and of
//!   the reached falling steps <= 3 s, excluding the first step of the run (`from` is None).
//! - D "sweep: fluctuation": `pooled_fluctuation(800, 1200)` exists and std <= 1.1 * plant_std.
//! - H "stop-and-go": `hold` exists, `reached`, `recovery_s` <= 5, `command_peak > command_before`.
//! - L "learning": every probe `reached` with `time_s` <= 1.0.

use rayon::prelude::*;
use serde_json::{Value, json};

use crate::experiment::{Action, Experiment};
use crate::metrics::Summary;
use crate::plant::Time;

/// The median of `v` (mean of the two middle values for an even count); none if empty.
pub fn median(v: &[f64]) -> Option<f64> {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if s.is_empty() {
        return None;
    }
    s.sort_by(f64::total_cmp);
    let m = s.len() / 2;
    Some(if s.len() % 2 == 1 {
        s[m]
    } else {
        (s[m - 1] + s[m]) / 2.0
    })
}

/// Rising steps must settle within this (median), s.
pub const RISE_LIMIT_S: f64 = 5.0;
/// Falling steps must settle within this (median), s.
pub const FALL_LIMIT_S: f64 = 3.0;
/// The gyro band whose steady steps are pooled for the fluctuation criterion.
pub const BAND: (f64, f64) = (800.0, 1200.0);
/// The pooled steady std may exceed the plant's own noise by this factor.
pub const FLUCTUATION_LIMIT: f64 = 1.1;
/// The robot must be back in the goal bin this soon after the hold, s.
pub const RECOVERY_LIMIT_S: f64 = 5.0;
/// A learned command alone must reach its goal bin this soon, s.
pub const PROBE_LIMIT_S: f64 = 1.0;

/// The letters of the criteria, in report order.
pub const LETTERS: [&str; 5] = ["S", "M", "D", "H", "L"];

/// One chip's verdict under one placement.
#[derive(Clone, Debug, PartialEq)]
pub struct Verdict {
    /// Sweep steps reached, of all steps.
    pub reached: (usize, usize),
    /// Median settling of the reached rising steps (not the first) and how many there were.
    pub rising: (Option<f64>, usize),
    /// The same for the falling steps.
    pub falling: (Option<f64>, usize),
    /// Pooled steady std and the plant's own std in [`BAND`], with the number of steps pooled.
    pub pooled: Option<(f64, f64, usize)>,
    /// The worst single step's std / plant std in [`BAND`] (information, not a criterion).
    pub worst_step_ratio: Option<f64>,
    /// The stop-and-go hold: (reached, recovery_s, command_before, command_peak), if any.
    pub hold: Option<(bool, Option<f64>, i32, i32)>,
    /// Probes reached within [`PROBE_LIMIT_S`], of all probes.
    pub probes: (usize, usize),
}

impl Verdict {
    /// Evaluates the criteria on the summaries of the sweep, stop-and-go and learning runs.
    pub fn of(sweep: &Summary, stop_and_go: &Summary, learning: &Summary) -> Verdict {
        let steps = &sweep.steps;
        let reached = steps.iter().filter(|s| s.reached).count();
        let settling = |rising: bool| {
            let v: Vec<f64> = steps
                .iter()
                .filter(|s| s.reached && s.rising == rising && s.from.is_some())
                .filter_map(|s| s.settling_s)
                .collect();
            let n = v.len();
            (median(&v), n)
        };
        let pooled = sweep
            .pooled_fluctuation(BAND.0, BAND.1)
            .map(|f| (f.std, f.plant_std, f.steps));
        // The same steps the pooled figure uses, one at a time.
        let worst_step_ratio = steps
            .iter()
            .filter(|s| s.reached && (BAND.0..BAND.1).contains(&s.mean))
            .filter_map(|s| {
                let settle = s.settling_s?;
                let ps = s.plant_std?;
                (s.length_s - settle > 0.0 && ps > 0.0).then(|| s.std / ps)
            })
            .max_by(f64::total_cmp);
        let hold = stop_and_go
            .hold
            .as_ref()
            .map(|h| (h.reached, h.recovery_s, h.command_before, h.command_peak));
        let within = learning
            .probes
            .iter()
            .filter(|p| p.reached && p.time_s.is_some_and(|t| t <= PROBE_LIMIT_S))
            .count();
        Verdict {
            reached: (reached, steps.len()),
            rising: settling(true),
            falling: settling(false),
            pooled,
            worst_step_ratio,
            hold,
            probes: (within, learning.probes.len()),
        }
    }

    /// S: every sweep step reached (and there is at least one).
    pub fn s(&self) -> bool {
        self.reached.1 > 0 && self.reached.0 == self.reached.1
    }

    /// M: median settling within the limits, rising and falling.
    pub fn m(&self) -> bool {
        self.rising.0.is_some_and(|m| m <= RISE_LIMIT_S)
            && self.falling.0.is_some_and(|m| m <= FALL_LIMIT_S)
    }

    /// The pooled std / plant std ratio, if there was a steady step in the band.
    pub fn pooled_ratio(&self) -> Option<f64> {
        self.pooled.and_then(|(s, p, _)| (p > 0.0).then_some(s / p))
    }

    /// D: the pooled fluctuation exists and is within [`FLUCTUATION_LIMIT`] of the plant's.
    pub fn d(&self) -> bool {
        self.pooled
            .is_some_and(|(s, p, _)| s <= FLUCTUATION_LIMIT * p)
    }

    /// H: the hold exists, is recovered from within the limit, and drove the motor up.
    pub fn h(&self) -> bool {
        self.hold.is_some_and(|(reached, rec, before, peak)| {
            reached && rec.is_some_and(|r| r <= RECOVERY_LIMIT_S) && peak > before
        })
    }

    /// L: every probe reached within [`PROBE_LIMIT_S`] (and there is at least one).
    pub fn l(&self) -> bool {
        self.probes.1 > 0 && self.probes.0 == self.probes.1
    }

    /// The criteria's results in [`LETTERS`] order.
    pub fn passes(&self) -> [bool; 5] {
        [self.s(), self.m(), self.d(), self.h(), self.l()]
    }

    /// Whether every criterion holds.
    pub fn pass(&self) -> bool {
        self.passes().iter().all(|&p| p)
    }

    /// The letters of the failed criteria.
    pub fn failed(&self) -> Vec<&'static str> {
        LETTERS
            .iter()
            .zip(self.passes())
            .filter(|(_, p)| !p)
            .map(|(l, _)| *l)
            .collect()
    }

    /// Why each failed criterion failed, `; `-separated (empty if all pass).
    pub fn details(&self) -> String {
        let secs = |m: Option<f64>| m.map_or("none".to_string(), |m| format!("{m:.2} s"));
        let mut out = Vec::new();
        if !self.s() {
            out.push(format!(
                "sweep {}/{} reached",
                self.reached.0, self.reached.1
            ));
        }
        if !self.m() {
            out.push(format!(
                "median settling rising {} / falling {}",
                secs(self.rising.0),
                secs(self.falling.0)
            ));
        }
        if !self.d() {
            out.push(match self.pooled_ratio() {
                Some(r) => format!("pooled std/plant {r:.2}"),
                None => format!("no settled step in {}..{}", BAND.0, BAND.1),
            });
        }
        if !self.h() {
            out.push(match self.hold {
                None => "stop-and-go: no hold".to_string(),
                Some((reached, rec, before, peak)) => format!(
                    "stop-and-go: {}, command {before} -> {peak}",
                    match (reached, rec) {
                        (true, Some(r)) => format!("recovered in {r:.2} s"),
                        _ => "not recovered".to_string(),
                    }
                ),
            });
        }
        if !self.l() {
            out.push(format!("probes {}/{}", self.probes.0, self.probes.1));
        }
        out.join("; ")
    }

    /// The verdict as the JSON object `suite.json` holds per chip.
    pub fn to_json(&self) -> Value {
        let [s, m, d, h, l] = self.passes();
        json!({
            "S": {"pass": s, "reached": self.reached.0, "steps": self.reached.1},
            "M": {
                "pass": m,
                "rising_median_s": self.rising.0,
                "rising_steps": self.rising.1,
                "falling_median_s": self.falling.0,
                "falling_steps": self.falling.1,
            },
            "D": {
                "pass": d,
                "pooled_std": self.pooled.map(|p| p.0),
                "plant_std": self.pooled.map(|p| p.1),
                "pooled_steps": self.pooled.map_or(0, |p| p.2),
                "ratio": self.pooled_ratio(),
                "worst_step_ratio": self.worst_step_ratio,
            },
            "H": {
                "pass": h,
                "hold": self.hold.is_some(),
                "reached": self.hold.is_some_and(|x| x.0),
                "recovery_s": self.hold.and_then(|x| x.1),
                "command_before": self.hold.map(|x| x.2),
                "command_peak": self.hold.map(|x| x.3),
            },
            "L": {"pass": l, "within_1s": self.probes.0, "probes": self.probes.1},
        })
    }
}

/// One placement's row of the suite table: how many chips meet each criterion.
#[derive(Clone, Debug, PartialEq)]
pub struct Tally {
    /// Chips meeting S, M, D, H, L.
    pub counts: [usize; 5],
    /// Chips meeting all of them.
    pub whole: usize,
    /// Probes within the limit, summed over the chips.
    pub probes_within: usize,
    /// Probes expected (the learning file's probes times the chips).
    pub probes_expected: usize,
    /// Smallest and largest pooled std / plant ratio over the chips that have one.
    pub ratio_range: Option<(f64, f64)>,
}

impl Tally {
    /// Counts `verdicts`; `probes_per_chip` is the number of probes in the learning file.
    pub fn of(verdicts: &[&Verdict], probes_per_chip: usize) -> Tally {
        let mut counts = [0; 5];
        for v in verdicts {
            for (c, p) in counts.iter_mut().zip(v.passes()) {
                *c += usize::from(p);
            }
        }
        let ratios: Vec<f64> = verdicts.iter().filter_map(|v| v.pooled_ratio()).collect();
        let ratio_range = (!ratios.is_empty()).then(|| {
            (
                ratios.iter().copied().fold(f64::INFINITY, f64::min),
                ratios.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            )
        });
        Tally {
            counts,
            whole: verdicts.iter().filter(|v| v.pass()).count(),
            probes_within: verdicts.iter().map(|v| v.probes.0).sum(),
            probes_expected: probes_per_chip * verdicts.len(),
            ratio_range,
        }
    }

    /// The ratio range as the table shows it (`1.02-1.05`, `none`).
    pub fn ratio_text(&self) -> String {
        self.ratio_range
            .map_or("none".to_string(), |(a, b)| format!("{a:.2}-{b:.2}"))
    }

    /// The markdown table row for placement `label`.
    pub fn row(&self, label: &str) -> String {
        let c = self.counts;
        format!(
            "| {label} | {} | {} | {} | {} | {} | {} | {} of {} | {} |",
            c[0],
            c[1],
            c[2],
            c[3],
            c[4],
            self.whole,
            self.probes_within,
            self.probes_expected,
            self.ratio_text()
        )
    }

    /// The row as JSON.
    pub fn to_json(&self, placement: &str) -> Value {
        let mut row = json!({
            "placement": placement,
            "whole_suite": self.whole,
            "probes_within_1s": self.probes_within,
            "probes": self.probes_expected,
            "pooled_ratio_min": self.ratio_range.map(|r| r.0),
            "pooled_ratio_max": self.ratio_range.map(|r| r.1),
        });
        for (l, c) in LETTERS.iter().zip(self.counts) {
            row[*l] = json!(c);
        }
        row
    }
}

/// The table header (two markdown lines).
pub const TABLE_HEADER: &str = "| placement | S | M | D | H | L | whole suite | probes <= 1 s | \
                                pooled std / plant |\n|---|---|---|---|---|---|---|---|---|\n";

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

/// One run of the suite: indices into its chips, placements and experiments.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Run {
    /// Index into the chips.
    pub chip: usize,
    /// Index into the placements.
    pub placement: usize,
    /// Index into the experiments.
    pub experiment: usize,
}

/// Every (chip, placement, experiment) run of a suite, the longest experiments first so a
/// queue worked through in this order ends with short runs.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RunQueue {
    /// The runs, in queue order.
    pub runs: Vec<Run>,
    chips: usize,
    placements: usize,
    /// Position of each experiment in the longest-first order.
    rank: Vec<usize>,
}

impl RunQueue {
    /// The queue for `chips` chips, `placements` placements and experiments of the given
    /// durations (ties keep the experiments' order).
    pub fn new(chips: usize, placements: usize, durations: &[Time]) -> RunQueue {
        let mut by_length: Vec<usize> = (0..durations.len()).collect();
        by_length.sort_by_key(|&e| std::cmp::Reverse(durations[e]));
        let mut runs = Vec::new();
        for &experiment in &by_length {
            for chip in 0..chips {
                for placement in 0..placements {
                    runs.push(Run {
                        chip,
                        placement,
                        experiment,
                    });
                }
            }
        }
        let mut rank = vec![0; durations.len()];
        for (k, &e) in by_length.iter().enumerate() {
            rank[e] = k;
        }
        RunQueue {
            runs,
            chips,
            placements,
            rank,
        }
    }

    /// Where run (`chip`, `placement`, `experiment`) is in [`RunQueue::runs`].
    pub fn index(&self, chip: usize, placement: usize, experiment: usize) -> usize {
        (self.rank[experiment] * self.chips + chip) * self.placements + placement
    }
}

/// `f` over `items` on a pool of `jobs` threads (at least one, at most one per item); the results come back in the
/// order of `items`, whatever thread ran them, so they do not depend on the schedule.
pub fn par_map<T: Sync, R: Send>(
    items: &[T],
    jobs: usize,
    f: impl Fn(&T) -> R + Sync + Send,
) -> Result<Vec<R>, rayon::ThreadPoolBuildError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.clamp(1, items.len().max(1)))
        .build()?;
    // One item per task: every item is a long run, so a worker takes the next one as soon as
    // it is free.
    Ok(pool.install(|| items.par_iter().with_max_len(1).map(f).collect()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn medians() {
        assert_eq!(median(&[]), None);
        assert_eq!(median(&[3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), Some(2.5));
    }

    #[test]
    fn par_map_keeps_the_order_of_the_items_for_any_number_of_jobs() {
        let items: Vec<u64> = (0..40).collect();
        let want: Vec<u64> = items.iter().map(|x| x * x).collect();
        for jobs in [0, 1, 2, 3, 8, 64] {
            assert_eq!(par_map(&items, jobs, |x| x * x).expect("pool"), want);
        }
        assert_eq!(
            par_map(&[] as &[u64], 4, |x| *x).expect("pool"),
            Vec::<u64>::new()
        );
    }

    #[test]
    fn the_queue_runs_the_longest_experiments_first_and_finds_every_run() {
        let q = RunQueue::new(3, 2, &[Time(5), Time(9), Time(5)]);
        assert_eq!(q.runs.len(), 18);
        assert_eq!(q.runs[0].experiment, 1);
        assert_eq!(q.runs[6].experiment, 0);
        assert_eq!(q.runs[12].experiment, 2);
        for (k, r) in q.runs.iter().enumerate() {
            assert_eq!(q.index(r.chip, r.placement, r.experiment), k);
        }
    }
}
