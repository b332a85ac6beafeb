//! What a closed-loop run records, and how it is written: `trace.csv`, `spikes.csv`.
//!
//! Files are written atomically ([`crate::output`]): a run interrupted at any point leaves each
//! output either complete (for the time simulated so far) or absent, never truncated.
//!
//! `trace.csv` has one row per gyro sample:
//! `time_s,gyro,bin,goal,command,perturbation` (goal empty when no goal is set; command is the
//! last speed command sent; perturbation is the hold-back strength 0..1).
//! An open-loop run (no plant: [`OpenColumns`]) writes instead one row per 5 ms tick:
//! `time_s,<command>...,<motor.NAME>...`: the tick's start, each command's active value (empty
//! when off) and each motor tap's latest output.
//! `spikes.csv` has one row per output spike: `time_s,neuron,population,index` (population and
//! index empty for neurons outside every population). The index is the logical one: `3` in a
//! 1-D population, `"2,3"` (row, column; quoted, as CSV requires) in a 2-D relation array when
//! the map knows the shapes ([`PopulationMap::with_shapes`]), the way the compiler and
//! `snn inspect` name neurons (`transform[2,3]`).

use std::fmt::Write as _;
use std::path::Path;

use serde::{Deserialize, Serialize};
use snn_rolls::PopShape;

use crate::interface::MotorUpdate;
use crate::output::{self, AtomicFile};

/// One gyro sample of a run, with the loop's state at that time.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TraceRow {
    /// Sample time, µs.
    pub t_us: u64,
    /// Raw gyro reading on the sensor's channel.
    pub gyro: i32,
    /// The sensor bin of the reading.
    pub bin: usize,
    /// The goal command's active value, if any.
    pub goal: Option<usize>,
    /// The last speed command sent to the robot.
    pub command: i32,
    /// Hold-back strength, 0..1.
    pub perturbation: f64,
}

/// The columns of an open-loop `trace.csv`: the image's commands, then its motor taps.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct OpenColumns {
    /// Command names, in the image's order.
    pub commands: Vec<String>,
    /// Per command, how many values it has (for figures; not a column).
    #[serde(default)]
    pub values: Vec<usize>,
    /// The image's populations `(name, physical neurons)`, for the summary's counts (not
    /// columns).
    #[serde(default)]
    pub populations: Vec<(String, Vec<u8>)>,
    /// Motor tap names, in the image's order.
    pub motors: Vec<String>,
}

impl OpenColumns {
    /// The `trace.csv` header line.
    pub fn header(&self) -> String {
        let mut s = String::from("time_s");
        for c in &self.commands {
            s.push(',');
            s.push_str(c);
        }
        for m in &self.motors {
            s.push_str(",motor.");
            s.push_str(m);
        }
        s.push('\n');
        s
    }
}

/// One tick of an open-loop run: the state in force from `t_us` for one tick.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct OpenRow {
    /// Tick start, µs.
    pub t_us: u64,
    /// Each command's active value (none: off), in [`OpenColumns::commands`] order.
    pub commands: Vec<Option<usize>>,
    /// Each motor tap's latest output (0 before its first window closes).
    pub motors: Vec<i32>,
}

/// What an open-loop run recorded besides spikes and schedule.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct OpenTrace {
    /// The columns.
    pub columns: OpenColumns,
    /// One row per tick.
    pub rows: Vec<OpenRow>,
}

/// A named probe window of the schedule.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ProbeWindow {
    /// The probe's name.
    pub name: String,
    /// Start, µs.
    pub start_us: u64,
    /// Length, µs.
    pub length_us: u64,
}

/// Everything a run produced, in time order.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Trace {
    /// Simulated time covered, µs.
    pub duration_us: u64,
    /// One row per gyro sample.
    pub rows: Vec<TraceRow>,
    /// Output spikes `(t_us, neuron)`.
    pub spikes: Vec<(u64, u8)>,
    /// Motor decoder output, one per window.
    pub motor: Vec<MotorUpdate>,
    /// Hold windows `(start_us, end_us)`.
    pub holds: Vec<(u64, u64)>,
    /// Probe windows.
    pub probes: Vec<ProbeWindow>,
    /// Times learning was switched `(t_us, enabled)`.
    pub learning: Vec<(u64, bool)>,
    /// The sensor's bin ranges `[lo, hi)` (the goal value v means bin v).
    pub bins: Vec<(f64, f64)>,
    /// An open-loop run's rows (then `rows` and `bins` are empty).
    #[serde(default)]
    pub open: Option<OpenTrace>,
}

