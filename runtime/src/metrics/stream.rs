//! The same metrics computed as the run goes ([`MetricsStream`]), in memory that does not grow
//! with the run: each step keeps only what its definitions still need.

use super::*;

/// Rows of a step's steady region kept exactly; beyond this the step's steady mean and std come
/// from exact integer moments over time buckets ([`Steady::Buckets`]).
const STEADY_ROWS: usize = 1 << 18;
/// Buckets of a long step (their width doubles to stay under this).
const STEADY_BUCKETS: usize = 4096;

/// [`settled_run`] fed one window at a time, in time order.
#[derive(Clone, Debug)]
struct RunSearch {
    from: u64,
    to: Option<u64>,
    goal: Option<usize>,
    run_start: Option<u64>,
    found: Option<u64>,
}

impl RunSearch {
    fn new(from: u64, to: Option<u64>, goal: Option<usize>) -> RunSearch {
        RunSearch {
            from,
            to,
            goal,
            run_start: None,
            found: None,
        }
    }

    /// The window filter of [`settled_run`] (`to` unknown: not yet reached).
    fn admits(&self, start: u64, w: u64) -> bool {
        start >= self.from && self.to.is_none_or(|to| start + w <= to)
    }

    /// No later window can pass the filter.
    fn past(&self, start: u64, w: u64) -> bool {
        self.to.is_some_and(|to| start + w > to)
    }

    fn feed(&mut self, win: (u64, f64, usize), w: u64, hold: u64) {
        if self.found.is_some() || !self.admits(win.0, w) {
            return;
        }
        let Some(goal) = self.goal else { return };
        if win.2 == goal {
            let s = *self.run_start.get_or_insert(win.0);
            if win.0 + w - s >= hold {
                self.found = Some(s);
            }
        } else {
            self.run_start = None;
        }
    }
}

/// Exact moments of integer samples.
#[derive(Clone, Copy, Debug, Default)]
struct Moments {
    n: u64,
    sum: i128,
    sq: i128,
}

impl Moments {
    fn add(&mut self, x: i32) {
        self.n += 1;
        self.sum += i128::from(x);
        self.sq += i128::from(x) * i128::from(x);
    }
    fn merge(&mut self, o: &Moments) {
        self.n += o.n;
        self.sum += o.sum;
        self.sq += o.sq;
    }
    /// Mean and sample std: the mean as [`mean_std`] gets it (an integer sum is exact in f64
    /// below 2^53), the variance from the exact sums, rounded once.
    fn mean_std(&self) -> (f64, f64) {
        if self.n == 0 {
            return (0.0, 0.0);
        }
        let n = self.n as f64;
        let m = self.sum as f64 / n;
        if self.n < 2 {
            return (m, 0.0);
        }
        let n128 = i128::from(self.n);
        let var = match n128
            .checked_mul(self.sq)
            .and_then(|a| self.sum.checked_mul(self.sum).map(|b| a - b))
        {
            Some(num) => num as f64 / (n * (n - 1.0)),
            None => (self.sq as f64 - self.sum as f64 * m) / (n - 1.0),
        };
        (m, var.max(0.0).sqrt())
    }
}

/// The samples a step's steady mean and std may need.
#[derive(Clone, Debug)]
enum Steady {
    /// `(t_us, gyro)` of every row that may still be in the steady region.
    Rows(Vec<(u64, i32)>),
    /// A step too long to keep: moments per bucket `(origin + j·width, origin + (j+1)·width]`.
    Buckets {
        origin: u64,
        width: u64,
        buckets: Vec<Moments>,
    },
}

impl Steady {
    fn push_bucket(origin: u64, width: &mut u64, buckets: &mut Vec<Moments>, t: u64, x: i32) {
        let mut j = (t.saturating_sub(origin + 1) / *width) as usize;
        while j >= STEADY_BUCKETS {
            let merged: Vec<Moments> = buckets
                .chunks(2)
                .map(|c| {
                    let mut m = c[0];
                    if let Some(o) = c.get(1) {
                        m.merge(o);
                    }
                    m
                })
                .collect();
            *buckets = merged;
            *width *= 2;
            j = (t.saturating_sub(origin + 1) / *width) as usize;
        }
        if buckets.len() <= j {
            buckets.resize(j + 1, Moments::default());
        }
        buckets[j].add(x);
    }
}

