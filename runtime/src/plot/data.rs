//! The bounded data a figure is drawn from ([`FigureData`]): exact series up to a capacity,
//! then decimated per time bucket, so drawing a run of any length takes bounded memory.

use super::*;

/// Points a series keeps exactly; beyond, it is min/max-decimated ([`Series`]).
pub(super) const SERIES_POINTS: usize = 1 << 16;
/// Points a settling curve keeps exactly.
pub(super) const CURVE_POINTS: usize = 512;
/// Goal steps whose settling curves are kept (later steps are not drawn).
pub(super) const MAX_CURVES: usize = 1024;
/// Spikes kept exactly for the rasters; beyond, an occupancy grid ([`Raster`]).
pub(super) const RASTER_SPIKES: usize = 1 << 20;
/// Columns of the raster occupancy grid (several per pixel column of any usual width).
pub(super) const RASTER_COLUMNS: usize = 8192;
/// The largest gyro axis drawn: beyond, axes and values are clamped.
pub(super) const Y_LIMIT: f64 = 1e12;

/// A drawn line's points `(x, y)`, x non-decreasing: exact up to a capacity, then decimated by
/// x buckets keeping each bucket's first, lowest, highest and last point (the shape a pixel
/// column shows), the bucket width doubling as the series grows.
#[derive(Clone, Debug, Default)]
pub(super) struct Series {
    pub(super) pts: Vec<(f64, f64)>,
    pub(super) cap: usize,
    pub(super) width: f64,
}

impl Series {
    pub(super) fn new(cap: usize) -> Series {
        Series {
            pts: Vec::new(),
            cap: cap.max(16),
            width: 0.0,
        }
    }

    /// The stroke width to draw with: `exact` while exact; 1 once decimated, since a wide
    /// stroke's mitred joins turn the min/max reversals into long spikes.
    pub(super) fn stroke(&self, exact: u32) -> u32 {
        if self.width > 0.0 { 1 } else { exact }
    }

    pub(super) fn push(&mut self, p: (f64, f64)) {
        self.pts.push(p);
        if self.pts.len() >= self.cap {
            self.compact();
        }
    }

    pub(super) fn compact(&mut self) {
        let (Some(first), Some(last)) = (self.pts.first(), self.pts.last()) else {
            return;
        };
        let span = last.0 - first.0;
        if self.width.is_nan() || self.width <= 0.0 {
            self.width = (span / (self.cap / 8) as f64).max(1e-9);
        }
        loop {
            self.decimate();
            if self.pts.len() <= self.cap / 2 || !self.width.is_finite() {
                return;
            }
            self.width *= 2.0;
        }
    }

    pub(super) fn decimate(&mut self) {
        let width = self.width;
        let bucket = |x: f64| (x / width).floor();
        let mut out = Vec::with_capacity(self.pts.len() / 2);
        let mut i = 0;
        while i < self.pts.len() {
            let b = bucket(self.pts[i].0);
            let mut j = i;
            let (mut lo, mut hi) = (i, i);
            while j < self.pts.len() && bucket(self.pts[j].0) == b {
                if self.pts[j].1.total_cmp(&self.pts[lo].1).is_lt() {
                    lo = j;
                }
                if self.pts[j].1.total_cmp(&self.pts[hi].1).is_gt() {
                    hi = j;
                }
                j += 1;
            }
            let mut keep = [i, lo, hi, j - 1];
            keep.sort_unstable();
            let mut prev = usize::MAX;
            for k in keep {
                if k != prev {
                    out.push(self.pts[k]);
                    prev = k;
                }
            }
            i = j;
        }
        self.pts = out;
    }
}

/// Output spikes for the rasters: every spike `(t_us << 8) | neuron` up to a capacity, then
/// per neuron a bitmap of time columns whose width doubles as the run grows.
#[derive(Clone, Debug)]
pub(super) enum Raster {
    Exact(Vec<u64>),
    Grid { col_us: u64, bits: Vec<Vec<u64>> },
}

impl Raster {
    pub(super) fn push(&mut self, t: u64, n: u8) {
        match self {
            Raster::Exact(v) => {
                v.push((t << 8) | u64::from(n));
                if v.len() >= RASTER_SPIKES {
                    let span = (v.last().map_or(0, |x| x >> 8) + 1).max(1);
                    let col_us = span.div_ceil(RASTER_COLUMNS as u64 / 2).max(1);
                    let mut grid = Raster::Grid {
                        col_us,
                        bits: vec![vec![0; RASTER_COLUMNS / 64]; snn_rolls::NEURONS],
                    };
                    for &x in v.iter() {
                        grid.push(x >> 8, (x & 0xff) as u8);
                    }
                    *self = grid;
                }
            }
            Raster::Grid { col_us, bits } => {
                let mut c = t / *col_us;
                while c >= RASTER_COLUMNS as u64 {
                    for row in bits.iter_mut() {
                        let mut merged = vec![0u64; RASTER_COLUMNS / 64];
                        for j in 0..RASTER_COLUMNS {
                            if row[j / 64] >> (j % 64) & 1 == 1 {
                                merged[j / 128] |= 1 << ((j / 2) % 64);
                            }
                        }
                        *row = merged;
                    }
                    *col_us *= 2;
                    c = t / *col_us;
                }
                bits[usize::from(n)][c as usize / 64] |= 1 << (c % 64);
            }
        }
    }