impl Trace {
    /// The `trace.csv` text.
    pub fn trace_csv(&self) -> String {
        if let Some(open) = &self.open {
            let mut s = open.columns.header();
            for r in &open.rows {
                push_open_row(&mut s, r);
            }
            return s;
        }
        let mut s = String::from(TRACE_HEADER);
        for r in &self.rows {
            push_trace_row(&mut s, r);
        }
        s
    }

    /// The `spikes.csv` text, with population names from `pops`.
    pub fn spikes_csv(&self, pops: &PopulationMap) -> String {
        let mut s = String::from(SPIKES_HEADER);
        for &(t, n) in &self.spikes {
            push_spike_row(&mut s, pops, t, n);
        }
        s
    }

    /// Feeds this trace to `rec` in the order a run records it: spikes and motor updates first
    /// (their order relative to rows matters to no recorder), then the rows, each hold, probe
    /// and learning switch at `t` given after the rows up to `t` and before the later ones.
    pub fn replay(&self, rec: &mut impl Recorder) -> std::io::Result<()> {
        rec.start(&self.bins)?;
        if let Some(open) = &self.open {
            rec.open_start(&open.columns)?;
        }
        rec.spikes(&self.spikes)?;
        rec.motor(&self.motor)?;
        let (mut h, mut p, mut l) = (0, 0, 0);
        let mut events = |rec: &mut dyn Recorder, until: u64| -> std::io::Result<()> {
            loop {
                let th = self.holds.get(h).map(|x| x.0).filter(|&t| t <= until);
                let tp = self
                    .probes
                    .get(p)
                    .map(|x| x.start_us)
                    .filter(|&t| t <= until);
                let tl = self.learning.get(l).map(|x| x.0).filter(|&t| t <= until);
                let next = [th, tp, tl].into_iter().flatten().min();
                match next {
                    None => return Ok(()),
                    Some(t) if th == Some(t) => {
                        rec.hold(self.holds[h].0, self.holds[h].1)?;
                        h += 1;
                    }
                    Some(t) if tp == Some(t) => {
                        rec.probe(&self.probes[p])?;
                        p += 1;
                    }
                    Some(_) => {
                        rec.learning(self.learning[l].0, self.learning[l].1)?;
                        l += 1;
                    }
                }
            }
        };
        for r in &self.rows {
            // As in a run: events at t come after the rows up to t.
            let before = r.t_us.saturating_sub(1);
            events(rec, before)?;
            rec.events_given(before)?;
            rec.row(r)?;
        }
        for r in self.open.iter().flat_map(|o| &o.rows) {
            // An open-loop row at t shows the state after the events at t.
            events(rec, r.t_us)?;
            rec.events_given(r.t_us)?;
            rec.open_row(r)?;
        }
        events(rec, u64::MAX)?;
        rec.reached(self.duration_us)
    }

    /// Writes `trace.csv` and `spikes.csv` into `dir` (created if missing), atomically.
    pub fn write_csvs(&self, dir: &Path, pops: &PopulationMap) -> std::io::Result<()> {
        output::write_in(dir, "trace.csv", self.trace_csv().as_bytes())?;
        output::write_in(dir, "spikes.csv", self.spikes_csv(pops).as_bytes())
    }
}

const TRACE_HEADER: &str = "time_s,gyro,bin,goal,command,perturbation\n";
const SPIKES_HEADER: &str = "time_s,neuron,population,index\n";

/// Appends one `trace.csv` line.
fn push_trace_row(s: &mut String, r: &TraceRow) {
    // Writing into a String cannot fail.
    let _ = write!(s, "{:.3},{},{},", r.t_us as f64 * 1e-6, r.gyro, r.bin);
    if let Some(g) = r.goal {
        let _ = write!(s, "{g}");
    }
    let _ = writeln!(s, ",{},{:.3}", r.command, r.perturbation);
}

/// Appends one open-loop `trace.csv` line.
fn push_open_row(s: &mut String, r: &OpenRow) {
    let _ = write!(s, "{:.3}", r.t_us as f64 * 1e-6);
    for c in &r.commands {
        s.push(',');
        if let Some(v) = c {
            let _ = write!(s, "{v}");
        }
    }
    for m in &r.motors {
        let _ = write!(s, ",{m}");
    }
    s.push('\n');
}

/// Appends one `spikes.csv` line.
fn push_spike_row(s: &mut String, pops: &PopulationMap, t: u64, n: u8) {
    let (name, idx) = match pops.label(n) {
        // A 2-D index `r,c` holds the separator: quote it (RFC 4180).
        Some((name, i)) if i.contains(',') => (name, format!("\"{i}\"")),
        Some((name, i)) => (name, i),
        None => ("", String::new()),
    };
    let _ = writeln!(s, "{:.6},{},{},{}", t as f64 * 1e-6, n, name, idx);
}