/// One goal step being measured.
#[derive(Clone, Debug)]
struct StepTrack {
    index: usize,
    t0: u64,
    t1: Option<u64>,
    from: Option<usize>,
    goal: usize,
    rising: bool,
    lo: f64,
    hi: f64,
    run: RunSearch,
    max_mean: f64,
    min_mean: f64,
    max_bin: Option<usize>,
    min_bin: Option<usize>,
    /// Time of the last row seen and the start of the window it is in.
    last_t: u64,
    steady: Steady,
}

impl StepTrack {
    fn row(&mut self, t: u64, gyro: i32, w: u64) {
        let prev = std::mem::replace(&mut self.last_t, t);
        match &mut self.steady {
            Steady::Rows(rows) => {
                rows.push((t, gyro));
                if rows.len() >= STEADY_ROWS {
                    // The steady region starts at or after the settling run's start (at or after
                    // the current run, or the window not yet fed) or the step's midpoint.
                    let pending = (prev.saturating_sub(1) / w) * w;
                    let lb = self
                        .run
                        .found
                        .unwrap_or_else(|| self.run.run_start.unwrap_or(pending))
                        .min(if self.run.found.is_some() {
                            u64::MAX
                        } else {
                            self.t0 + (t - self.t0) / 2
                        });
                    rows.retain(|r| r.0 > lb);
                    if rows.len() > STEADY_ROWS / 2 {
                        let span = t.saturating_sub(self.t0).max(1);
                        let mut width = span.div_ceil(STEADY_BUCKETS as u64 / 2).max(1);
                        let mut buckets = Vec::new();
                        for &(t, x) in rows.iter() {
                            Steady::push_bucket(self.t0, &mut width, &mut buckets, t, x);
                        }
                        self.steady = Steady::Buckets {
                            origin: self.t0,
                            width,
                            buckets,
                        };
                    }
                }
            }
            Steady::Buckets {
                origin,
                width,
                buckets,
            } => Steady::push_bucket(*origin, width, buckets, t, gyro),
        }
    }

    /// Feeds a window; true once no later window can matter.
    fn window(&mut self, win: (u64, f64, usize), w: u64, hold: u64) -> bool {
        if self.run.past(win.0, w) {
            return true;
        }
        if self.run.admits(win.0, w) {
            self.max_mean = self.max_mean.max(win.1);
            self.min_mean = self.min_mean.min(win.1);
            self.max_bin = Some(self.max_bin.map_or(win.2, |b| b.max(win.2)));
            self.min_bin = Some(self.min_bin.map_or(win.2, |b| b.min(win.2)));
            let was = self.run.found;
            self.run.feed(win, w, hold);
            if was.is_none()
                && let (Some(s), Steady::Rows(rows)) = (self.run.found, &mut self.steady)
            {
                rows.retain(|r| r.0 > s);
            }
        }
        false
    }

    fn end(&mut self, t1: u64) {
        self.t1 = Some(t1);
        self.run.to = Some(t1);
    }

    fn metrics(&self) -> StepMetrics {
        let t0 = self.t0;
        let t1 = self.t1.unwrap_or(self.last_t);
        let run = self.run.found;
        let (overshoot, overshoot_bins) = if self.rising {
            let b = self.max_bin.unwrap_or(self.goal);
            (
                (self.max_mean - self.hi).max(0.0),
                b.saturating_sub(self.goal),
            )
        } else {
            let b = self.min_bin.unwrap_or(self.goal);
            (
                (self.lo - self.min_mean).max(0.0),
                self.goal.saturating_sub(b),
            )
        };
        let steady_from = run.unwrap_or(t0 + (t1 - t0) / 2);
        let (mean, std) = match &self.steady {
            Steady::Rows(rows) => {
                let xs: Vec<f64> = rows
                    .iter()
                    .filter(|r| r.0 > steady_from && r.0 <= t1)
                    .map(|r| f64::from(r.1))
                    .collect();
                mean_std(&xs)
            }
            Steady::Buckets {
                origin,
                width,
                buckets,
            } => {
                let mut m = Moments::default();
                for (j, b) in buckets.iter().enumerate() {
                    if origin + j as u64 * width >= steady_from {
                        m.merge(b);
                    }
                }
                m.mean_std()
            }
        };
        StepFacts {
            t0,
            t1,
            from: self.from,
            goal: self.goal,
            rising: self.rising,
            run,
            overshoot,
            overshoot_bins,
            mean,
            std,
        }
        .into()
    }
}

