//! The closed loop: robot → sensor encoder → chip → motor decoder → robot, on a schedule.
//!
//! One tick is one gyro sample period `T` (5 ms). Tick `[t, t+T)`:
//! 1. apply the schedule's events due at or before `t` (commands, holds, learning, probes);
//! 2. build the stimuli for `[t, t+T)`: the sensor encoder (bin of the latest sample) and the
//!    command encoder, merged in time order;
//! 3. advance the chip to `t+T`, collecting its output spikes;
//! 4. poll the robot to `t+T`, parse its `-S7` lines, bin each sample, record a trace row;
//! 5. feed the spikes to the motor decoder; each window closing at `t+T` sends `!MV0=<u>`.
//!
//! The robot is started with `!M+`, `!MV0=0` and `!S+128,<T in ms>`. The progress callback runs
//! every 100 ms of simulated time; returning `ControlFlow::Break` stops the run and returns the
//! trace so far (marked interrupted). The runner never prints.
//!
//! An image without sensor routes runs open loop ([`Runner::run_open_loop`]): no robot, the
//! schedule alone drives the commands.

use std::ops::ControlFlow;
use std::time::Instant;

use super::{Action, Experiment, ExperimentErrors, ImageDescription};
use crate::interface::{
    CommandEncoder, InterfaceError, MotorDecoder, MotorUpdate, SensorEncoder, SpikingChip,
    StimulusTrains,
};
use crate::robot::{Robot, RobotError, RobotReply, SimPushbot, parse_reply};
use crate::trace::{OpenColumns, OpenRow, ProbeWindow, Recorder, Trace, TraceRow};

/// A robot that can be held back on a schedule (the simulated one; a real robot's operator).
pub trait HoldBack {
    /// Schedules a hold from `start_us` for `length_us`.
    fn hold(&mut self, start_us: u64, length_us: u64);
    /// The hold strength at `t_us`, 0..1 (for the trace).
    fn perturbation(&self, t_us: u64) -> f64;
}

impl HoldBack for SimPushbot {
    fn hold(&mut self, start_us: u64, length_us: u64) {
        self.plant_mut().add_hold(start_us, length_us);
    }
    fn perturbation(&self, t_us: u64) -> f64 {
        self.plant().perturbation(t_us)
    }
}

/// Where a run is, for a progress bar.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    /// Simulated time reached, µs.
    pub t_us: u64,
    /// Total simulated time, µs.
    pub duration_us: u64,
    /// Wall-clock time so far, s.
    pub wall_s: f64,
}

/// The result of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunOutput {
    /// What was recorded.
    pub trace: Trace,
    /// True if the progress callback stopped the run early.
    pub interrupted: bool,
    /// Wall-clock time, s.
    pub wall_s: f64,
    /// The plastic synapses at the end ([`Runner::run`] leaves it empty: a [`SpikingChip`] has
    /// no read-out; `session::run_experiment` reads the emulated chip's).
    pub learned: crate::learned::LearnedState,
}

impl RunOutput {
    /// The run's metrics under the experiment's metric settings, with the plant's own noise at
    /// each step's mean (what `summary.json` holds).
    pub fn summary(&self, exp: &Experiment, neurons_used: usize) -> crate::metrics::Summary {
        let mut s = crate::metrics::summarize(
            &self.trace,
            &exp.metrics,
            neurons_used,
            self.wall_s,
            self.interrupted,
        )
        .with_plant_noise(&exp.plant)
        .with_plastic(self.learned.counts());
        if let Some(open) = &self.trace.open {
            // Open loop: no goal, so probes report spike counts instead of settling.
            s.probes.clear();
            s.open_loop = Some(crate::metrics::OpenStats::of_trace(
                &self.trace,
                &open.columns.populations,
            ));
        }
        s
    }
}