    /// Calls `f(t_us, neuron)` per spike (per occupied column: its start), in time order per
    /// neuron.
    pub(super) fn for_each(&self, mut f: impl FnMut(u64, u8)) {
        match self {
            Raster::Exact(v) => v.iter().for_each(|&x| f(x >> 8, (x & 0xff) as u8)),
            Raster::Grid { col_us, bits } => {
                for (n, row) in bits.iter().enumerate() {
                    for j in 0..RASTER_COLUMNS {
                        if row[j / 64] >> (j % 64) & 1 == 1 {
                            f(j as u64 * col_us, n as u8);
                        }
                    }
                }
            }
        }
    }
}

/// One goal step's 100 ms means, for the settling plot.
#[derive(Clone, Debug)]
pub(super) struct Curve {
    /// Start, s (the step's `t_s`).
    pub(super) a: f64,
    pub(super) t0_us: u64,
    /// End, s, once known (`t_s + length_s`).
    pub(super) b: Option<f64>,
    pub(super) pts: Series,
}

/// What the figures draw, gathered as the run goes in bounded memory: every event of the
/// schedule, the goal segments, and the gyro, its 100 ms means, the motor command, the spikes
/// and the steps' curves, each exact up to a capacity above the shipped experiments' sizes and
/// decimated beyond (see [`Series`] and [`Raster`]), so that a run of any length draws in the
/// same memory.
#[derive(Clone, Debug)]
pub struct FigureData {
    pub(super) duration_us: u64,
    pub(super) bins: Vec<(f64, f64)>,
    pub(super) holds: Vec<(u64, u64)>,
    pub(super) probes: Vec<ProbeWindow>,
    pub(super) learning: Vec<(u64, bool)>,
    pub(super) segments: Vec<(f64, f64, Option<usize>)>,
    pub(super) seg_prev_t: f64,
    pub(super) raw: Series,
    pub(super) smooth: Series,
    pub(super) smooth_cur: (u64, f64, usize),
    pub(super) motor: Series,
    pub(super) motor_prev: f64,
    pub(super) u_max: Option<i32>,
    pub(super) spikes: Raster,
    pub(super) last_row_us: Option<u64>,
    pub(super) prev_goal: Option<Option<usize>>,
    pub(super) curves: Vec<Curve>,
    /// Command events to mark on the time axis: `(t µs, label)` ([`FigureData::set_marks`]).
    pub(super) marks: Vec<(u64, String)>,
    /// Curves that may still take points.
    pub(super) open: Vec<usize>,
    /// An open-loop run's command states (none in closed loop).
    pub(super) commands: Option<CommandStates>,
}

/// The command states of an open-loop run: per command, its value from each change on
/// (changes come only from the schedule's events, so they are as many as the file's events).
#[derive(Clone, Debug, Default)]
pub(super) struct CommandStates {
    pub(super) names: Vec<String>,
    /// Per command, how many values it has.
    pub(super) values: Vec<usize>,
    pub(super) changes: Vec<Vec<(u64, Option<usize>)>>,
    /// Whether the run has motor taps (the motor panel is drawn only then).
    pub(super) motors: bool,
}

pub(super) const SMOOTH_US: u64 = 100_000;

impl Default for FigureData {
    fn default() -> Self {
        let mut motor = Series::new(SERIES_POINTS);
        motor.push((0.0, 0.0));
        FigureData {
            duration_us: 0,
            bins: Vec::new(),
            holds: Vec::new(),
            probes: Vec::new(),
            learning: Vec::new(),
            segments: Vec::new(),
            seg_prev_t: 0.0,
            raw: Series::new(SERIES_POINTS),
            smooth: Series::new(SERIES_POINTS),
            smooth_cur: (u64::MAX, 0.0, 0),
            motor,
            motor_prev: 0.0,
            u_max: None,
            spikes: Raster::Exact(Vec::new()),
            last_row_us: None,
            prev_goal: None,
            curves: Vec::new(),
            open: Vec::new(),
            commands: None,
            marks: Vec::new(),
        }
    }
}

impl FigureData {
    /// Nothing recorded yet.
    pub fn new() -> FigureData {
        FigureData::default()
    }

    /// The figure data of a recorded trace.
    pub fn from_trace(trace: &Trace) -> FigureData {
        let mut d = FigureData::new();
        // Recording into memory cannot fail.
        let _ = trace.replay(&mut d);
        d.finish();
        d
    }