/// One hold being measured.
#[derive(Clone, Debug)]
struct HoldTrack {
    index: usize,
    a: u64,
    b: u64,
    goal: Option<usize>,
    command_before: i32,
    peak: Option<i32>,
    next_change: Option<u64>,
    run: RunSearch,
}

impl HoldTrack {
    fn row(&mut self, r: &crate::trace::TraceRow) {
        if r.t_us > self.a && r.t_us <= self.b {
            self.peak = Some(self.peak.map_or(r.command, |p| p.max(r.command)));
        }
        if self.next_change.is_none() && r.t_us > self.b && r.goal != self.goal {
            self.next_change = Some(r.t_us);
            self.run.to = Some(r.t_us);
        }
    }

    fn window(&mut self, win: (u64, f64, usize), w: u64, hold: u64) -> bool {
        self.run.feed(win, w, hold);
        self.run.past(win.0, w) || (self.run.to.is_some() && self.run.found.is_some())
    }

    fn metrics(&self) -> HoldMetrics {
        let run = self.run.found;
        HoldMetrics {
            start_s: secs(self.a),
            length_s: secs(self.b - self.a),
            goal: self.goal,
            command_before: self.command_before,
            command_peak: self.peak.unwrap_or(0),
            reached: run.is_some(),
            recovery_s: run.map(|s| secs(s - self.b)),
        }
    }
}

/// One probe being measured.
#[derive(Clone, Debug)]
struct ProbeTrack {
    index: usize,
    name: String,
    a: u64,
    seen: bool,
    goal: Option<usize>,
    prev_t: u64,
    onset: u64,
    run: RunSearch,
}

impl ProbeTrack {
    fn row(&mut self, r: &crate::trace::TraceRow) {
        let b = self.run.to.unwrap_or(u64::MAX);
        if r.t_us <= self.a || r.t_us > b {
            return;
        }
        if !self.seen {
            self.seen = true;
            self.goal = r.goal;
            self.run.goal = r.goal;
        } else if r.goal != self.goal {
            // The settling search restarts at the last goal change inside the window.
            self.onset = self.prev_t;
            self.goal = r.goal;
            self.run = RunSearch::new(self.onset, Some(b), r.goal);
        }
        self.prev_t = r.t_us;
    }

    fn window(&mut self, win: (u64, f64, usize), w: u64, hold: u64) -> bool {
        self.run.feed(win, w, hold);
        self.run.past(win.0, w)
    }

    fn metrics(&self) -> ProbeMetrics {
        let run = self.run.found;
        ProbeMetrics {
            name: self.name.clone(),
            command: self.goal.map_or("goal=off".into(), |g| format!("goal={g}")),
            goal: self.goal,
            start_s: secs(self.a),
            reached: run.is_some(),
            time_s: run.map(|s| secs(s.saturating_sub(self.onset))),
        }
    }
}

/// [`summarize`] computed as the run goes, in memory bounded by the schedule (one small state
/// per step, hold and probe) rather than by the run's length: the same operations in the same
/// order, so the same summary. Only a step whose steady region outgrows 2^18 samples (≈ 22 min
/// at the 5 ms sample period) differs: its steady mean and std then come from exact integer
/// moments over at most 4096 time buckets, the region's start rounded up to a bucket edge.
///
/// Rows must come in increasing time; a hold or probe at `t` must be given before any row
/// after `t` is final, i.e. before [`MetricsStream::events_given`] passes `t` (rows given
/// earlier wait in a queue of at most one tick).
#[derive(Clone, Debug)]
pub struct MetricsStream {
    w: u64,
    hold: u64,
    bins: Vec<(f64, f64)>,
    queue: std::collections::VecDeque<crate::trace::TraceRow>,
    last: Option<crate::trace::TraceRow>,
    prev_goal: Option<Option<usize>>,
    last_set: Option<usize>,
    /// The current window `(k, sum, n)`.
    cur: Option<(u64, f64, usize)>,
    steps: Vec<StepTrack>,
    holds: Vec<HoldTrack>,
    probes: Vec<ProbeTrack>,
    n_steps: usize,
    step_results: Vec<(usize, u64, StepMetrics)>,
    hold_results: Vec<(usize, HoldMetrics)>,
    probe_results: Vec<(usize, ProbeMetrics)>,
    probe_windows: Vec<(u64, u64)>,
    n_holds: usize,
    spikes: usize,
    duration_us: u64,
}