/// Why a run could not start or continue.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The experiment does not fit the image.
    #[error("{0}")]
    Experiment(#[from] ExperimentErrors),
    /// A route or tap of the image is malformed.
    #[error(transparent)]
    Interface(#[from] InterfaceError),
    /// The chip failed.
    #[error(transparent)]
    Chip(#[from] crate::interface::ChipError),
    /// The robot sent something unreadable or refused a command.
    #[error(transparent)]
    Robot(#[from] RobotError),
    /// An output file could not be written while the run went on.
    #[error("writing outputs: {0}")]
    Output(#[from] std::io::Error),
}

/// How a recorded run ended ([`Runner::run_recording`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunEnd {
    /// True if the progress callback stopped the run early.
    pub interrupted: bool,
    /// Wall-clock time, s.
    pub wall_s: f64,
}

type ProgressFn<'a> = Box<dyn FnMut(&Progress) -> ControlFlow<()> + 'a>;

/// Runs an experiment in closed loop.
pub struct Runner<'a> {
    exp: &'a Experiment,
    image: &'a ImageDescription,
    progress: Option<ProgressFn<'a>>,
}

impl<'a> Runner<'a> {
    /// A runner for an experiment already checked against nothing; [`Runner::run`] checks it
    /// against `image` before the first tick.
    pub fn new(exp: &'a Experiment, image: &'a ImageDescription) -> Runner<'a> {
        Runner {
            exp,
            image,
            progress: None,
        }
    }

    /// Sets the progress callback (called every 100 ms simulated).
    pub fn on_progress(mut self, f: impl FnMut(&Progress) -> ControlFlow<()> + 'a) -> Self {
        self.progress = Some(Box::new(f));
        self
    }

    /// Runs the experiment on `chip` and `robot`, both fresh at t = 0, keeping the whole
    /// [`Trace`] in memory.
    pub fn run<C, R>(&mut self, chip: &mut C, robot: &mut R) -> Result<RunOutput, RunError>
    where
        C: SpikingChip,
        R: Robot + HoldBack,
    {
        let mut trace = Trace::default();
        let end = self.run_recording(chip, robot, &mut trace)?;
        Ok(RunOutput {
            trace,
            interrupted: end.interrupted,
            wall_s: end.wall_s,
            learned: crate::learned::LearnedState::default(),
        })
    }

    /// Runs the experiment on `chip` and `robot`, both fresh at t = 0, giving everything it
    /// records to `rec` as it goes (see [`Recorder`] for the order).
    pub fn run_recording<C, R, Rec>(
        &mut self,
        chip: &mut C,
        robot: &mut R,
        rec: &mut Rec,
    ) -> Result<RunEnd, RunError>
    where
        C: SpikingChip,
        R: Robot + HoldBack,
        Rec: Recorder + ?Sized,
    {
        self.exp.check(self.image)?;
        if self.image.open_loop() {
            return self.open_loop(chip, rec);
        }
        let (exp, image) = (self.exp, self.image);
        // check() guarantees one sensor and one motor exist.
        let sensor_spec = image.sensors[0].clone();
        let channel = sensor_spec.channel;
        let mut sensor = SensorEncoder::new(sensor_spec)?;
        let mut commands = CommandEncoder::new(image.commands.clone())?;
        let mut motor = MotorDecoder::new(image.motors[0].clone())?;
        let goal_idx = commands.index_of(&exp.goal);
        let tick = exp.plant.sample_period.us();
        let bins: Vec<(f64, f64)> = (0..sensor.spec().bins())
            .map(|b| sensor.spec().bin_range(b))
            .collect();
        rec.start(&bins)?;
        robot.send("!M+")?;
        robot.send("!MV0=0")?;
        robot.send(&format!("!S+128,{}", (tick / 1000).max(1)))?;
        let started = Instant::now();
        let mut next_event = 0;
        let mut last_command = 0;
        let mut stimuli = StimulusTrains::new();
        let mut spikes = Vec::new();
        let mut updates: Vec<MotorUpdate> = Vec::new();
        let mut interrupted = false;
        let mut t = 0;
        while t < exp.duration.us() {
            let to = (t + tick).min(exp.duration.us());
            for e in exp.due(&mut next_event, t) {
                if let Some(length) = apply_event(e, &mut commands, chip, rec)? {
                    robot.hold(e.at.us(), length);
                    rec.hold(e.at.us(), e.at.us() + length)?;
                }
            }
            rec.events_given(t)?;
            // The slice's stimuli as trains, the sensor's first: expanded, the sensor's
            // stimuli and the commands' stably merged by time (equal times: the sensor's
            // first, then command order).
            stimuli.clear();
            sensor.trains(t, to, &mut stimuli);
            commands.trains(t, to, &mut stimuli);
            spikes.clear();
            chip.advance_trains(to, &stimuli, &mut spikes)?;
            rec.spikes(&spikes)?;
            for (ts, line) in robot.poll(to)? {
                // A real robot also sends other lines (echoes, other sensors): only gyro lines
                // matter here, and a malformed gyro line is an error.
                if !line.trim_start().starts_with("-S7") {
                    continue;
                }
                let RobotReply::Gyro(xyz) = parse_reply(&line)?;
                let bin = sensor.sample(xyz);
                rec.row(&TraceRow {
                    t_us: ts,
                    gyro: xyz[channel],
                    bin,
                    goal: goal_idx.and_then(|g| commands.value(g)),
                    command: last_command,
                    perturbation: robot.perturbation(ts),
                })?;
            }
            updates.clear();
            motor.feed(&spikes, to, &mut updates);
            for u in &updates {
                robot.send(&format!("!MV0={}", u.command))?;
                last_command = u.command;
            }
            rec.motor(&updates)?;
            t = to;
            rec.reached(t)?;
            if self.stop_requested(t, started) {
                interrupted = t < exp.duration.us();
                break;
            }
        }
        Ok(RunEnd {
            interrupted,
            wall_s: started.elapsed().as_secs_f64(),
        })
    }
}

impl Runner<'_> {
    /// Runs the experiment on `chip` alone, fresh at t = 0 (an image without sensor routes):
    /// no plant, the schedule's events drive the commands (see the module docs for the
    /// closed loop).
    ///
    /// One tick is [`OPEN_LOOP_TICK_US`]. Tick `[t, t+T)`: apply the events due at or before
    /// `t`, record an [`OpenRow`] (the commands' values and the motor taps' latest outputs),
    /// advance the chip to `t+T` under the commands' stimuli, and feed its spikes to every
    /// motor tap (the first one's outputs also go to [`Recorder::motor`]).
    pub fn run_open_loop<C>(&mut self, chip: &mut C) -> Result<RunOutput, RunError>
    where
        C: SpikingChip,
    {
        self.exp.check(self.image)?;
        let mut trace = Trace::default();
        let end = self.open_loop(chip, &mut trace)?;
        Ok(RunOutput {
            trace,
            interrupted: end.interrupted,
            wall_s: end.wall_s,
            learned: crate::learned::LearnedState::default(),
        })
    }

    /// The open loop, on an experiment already checked against an open-loop image.
    fn open_loop<C, Rec>(&mut self, chip: &mut C, rec: &mut Rec) -> Result<RunEnd, RunError>
    where
        C: SpikingChip,
        Rec: Recorder + ?Sized,
    {
        let (exp, image) = (self.exp, self.image);
        let mut commands = CommandEncoder::new(image.commands.clone())?;
        let mut motors = image
            .motors
            .iter()
            .map(|m| MotorDecoder::new(m.clone()))
            .collect::<Result<Vec<_>, _>>()?;
        let columns = OpenColumns {
            commands: image.commands.iter().map(|c| c.name.clone()).collect(),
            values: image.commands.iter().map(|c| c.values.len()).collect(),
            motors: image.motors.iter().map(|m| m.name.clone()).collect(),
            populations: image
                .populations
                .iter()
                .map(|p| (p.name.clone(), p.neurons.clone()))
                .collect(),
        };
        rec.start(&[])?;
        rec.open_start(&columns)?;
        let started = Instant::now();
        let mut next_event = 0;
        let mut row = OpenRow {
            t_us: 0,
            commands: vec![None; image.commands.len()],
            motors: vec![0; image.motors.len()],
        };
        let mut stimuli = StimulusTrains::new();
        let mut spikes = Vec::new();
        let mut updates: Vec<MotorUpdate> = Vec::new();
        let mut interrupted = false;
        let mut t = 0;
        while t < exp.duration.us() {
            let to = (t + OPEN_LOOP_TICK_US).min(exp.duration.us());
            for e in exp.due(&mut next_event, t) {
                // check() refuses holds in open loop: there is no robot to hold.
                apply_event(e, &mut commands, chip, rec)?;
            }
            rec.events_given(t)?;
            row.t_us = t;
            for (i, v) in row.commands.iter_mut().enumerate() {
                *v = commands.value(i);
            }
            rec.open_row(&row)?;
            stimuli.clear();
            commands.trains(t, to, &mut stimuli);
            spikes.clear();
            chip.advance_trains(to, &stimuli, &mut spikes)?;
            rec.spikes(&spikes)?;
            for (k, m) in motors.iter_mut().enumerate() {
                updates.clear();
                m.feed(&spikes, to, &mut updates);
                if let Some(u) = updates.last() {
                    row.motors[k] = u.command;
                }
                if k == 0 {
                    rec.motor(&updates)?;
                }
            }
            t = to;
            rec.reached(t)?;
            if self.stop_requested(t, started) {
                interrupted = t < exp.duration.us();
                break;
            }
        }
        Ok(RunEnd {
            interrupted,
            wall_s: started.elapsed().as_secs_f64(),
        })
    }
}