    /// Sets the command events marked on the run figure's time axis, `(t µs, label)` (those
    /// at or after the end of the recorded run are not drawn).
    pub fn set_marks(&mut self, marks: Vec<(u64, String)>) {
        self.marks = marks;
    }

    pub(super) fn smooth_point(&mut self, p: (f64, f64)) {
        self.smooth.push(p);
        self.open.retain(|&i| {
            let c = &mut self.curves[i];
            if c.b.is_some_and(|b| p.0 > b) {
                return false;
            }
            if p.0 >= c.a {
                c.pts.push(p);
            }
            true
        });
    }

    /// Closes the last 100 ms mean and the last step (call once, at the end).
    pub fn finish(&mut self) {
        let (k0, sum, n) = self.smooth_cur;
        if n > 0 {
            self.close_curves(self.duration_us);
            self.smooth_point((secs(k0 * SMOOTH_US + SMOOTH_US / 2), sum / n as f64));
            self.smooth_cur = (u64::MAX, 0.0, 0);
        }
        self.close_curves(self.duration_us);
    }

    pub(super) fn close_curves(&mut self, t1: u64) {
        for &i in &self.open {
            let c = &mut self.curves[i];
            if c.b.is_none() {
                c.b = Some(c.a + secs(t1 - c.t0_us));
            }
        }
    }

    pub(super) fn record_row(&mut self, r: &TraceRow) {
        let t = secs(r.t_us);
        match self.segments.last_mut() {
            Some(last) if last.2 == r.goal => last.1 = t,
            _ => self.segments.push((self.seg_prev_t, t, r.goal)),
        }
        self.seg_prev_t = t;
        if self.prev_goal != Some(r.goal) {
            let t0 = self.last_row_us.unwrap_or(0);
            self.close_curves(t0);
            if r.goal.is_some() && self.curves.len() < MAX_CURVES {
                self.open.push(self.curves.len());
                self.curves.push(Curve {
                    a: secs(t0),
                    t0_us: t0,
                    b: None,
                    pts: Series::new(CURVE_POINTS),
                });
            }
            self.prev_goal = Some(r.goal);
        }
        self.last_row_us = Some(r.t_us);
        self.raw.push((t, f64::from(r.gyro)));
        let k = r.t_us.saturating_sub(1) / SMOOTH_US;
        let (k0, sum, n) = self.smooth_cur;
        if k != k0 && n > 0 {
            self.smooth_point((secs(k0 * SMOOTH_US + SMOOTH_US / 2), sum / n as f64));
            self.smooth_cur = (k, f64::from(r.gyro), 1);
        } else {
            self.smooth_cur = (k, sum + f64::from(r.gyro), n + 1);
        }
    }
}

impl Recorder for FigureData {
    fn start(&mut self, bins: &[(f64, f64)]) -> std::io::Result<()> {
        self.bins = bins.to_vec();
        Ok(())
    }
    fn hold(&mut self, start_us: u64, end_us: u64) -> std::io::Result<()> {
        self.holds.push((start_us, end_us));
        Ok(())
    }
    fn probe(&mut self, probe: &ProbeWindow) -> std::io::Result<()> {
        self.probes.push(probe.clone());
        Ok(())
    }
    fn learning(&mut self, t_us: u64, on: bool) -> std::io::Result<()> {
        self.learning.push((t_us, on));
        Ok(())
    }
    fn spikes(&mut self, spikes: &[(u64, u8)]) -> std::io::Result<()> {
        for &(t, n) in spikes {
            self.spikes.push(t, n);
        }
        Ok(())
    }
    fn row(&mut self, row: &TraceRow) -> std::io::Result<()> {
        self.record_row(row);
        Ok(())
    }
    fn motor(&mut self, updates: &[MotorUpdate]) -> std::io::Result<()> {
        for m in updates {
            let t = secs(m.t_us);
            self.motor.push((t, self.motor_prev));
            self.motor_prev = f64::from(m.command);
            self.motor.push((t, self.motor_prev));
            self.u_max = Some(self.u_max.map_or(m.command, |u| u.max(m.command)));
        }
        Ok(())
    }
    fn reached(&mut self, t_us: u64) -> std::io::Result<()> {
        self.duration_us = t_us;
        Ok(())
    }
    fn open_start(&mut self, columns: &OpenColumns) -> std::io::Result<()> {
        self.commands = Some(CommandStates {
            names: columns.commands.clone(),
            values: columns.values.clone(),
            changes: vec![Vec::new(); columns.commands.len()],
            motors: !columns.motors.is_empty(),
        });
        Ok(())
    }
    fn open_row(&mut self, row: &OpenRow) -> std::io::Result<()> {
        if let Some(c) = &mut self.commands {
            for (ch, &v) in c.changes.iter_mut().zip(&row.commands) {
                if ch.last().is_none_or(|l| l.1 != v) {
                    ch.push((row.t_us, v));
                }
            }
        }
        Ok(())
    }
}