impl MetricsStream {
    /// A stream for the sensor's bins and the experiment's metric settings.
    pub fn new(cfg: &MetricsConfig, bins: &[(f64, f64)]) -> MetricsStream {
        MetricsStream {
            w: cfg.smoothing.us().max(1),
            hold: cfg.settle_hold.us(),
            bins: bins.to_vec(),
            queue: std::collections::VecDeque::new(),
            last: None,
            prev_goal: None,
            last_set: None,
            cur: None,
            steps: Vec::new(),
            holds: Vec::new(),
            probes: Vec::new(),
            n_steps: 0,
            step_results: Vec::new(),
            hold_results: Vec::new(),
            probe_results: Vec::new(),
            probe_windows: Vec::new(),
            n_holds: 0,
            spikes: 0,
            duration_us: 0,
        }
    }

    /// The sensor's bins (when they were not known at [`MetricsStream::new`]).
    pub fn set_bins(&mut self, bins: &[(f64, f64)]) {
        self.bins = bins.to_vec();
    }

    /// One gyro sample.
    pub fn row(&mut self, r: &crate::trace::TraceRow) {
        self.queue.push_back(*r);
    }

    /// Counts output spikes.
    pub fn spikes(&mut self, n: usize) {
        self.spikes += n;
    }

    /// Simulated time covered so far.
    pub fn reached(&mut self, t_us: u64) {
        self.duration_us = t_us;
    }

    /// Every hold and probe at or before `t_us` has been given.
    pub fn events_given(&mut self, t_us: u64) {
        self.drain(t_us);
    }

    /// A hold `[a, b)`.
    pub fn hold(&mut self, a: u64, b: u64) {
        self.drain(a);
        let before = self.last;
        let goal = before.and_then(|r| r.goal);
        self.holds.push(HoldTrack {
            index: self.n_holds,
            a,
            b,
            goal,
            command_before: before.map_or(0, |r| r.command),
            peak: None,
            next_change: None,
            run: RunSearch::new(b, None, goal),
        });
        self.n_holds += 1;
    }

    /// A probe window.
    pub fn probe(&mut self, p: &crate::trace::ProbeWindow) {
        self.drain(p.start_us);
        self.probe_windows.push((p.start_us, p.length_us));
        self.probes.push(ProbeTrack {
            index: self.probe_windows.len() - 1,
            name: p.name.clone(),
            a: p.start_us,
            seen: false,
            goal: None,
            prev_t: 0,
            onset: p.start_us,
            run: RunSearch::new(p.start_us, Some(p.start_us + p.length_us), None),
        });
    }

    fn drain(&mut self, until: u64) {
        while self.queue.front().is_some_and(|r| r.t_us <= until) {
            if let Some(r) = self.queue.pop_front() {
                self.process(r);
            }
        }
    }