impl Runner<'_> {
    /// Calls the progress callback every 100 ms of simulated time; true if it asks to stop.
    fn stop_requested(&mut self, t: u64, started: Instant) -> bool {
        if !t.is_multiple_of(100_000) {
            return false;
        }
        let duration_us = self.exp.duration.us();
        let Some(f) = self.progress.as_mut() else {
            return false;
        };
        f(&Progress {
            t_us: t,
            duration_us,
            wall_s: started.elapsed().as_secs_f64(),
        })
        .is_break()
    }
}

/// Applies one scheduled event that concerns the chip (command values, learning, probes) in
/// either loop; a hold is the robot's, so its length (µs) is returned for the caller.
fn apply_event<C, Rec>(
    e: &super::Event,
    commands: &mut CommandEncoder,
    chip: &mut C,
    rec: &mut Rec,
) -> Result<Option<u64>, RunError>
where
    C: SpikingChip,
    Rec: Recorder + ?Sized,
{
    let (command, value) = match &e.action {
        Action::Set { command, value } => (command, Some(*value)),
        Action::Off { command } => (command, None),
        Action::Switch { command, on } => (command, on.then_some(0)),
        Action::Hold { length } => return Ok(Some(length.us())),
        Action::Learning(on) => {
            chip.set_learning(*on);
            rec.learning(e.at.us(), *on)?;
            return Ok(None);
        }
        Action::Probe { name, length } => {
            rec.probe(&ProbeWindow {
                name: name.clone(),
                start_us: e.at.us(),
                length_us: length.us(),
            })?;
            return Ok(None);
        }
    };
    if let Some(i) = commands.index_of(command) {
        commands.set(i, value);
    }
    Ok(None)
}