/// What a run records, given as the run goes ([`Trace`] keeps it all; the streaming outputs
/// keep a bounded state). The runner calls, per tick `[t, t+T)`: the events due (`hold`,
/// `probe`, `learning`), then `events_given(t)`, then `spikes`, `row` per sample, `motor`, and
/// `reached(t+T)`.
pub trait Recorder {
    /// The sensor's bin ranges, before anything else.
    fn start(&mut self, bins: &[(f64, f64)]) -> std::io::Result<()>;
    /// A hold window `[start_us, end_us)`.
    fn hold(&mut self, start_us: u64, end_us: u64) -> std::io::Result<()>;
    /// A probe window.
    fn probe(&mut self, probe: &ProbeWindow) -> std::io::Result<()>;
    /// Learning switched at `t_us`.
    fn learning(&mut self, t_us: u64, on: bool) -> std::io::Result<()>;
    /// Every hold and probe at or before `t_us` has been given: rows up to `t_us` are final.
    fn events_given(&mut self, _t_us: u64) -> std::io::Result<()> {
        Ok(())
    }
    /// Output spikes `(t_us, neuron)`, in time order.
    fn spikes(&mut self, spikes: &[(u64, u8)]) -> std::io::Result<()>;
    /// One gyro sample (rows come in increasing time).
    fn row(&mut self, row: &TraceRow) -> std::io::Result<()>;
    /// Motor decoder outputs.
    fn motor(&mut self, updates: &[MotorUpdate]) -> std::io::Result<()>;
    /// An open-loop run's columns, right after `start` (a closed-loop run never calls it).
    fn open_start(&mut self, _columns: &OpenColumns) -> std::io::Result<()> {
        Ok(())
    }
    /// One open-loop tick, after the events due at its start (instead of `row`).
    fn open_row(&mut self, _row: &OpenRow) -> std::io::Result<()> {
        Ok(())
    }
    /// Simulated time covered so far.
    fn reached(&mut self, t_us: u64) -> std::io::Result<()>;
}

impl Recorder for Trace {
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
        self.spikes.extend_from_slice(spikes);
        Ok(())
    }
    fn row(&mut self, row: &TraceRow) -> std::io::Result<()> {
        self.rows.push(*row);
        Ok(())
    }
    fn motor(&mut self, updates: &[MotorUpdate]) -> std::io::Result<()> {
        self.motor.extend_from_slice(updates);
        Ok(())
    }
    fn reached(&mut self, t_us: u64) -> std::io::Result<()> {
        self.duration_us = t_us;
        Ok(())
    }
    fn open_start(&mut self, columns: &OpenColumns) -> std::io::Result<()> {
        self.open = Some(OpenTrace {
            columns: columns.clone(),
            rows: Vec::new(),
        });
        Ok(())
    }
    fn open_row(&mut self, row: &OpenRow) -> std::io::Result<()> {
        if let Some(o) = &mut self.open {
            o.rows.push(row.clone());
        }
        Ok(())
    }
}

/// `trace.csv` and `spikes.csv` written as the run goes, through buffers, into temporary files
/// that [`CsvStream::finish`] renames into place; dropped unfinished, it removes them, so each
/// file is complete or absent.
pub(crate) struct CsvStream {
    trace: AtomicFile,
    spikes: AtomicFile,
    pops: PopulationMap,
    line: String,
}

impl CsvStream {
    /// Starts both files in `dir` (created if missing); spikes are labelled with `pops`.
    pub(crate) fn create(dir: &Path, pops: PopulationMap) -> std::io::Result<CsvStream> {
        output::create_dir(dir)?;
        let trace = open_stream(dir, "trace.csv", TRACE_HEADER)?;
        let spikes = open_stream(dir, "spikes.csv", SPIKES_HEADER)?;
        Ok(CsvStream {
            trace,
            spikes,
            pops,
            line: String::new(),
        })
    }

    /// Writes one trace row.
    pub(crate) fn row(&mut self, r: &TraceRow) -> std::io::Result<()> {
        self.line.clear();
        push_trace_row(&mut self.line, r);
        self.trace.write_all(self.line.as_bytes())
    }

    /// Replaces `trace.csv`'s header with an open-loop run's columns (before any row).
    pub(crate) fn set_open_columns(&mut self, columns: &OpenColumns) -> std::io::Result<()> {
        self.trace.truncate()?;
        self.trace.write_all(columns.header().as_bytes())
    }