    fn process(&mut self, r: crate::trace::TraceRow) {
        let w = self.w;
        if self.prev_goal != Some(r.goal) {
            // The change's time is the sample before the first one showing it.
            let t0 = self.last.map_or(0, |l| l.t_us);
            for s in &mut self.steps {
                if s.t1.is_none() {
                    s.end(t0);
                }
            }
            if let Some(goal) = r.goal {
                let (lo, hi) = self.bins.get(goal).copied().unwrap_or((0.0, 0.0));
                let rising = match self.last_set {
                    Some(f) => goal > f,
                    None => f64::from(self.last.map_or(r.gyro, |l| l.gyro)) < hi,
                };
                self.steps.push(StepTrack {
                    index: self.n_steps,
                    t0,
                    t1: None,
                    from: self.last_set,
                    goal,
                    rising,
                    lo,
                    hi,
                    run: RunSearch::new(t0, None, Some(goal)),
                    max_mean: f64::NEG_INFINITY,
                    min_mean: f64::INFINITY,
                    max_bin: None,
                    min_bin: None,
                    last_t: t0,
                    steady: Steady::Rows(Vec::new()),
                });
                self.n_steps += 1;
            }
            self.prev_goal = Some(r.goal);
            if r.goal.is_some() {
                self.last_set = r.goal;
            }
        }
        for s in &mut self.steps {
            if s.t1.is_none() {
                s.row(r.t_us, r.gyro, w);
            }
        }
        for h in &mut self.holds {
            h.row(&r);
        }
        for p in &mut self.probes {
            p.row(&r);
        }
        // A sample at the end of a window (t = k·w) belongs to the window ending there.
        let k = r.t_us.saturating_sub(1) / w;
        match &mut self.cur {
            Some((kk, sum, n)) if *kk == k => {
                *sum += f64::from(r.gyro);
                *n += 1;
            }
            _ => {
                if let Some(win) = self.cur.take() {
                    self.window(win);
                }
                self.cur = Some((k, f64::from(r.gyro), 1));
            }
        }
        self.last = Some(r);
    }

    fn window(&mut self, (k, sum, n): (u64, f64, usize)) {
        let (w, hold) = (self.w, self.hold);
        let mean = sum / n as f64;
        let win = (k * w, mean, bin_of(&self.bins, mean));
        let mut i = 0;
        while i < self.steps.len() {
            if self.steps[i].window(win, w, hold) {
                let s = self.steps.remove(i);
                self.step_results.push((s.index, s.t0, s.metrics()));
            } else {
                i += 1;
            }
        }
        let mut i = 0;
        while i < self.holds.len() {
            if self.holds[i].window(win, w, hold) {
                let h = self.holds.remove(i);
                self.hold_results.push((h.index, h.metrics()));
            } else {
                i += 1;
            }
        }
        let mut i = 0;
        while i < self.probes.len() {
            if self.probes[i].window(win, w, hold) {
                let p = self.probes.remove(i);
                self.probe_results.push((p.index, p.metrics()));
            } else {
                i += 1;
            }
        }
    }

    /// The summary, as [`summarize`] gives it for the same run.
    pub fn finish(mut self, neurons_used: usize, wall_s: f64, interrupted: bool) -> Summary {
        self.drain(u64::MAX);
        let end = self.duration_us;
        for s in &mut self.steps {
            if s.t1.is_none() {
                s.end(end);
            }
        }
        for h in &mut self.holds {
            h.run.to = Some(h.next_change.unwrap_or(end));
        }
        for p in &mut self.probes {
            p.run.to = p.run.to.map(|b| b.min(end));
        }
        if let Some(win) = self.cur.take() {
            self.window(win);
        }
        for s in std::mem::take(&mut self.steps) {
            self.step_results.push((s.index, s.t0, s.metrics()));
        }
        for h in std::mem::take(&mut self.holds) {
            self.hold_results.push((h.index, h.metrics()));
        }
        for p in std::mem::take(&mut self.probes) {
            self.probe_results.push((p.index, p.metrics()));
        }
        self.step_results.sort_by_key(|x| x.0);
        self.hold_results.sort_by_key(|x| x.0);
        self.probe_results.sort_by_key(|x| x.0);
        let probes = &self.probe_windows;
        let in_probe = |t: u64| probes.iter().any(|&(a, l)| t >= a && t < a + l);
        let steps = std::mem::take(&mut self.step_results)
            .into_iter()
            .filter(|s| !in_probe(s.1))
            .map(|s| s.2)
            .collect();
        let holds: Vec<HoldMetrics> = self.hold_results.drain(..).map(|h| h.1).collect();
        let probes = self.probe_results.drain(..).map(|p| p.1).collect();
        Summary::closed_loop(
            end,
            steps,
            holds,
            probes,
            neurons_used,
            self.spikes,
            wall_s,
            interrupted,
        )
    }
}