/// The tick of an open-loop run, µs: the closed loop's default gyro sample period, so that the
/// commands' stimuli are built in the same slices.
pub const OPEN_LOOP_TICK_US: u64 = 5_000;

/// Where a finished (or interrupted) run's files could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// A CSV or JSON file.
    #[error("writing outputs: {0}")]
    Io(#[from] std::io::Error),
    /// A figure.
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
}

/// Writes everything a recorded run produced into `dir`: `trace.csv`, `spikes.csv`,
/// `weights.csv`, `summary.json`, `figure.png/.svg` and `settling.png/.svg`, each atomically.
/// Returns the
/// summary. This is the in-memory reference of [`RunFiles`], which writes the same files as
/// the run goes.
pub fn write_outputs(
    dir: &std::path::Path,
    out: &RunOutput,
    exp: &Experiment,
    image: &ImageDescription,
    figure: &crate::plot::FigureSpec,
) -> Result<crate::metrics::Summary, OutputError> {
    let summary = out.summary(exp, image.neurons_used());
    let pops = crate::trace::PopulationMap::new(
        image
            .populations
            .iter()
            .map(|p| (p.name.as_str(), p.neurons.as_slice())),
    );
    out.trace.write_csvs(dir, &pops)?;
    out.learned.write(dir)?;
    summary.write(dir)?;
    let mut data = crate::plot::FigureData::from_trace(&out.trace);
    data.set_marks(command_marks(exp));
    crate::plot::write_run_figure_data(dir, &data, image, figure)?;
    if out.trace.open.is_some() {
        return Ok(summary);
    }
    let title = format!(
        "{}: gyro per goal step, aligned at the goal change",
        figure.title
    );
    crate::plot::write_settling_figure(dir, &out.trace, &summary, &title)?;
    Ok(summary)
}