    /// Writes one open-loop row.
    pub(crate) fn open_row(&mut self, r: &OpenRow) -> std::io::Result<()> {
        self.line.clear();
        push_open_row(&mut self.line, r);
        self.trace.write_all(self.line.as_bytes())
    }

    /// Writes spike rows.
    pub(crate) fn spikes(&mut self, spikes: &[(u64, u8)]) -> std::io::Result<()> {
        self.line.clear();
        for &(t, n) in spikes {
            push_spike_row(&mut self.line, &self.pops, t, n);
        }
        self.spikes.write_all(self.line.as_bytes())
    }

    /// Flushes, syncs and renames both files into place.
    pub(crate) fn finish(self) -> std::io::Result<()> {
        self.trace.commit()?;
        self.spikes.commit()
    }
}

fn open_stream(dir: &Path, name: &str, header: &str) -> std::io::Result<AtomicFile> {
    let mut f = AtomicFile::create(dir.join(name))?;
    f.write_all(header.as_bytes())?;
    Ok(f)
}

/// Physical neuron → (population name, index in the population).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct PopulationMap {
    names: Vec<String>,
    by_neuron: Vec<Option<(usize, usize)>>,
    /// Per population, its shape if known ([`PopulationMap::with_shapes`]).
    shapes: Vec<Option<PopShape>>,
}

impl PopulationMap {
    /// Builds the map from `(name, physical neurons in index order)`; a neuron listed twice keeps
    /// its first population. Indices are flat (see [`PopulationMap::with_shapes`]).
    pub fn new<'a>(pops: impl IntoIterator<Item = (&'a str, &'a [u8])>) -> PopulationMap {
        Self::with_shapes(
            pops.into_iter()
                .map(|(name, neurons)| (name, neurons, None)),
        )
    }

    /// Like [`PopulationMap::new`], with each population's shape, so that [`Self::label`] (and
    /// `spikes.csv`) give a neuron of a 2-D population as `row,col`.
    pub fn with_shapes<'a>(
        pops: impl IntoIterator<Item = (&'a str, &'a [u8], Option<PopShape>)>,
    ) -> PopulationMap {
        let mut m = PopulationMap {
            names: Vec::new(),
            by_neuron: vec![None; snn_rolls::NEURONS],
            shapes: Vec::new(),
        };
        for (name, neurons, shape) in pops {
            let p = m.names.len();
            m.names.push(name.to_string());
            m.shapes.push(shape);
            for (i, &n) in neurons.iter().enumerate() {
                m.by_neuron[usize::from(n)].get_or_insert((p, i));
            }
        }
        m
    }

    /// The population and logical index of a physical neuron, written as the compiler writes
    /// it: `3`, or `2,3` (row, column) in a 2-D population whose shape the map knows.
    pub fn label(&self, neuron: u8) -> Option<(&str, String)> {
        let (p, i) = self.by_neuron[usize::from(neuron)]?;
        let index = match (self.shapes[p], u32::try_from(i)) {
            (Some(shape), Ok(i)) => shape.index_label(i),
            _ => i.to_string(),
        };
        Some((self.names[p].as_str(), index))
    }

    /// The population and index of a physical neuron.
    pub fn lookup(&self, neuron: u8) -> Option<(&str, usize)> {
        self.by_neuron[usize::from(neuron)].map(|(p, i)| (self.names[p].as_str(), i))
    }

    /// Number of neurons that belong to some population.
    pub fn neurons_used(&self) -> usize {
        self.by_neuron.iter().filter(|x| x.is_some()).count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spikes_of_a_2d_population_carry_row_and_column() {
        let (g, d) = ([7u8, 8], [10u8, 11, 12, 13, 14, 15]);
        let shaped = PopulationMap::with_shapes([
            ("goal", &g[..], Some(PopShape::D1(2))),
            ("delta", &d[..], Some(PopShape::D2(2, 3))),
        ]);
        let trace = Trace {
            spikes: vec![(1_000, 8), (2_000, 14), (3_000, 12), (4_000, 99)],
            ..Trace::default()
        };
        assert_eq!(
            trace.spikes_csv(&shaped),
            "time_s,neuron,population,index\n0.001000,8,goal,1\n0.002000,14,delta,\"1,1\"\n\
             0.003000,12,delta,\"0,2\"\n0.004000,99,,\n"
        );
        // Without shapes the index stays flat, as before.
        let flat = PopulationMap::new([("goal", &g[..]), ("delta", &d[..])]);
        assert_eq!(flat.label(14), Some(("delta", "4".to_string())));
        assert_eq!(shaped.lookup(14), Some(("delta", 4)));
    }
}