impl crate::trace::Recorder for MetricsStream {
    fn start(&mut self, bins: &[(f64, f64)]) -> std::io::Result<()> {
        self.set_bins(bins);
        Ok(())
    }
    fn hold(&mut self, start_us: u64, end_us: u64) -> std::io::Result<()> {
        MetricsStream::hold(self, start_us, end_us);
        Ok(())
    }
    fn probe(&mut self, probe: &crate::trace::ProbeWindow) -> std::io::Result<()> {
        MetricsStream::probe(self, probe);
        Ok(())
    }
    fn learning(&mut self, _: u64, _: bool) -> std::io::Result<()> {
        Ok(())
    }
    fn events_given(&mut self, t_us: u64) -> std::io::Result<()> {
        MetricsStream::events_given(self, t_us);
        Ok(())
    }
    fn spikes(&mut self, spikes: &[(u64, u8)]) -> std::io::Result<()> {
        MetricsStream::spikes(self, spikes.len());
        Ok(())
    }
    fn row(&mut self, row: &crate::trace::TraceRow) -> std::io::Result<()> {
        MetricsStream::row(self, row);
        Ok(())
    }
    fn motor(&mut self, _: &[MotorUpdate]) -> std::io::Result<()> {
        Ok(())
    }
    fn reached(&mut self, t_us: u64) -> std::io::Result<()> {
        MetricsStream::reached(self, t_us);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trace::TraceRow;

    fn trace(rows: u64, gyro: impl Fn(u64) -> i32) -> Trace {
        Trace {
            duration_us: rows * 5_000,
            rows: (0..rows)
                .map(|i| TraceRow {
                    t_us: (i + 1) * 5_000,
                    gyro: gyro(i),
                    bin: 0,
                    goal: Some(1),
                    command: 0,
                    perturbation: 0.0,
                })
                .collect(),
            bins: vec![(0.0, 800.0), (800.0, 1200.0), (1200.0, 2000.0)],
            ..Trace::default()
        }
    }

    /// A run that is one goal step (no goal change for 30 min) keeps at most `STEADY_ROWS`
    /// samples, then bounded buckets, and gives the steady mean and std of every sample
    /// after the settling point to within rounding.
    #[test]
    fn a_long_single_step_stays_bounded() {
        let t = trace(360_000, |i| 1000 + (i % 7) as i32 - 3);
        let cfg = MetricsConfig::default();
        let mut m = MetricsStream::new(&cfg, &t.bins);
        let mut peak = 0;
        for r in &t.rows {
            m.row(r);
            m.events_given(r.t_us);
            if let Some(Steady::Rows(rows)) = m.steps.first().map(|s| &s.steady) {
                peak = peak.max(rows.len());
            }
            assert!(m.queue.len() <= 1);
        }
        m.reached(t.duration_us);
        assert!(peak <= STEADY_ROWS);
        let Some(Steady::Buckets { buckets, .. }) = m.steps.first().map(|s| &s.steady) else {
            panic!("a 30 min step goes to buckets");
        };
        assert!(buckets.len() <= STEADY_BUCKETS);
        let streamed = m.finish(0, 1.0, false);
        let reference = summarize(&t, &cfg, 0, 1.0, false);
        let (a, b) = (&streamed.steps[0], &reference.steps[0]);
        assert_eq!(
            (a.reached, a.settling_s, a.length_s),
            (b.reached, b.settling_s, b.length_s)
        );
        assert!((a.mean - b.mean).abs() < 1e-3, "{} vs {}", a.mean, b.mean);
        assert!((a.std - b.std).abs() < 1e-3, "{} vs {}", a.std, b.std);
    }

    #[test]
    fn integer_moments_give_the_two_pass_mean_and_std() {
        let xs = [1000, 1003, 997, 1200, 850, 1001, 999];
        let mut m = Moments::default();
        xs.iter().for_each(|&x| m.add(x));
        let (mean, std) = m.mean_std();
        let (m2, s2) = mean_std(&xs.map(f64::from));
        assert_eq!(mean, m2);
        assert!((std - s2).abs() <= 1e-12 * s2);
        assert_eq!(Moments::default().mean_std(), (0.0, 0.0));
    }
}