/// The experiment's command events for the run figure's time axis: every `set`, `off` and
/// `switch` except the goal command's (the gyro panel shows the goal as its shaded bin).
fn command_marks(exp: &Experiment) -> Vec<(u64, String)> {
    exp.events
        .iter()
        .filter_map(|e| {
            let label = match &e.action {
                Action::Set { command, value } => (command, format!("{command} = {value}")),
                Action::Off { command } => (command, format!("{command} off")),
                Action::Switch { command, on } => (
                    command,
                    format!("{command} {}", if *on { "on" } else { "off" }),
                ),
                _ => return None,
            };
            (*label.0 != exp.goal).then(|| (e.at.us(), label.1))
        })
        .collect()
}

/// The outputs of a run written as it goes ([`Recorder`]): `trace.csv` and `spikes.csv`
/// streamed to disk, the metrics computed incrementally ([`MetricsStream`]) and the figures'
/// data kept bounded ([`FigureData`]), so memory does not grow with the run's length.
/// [`RunFiles::finish`] then writes `summary.json` and the figures; the files are the same,
/// byte for byte (figures: pixel for pixel while the run is under the figure data's
/// capacities), as [`write_outputs`] writes from the whole trace.
///
/// [`MetricsStream`]: crate::MetricsStream
/// [`FigureData`]: crate::FigureData
pub struct RunFiles {
    csv: Option<crate::trace::CsvStream>,
    metrics: crate::metrics::MetricsStream,
    figure: Option<crate::plot::FigureData>,
    /// An open-loop run's counts (set by [`Recorder::open_start`]).
    open: Option<crate::metrics::OpenStats>,
    learned: crate::learned::LearnedState,
}

impl RunFiles {
    /// Outputs into `dir` (created if missing): spikes labelled by `pops`; with `figures`
    /// false, only the metrics are kept (no files until [`RunFiles::finish`]).
    pub fn create(
        dir: Option<&std::path::Path>,
        exp: &Experiment,
        pops: crate::trace::PopulationMap,
        figures: bool,
    ) -> std::io::Result<RunFiles> {
        Ok(RunFiles {
            csv: dir
                .map(|d| crate::trace::CsvStream::create(d, pops))
                .transpose()?,
            metrics: crate::metrics::MetricsStream::new(&exp.metrics, &[]),
            figure: figures.then(crate::plot::FigureData::new),
            open: None,
            learned: crate::learned::LearnedState::default(),
        })
    }

    /// Only the metrics (`snn suite`): nothing is written.
    pub fn summary_only(exp: &Experiment) -> RunFiles {
        RunFiles {
            csv: None,
            metrics: crate::metrics::MetricsStream::new(&exp.metrics, &[]),
            figure: None,
            open: None,
            learned: crate::learned::LearnedState::default(),
        }
    }

    /// The plastic synapses at the end of the run, for `weights.csv` and the summary's
    /// `"plastic"` (none until this is called).
    pub fn set_learned(&mut self, learned: crate::learned::LearnedState) {
        self.learned = learned;
    }

    /// Closes the CSV files and computes the summary (with the plant's noise and the plastic
    /// counts, as [`RunOutput::summary`]); with a `dir`, writes `weights.csv`, `summary.json`
    /// and (with figures) the figures there. Returns the summary.
    pub fn finish(
        mut self,
        dir: Option<&std::path::Path>,
        end: RunEnd,
        exp: &Experiment,
        image: &ImageDescription,
        figure: &crate::plot::FigureSpec,
    ) -> Result<crate::metrics::Summary, OutputError> {
        if let Some(csv) = self.csv.take() {
            csv.finish()?;
        }
        let mut summary = self
            .metrics
            .finish(image.neurons_used(), end.wall_s, end.interrupted)
            .with_plant_noise(&exp.plant)
            .with_plastic(self.learned.counts());
        let open_loop = self.open.is_some();
        summary.open_loop = self.open.as_ref().map(crate::metrics::OpenStats::finish);
        let Some(dir) = dir else {
            return Ok(summary);
        };
        self.learned.write(dir)?;
        summary.write(dir)?;
        if let Some(mut data) = self.figure.take() {
            data.finish();
            data.set_marks(command_marks(exp));
            crate::plot::write_run_figure_data(dir, &data, image, figure)?;
            // Without a plant there is no gyro to align at goal changes: no settling plot.
            if open_loop {
                return Ok(summary);
            }
            let title = format!(
                "{}: gyro per goal step, aligned at the goal change",
                figure.title
            );
            crate::plot::write_settling_figure_data(dir, &data, &summary, &title)?;
        }
        Ok(summary)
    }
}

impl Recorder for RunFiles {
    fn start(&mut self, bins: &[(f64, f64)]) -> std::io::Result<()> {
        self.metrics.set_bins(bins);
        if let Some(f) = &mut self.figure {
            f.start(bins)?;
        }
        Ok(())
    }
    fn hold(&mut self, start_us: u64, end_us: u64) -> std::io::Result<()> {
        self.metrics.hold(start_us, end_us);
        if let Some(f) = &mut self.figure {
            f.hold(start_us, end_us)?;
        }
        Ok(())
    }
    fn probe(&mut self, probe: &ProbeWindow) -> std::io::Result<()> {
        match &mut self.open {
            Some(o) => o.probe(probe),
            None => self.metrics.probe(probe),
        }
        if let Some(f) = &mut self.figure {
            f.probe(probe)?;
        }
        Ok(())
    }
    fn learning(&mut self, t_us: u64, on: bool) -> std::io::Result<()> {
        if let Some(f) = &mut self.figure {
            f.learning(t_us, on)?;
        }
        Ok(())
    }
    fn events_given(&mut self, t_us: u64) -> std::io::Result<()> {
        self.metrics.events_given(t_us);
        Ok(())
    }
    fn spikes(&mut self, spikes: &[(u64, u8)]) -> std::io::Result<()> {
        self.metrics.spikes(spikes.len());
        if let Some(o) = &mut self.open {
            o.spikes(spikes);
        }
        if let Some(c) = &mut self.csv {
            c.spikes(spikes)?;
        }
        if let Some(f) = &mut self.figure {
            f.spikes(spikes)?;
        }
        Ok(())
    }
    fn row(&mut self, row: &TraceRow) -> std::io::Result<()> {
        self.metrics.row(row);
        if let Some(c) = &mut self.csv {
            c.row(row)?;
        }
        if let Some(f) = &mut self.figure {
            f.row(row)?;
        }
        Ok(())
    }
    fn motor(&mut self, updates: &[MotorUpdate]) -> std::io::Result<()> {
        if let Some(f) = &mut self.figure {
            f.motor(updates)?;
        }
        Ok(())
    }
    fn reached(&mut self, t_us: u64) -> std::io::Result<()> {
        self.metrics.reached(t_us);
        if let Some(o) = &mut self.open {
            o.reached(t_us);
        }
        if let Some(f) = &mut self.figure {
            f.reached(t_us)?;
        }
        Ok(())
    }
    fn open_start(&mut self, columns: &OpenColumns) -> std::io::Result<()> {
        self.open = Some(crate::metrics::OpenStats::new(&columns.populations));
        if let Some(c) = &mut self.csv {
            c.set_open_columns(columns)?;
        }
        if let Some(f) = &mut self.figure {
            f.open_start(columns)?;
        }
        Ok(())
    }
    fn open_row(&mut self, row: &OpenRow) -> std::io::Result<()> {
        if let Some(c) = &mut self.csv {
            c.open_row(row)?;
        }
        if let Some(f) = &mut self.figure {
            f.open_row(row)?;
        }
        Ok(())
    }
}
