//! The interface layer between the robot and the chip, driven by data (the image's routes/taps).
//!
//! Glatz et al., "Interfaces computed in software": the gyro, sampled at 200 Hz, is binned into one
//! of 5 ranges and the bin's feedback neuron is stimulated at 800 Hz; the goal is set by stimulating
//! inhibitory synapses of one goal neuron; the motor command is proportional to the spike count of
//! the rate-coded motor population in 100 ms windows. Nothing here knows those numbers: they come
//! from [`SensorSpec`], [`CommandSpec`] and [`MotorSpec`].
//!
//! Stimuli are AER stimulus events `(t_us, address)` with `address = row·256 + neuron`
//! (`rolls-chip.md` §2.1; rows 512–515 are virtual excitatory, 516–519 virtual inhibitory
//! synapses). Chip output is `(t_us, neuron)`. The chip is anything implementing [`SpikingChip`].
//!
//! **Bins.** With `w = (hi − lo)/bins`, bin `b` covers `[lo + b·w, lo + (b+1)·w)`; the last bin is
//! closed at `hi`, and readings outside `[lo, hi]` are clamped into the first or last bin.
//! **Trains** are regular at the spec's rate and phase-continuous: switching the target (a new bin)
//! does not restart the train; a train that was silent restarts at the time it is switched on.

use serde::{Deserialize, Serialize};
use snn_rolls::limits;

use crate::plant::Time;

/// Number of stimulus addresses: 520 synapse rows × 256 neurons.
pub const STIMULUS_ADDRESSES: u32 = snn_rolls::addr::STIMULUS_END;

/// The stimulus address of synapse row `row` (0–519) of neuron `neuron`.
pub fn stimulus_address(row: u16, neuron: u8) -> u32 {
    u32::from(row) * snn_rolls::NEURONS as u32 + u32::from(neuron)
}

/// A chip the closed loop can drive: stimuli in, output spikes out, learning on or off.
pub trait SpikingChip {
    /// Runs the chip up to `until_us`, applying `stimuli` (sorted by time, all `< until_us` and
    /// not before the previous `until_us`), and appends output spikes `(t_us, neuron)` in time order.
    /// An error (a stimulus the chip rejects, a lost connection to real hardware) ends the run.
    fn advance(
        &mut self,
        until_us: u64,
        stimuli: &[(u64, u32)],
        out: &mut Vec<(u64, u8)>,
    ) -> Result<(), ChipError>;
    /// [`Self::advance`] with the slice's stimuli as regular trains. The default expands
    /// them ([`StimulusTrains::expand`]) and calls [`Self::advance`]; a chip that takes
    /// trains directly must behave exactly as on the expanded events.
    fn advance_trains(
        &mut self,
        until_us: u64,
        stimuli: &StimulusTrains,
        out: &mut Vec<(u64, u8)>,
    ) -> Result<(), ChipError> {
        let mut ev = Vec::with_capacity(stimuli.events());
        stimuli.expand(&mut ev);
        self.advance(until_us, &ev, out)
    }
    /// Enables (true) or freezes (false) on-chip plasticity.
    fn set_learning(&mut self, enabled: bool);
}

/// One regular train of stimuli: spikes at `first_us + k · period_us` (k < `count`), each
/// into every address of a target list, in list order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StimulusTrain {
    /// Time of the first spike, µs.
    pub first_us: u64,
    /// Spike interval, µs (any value if `count` is 1).
    pub period_us: u64,
    /// Number of spikes, ≥ 1.
    pub count: u32,
    /// The target addresses: `StimulusTrains::targets[start..end]`.
    start: u32,
    end: u32,
}

/// One slice's stimuli as regular trains (the interface's form: a 5 kHz command to 69
/// targets is one train per 5 ms slice, not 1725 events).
///
/// Its **expanded form** ([`Self::expand`]) is the chip API's event list: every train's
/// events, the trains in push order, stably sorted by time (equal times: earlier-pushed
/// trains first, each train's targets in list order).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct StimulusTrains {
    trains: Vec<StimulusTrain>,
    targets: Vec<u32>,
}

impl StimulusTrains {
    /// No trains.
    pub fn new() -> Self {
        Self::default()
    }

    /// Removes every train (keeps the buffers).
    pub fn clear(&mut self) {
        self.trains.clear();
        self.targets.clear();
    }

    /// Appends a train of `count` spikes (nothing if `count` is 0 or there are no targets).
    pub fn push(&mut self, first_us: u64, period_us: u64, count: u32, targets: &[u32]) {
        if count == 0 || targets.is_empty() {
            return;
        }
        let start = self.targets.len() as u32;
        self.targets.extend_from_slice(targets);
        self.trains.push(StimulusTrain {
            first_us,
            period_us: if count == 1 { 0 } else { period_us },
            count,
            start,
            end: self.targets.len() as u32,
        });
    }

    /// Appends the spike times `times` (strictly increasing) into `targets`, as few trains
    /// as there are runs of equal intervals (each train as long as its interval holds).
    pub fn push_times(&mut self, times: &[u64], targets: &[u32]) {
        let mut i = 0;
        while i < times.len() {
            let first = times[i];
            let mut count = 1;
            let mut period = 0;
            if let Some(&second) = times.get(i + 1) {
                period = second - first;
                count = 2;
                while times
                    .get(i + count)
                    .is_some_and(|&t| t - times[i + count - 1] == period)
                {
                    count += 1;
                }
            }
            self.push(first, period, count as u32, targets);
            i += count;
        }
    }

    /// The trains, in push order, each with its targets.
    pub fn iter(&self) -> impl Iterator<Item = (&StimulusTrain, &[u32])> {
        self.trains
            .iter()
            .map(|t| (t, &self.targets[t.start as usize..t.end as usize]))
    }

    /// Train `i` (in push order) and its targets.
    pub fn train(&self, i: usize) -> (&StimulusTrain, &[u32]) {
        let t = &self.trains[i];
        (t, &self.targets[t.start as usize..t.end as usize])
    }

    /// Whether there are no trains.
    pub fn is_empty(&self) -> bool {
        self.trains.is_empty()
    }

    /// Number of stimulus events in the expanded form.
    pub fn events(&self) -> usize {
        self.iter().map(|(t, a)| t.count as usize * a.len()).sum()
    }

    /// Appends the expanded form (see the type) to `out`: the (time, train) pairs of every
    /// spike sorted (trains are few, spikes per train in time order), then each spike's
    /// targets.
    pub fn expand(&self, out: &mut Vec<(u64, u32)>) {
        self.expand_with(out, &mut Vec::new());
    }

    /// [`Self::expand`] with a reusable scratch buffer for the (time, train) pairs.
    pub fn expand_with(&self, out: &mut Vec<(u64, u32)>, spikes: &mut Vec<(u64, usize)>) {
        spikes.clear();
        for (i, t) in self.trains.iter().enumerate() {
            spikes.extend((0..u64::from(t.count)).map(|k| (t.first_us + k * t.period_us, i)));
        }
        // Equal (time, train) pairs are equal: an unstable sort gives the stable order.
        spikes.sort_unstable();
        out.reserve(self.events());
        for &(at, i) in spikes.iter() {
            let (_, targets) = self.train(i);
            out.extend(targets.iter().map(|&a| (at, a)));
        }
    }
}

/// A chip that could not run a step.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("chip: {0}")]
pub struct ChipError(pub String);

/// A bad interface description.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{what} `{name}`: {problem}")]
pub struct InterfaceError {
    /// `sensor`, `command` or `motor`.
    pub what: &'static str,
    /// Its name.
    pub name: String,
    /// What is wrong.
    pub problem: String,
}

fn check_addresses(
    what: &'static str,
    name: &str,
    sets: &[Vec<u32>],
) -> Result<(), InterfaceError> {
    for a in sets.iter().flatten() {
        if *a >= STIMULUS_ADDRESSES {
            return Err(InterfaceError {
                what,
                name: name.to_string(),
                problem: format!("stimulus address {a} is beyond the 520×256 stimulus space"),
            });
        }
    }
    Ok(())
}

fn check_rate(what: &'static str, name: &str, rate: f64) -> Result<(), InterfaceError> {
    if rate.is_finite() && rate > 0.0 && rate <= 100_000.0 {
        Ok(())
    } else {
        Err(InterfaceError {
            what,
            name: name.to_string(),
            problem: format!("rate must be in (0, 100000] Hz, got {rate}"),
        })
    }
}

/// A regular spike train with a continuous phase.
#[derive(Clone, Debug)]
struct RegularTrain {
    period_us: f64,
    next_us: Option<f64>,
}

impl RegularTrain {
    fn new(rate_hz: f64) -> Self {
        RegularTrain {
            period_us: 1e6 / rate_hz,
            next_us: None,
        }
    }

    /// Calls `f(t)` for every spike in `[from, to)`; `on = false` silences (and forgets the phase).
    fn emit(&mut self, from: u64, to: u64, on: bool, mut f: impl FnMut(u64)) {
        if !on {
            self.next_us = None;
            return;
        }
        let mut t = self.next_us.unwrap_or(from as f64).max(from as f64);
        while t < to as f64 {
            f(t.round() as u64);
            t += self.period_us;
        }
        self.next_us = Some(t);
    }
}

/// A sensor route: a gyro channel binned into ranges, one set of stimulus targets per bin.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    /// Name of the route (e.g. the population it feeds, `F`).
    pub name: String,
    /// Gyro axis: 0 = x, 1 = y, 2 = z (yaw).
    pub channel: usize,
    /// Lower edge of the first bin, raw units.
    pub lo: f64,
    /// Upper edge of the last bin, raw units.
    pub hi: f64,
    /// Per bin, the stimulus addresses to drive (the number of bins is `targets.len()`).
    pub targets: Vec<Vec<u32>>,
    /// Stimulation rate of the active bin's targets, Hz.
    pub rate_hz: f64,
}

impl SensorSpec {
    /// Number of bins.
    pub fn bins(&self) -> usize {
        self.targets.len()
    }

    /// The range `[lo, hi)` of bin `b` (the last one closed).
    pub fn bin_range(&self, b: usize) -> (f64, f64) {
        let w = (self.hi - self.lo) / self.bins().max(1) as f64;
        (self.lo + b as f64 * w, self.lo + (b + 1) as f64 * w)
    }

    /// The bin of a reading, clamped into the range.
    pub fn bin_of(&self, value: f64) -> usize {
        let n = self.bins().max(1);
        let w = (self.hi - self.lo) / n as f64;
        let b = ((value - self.lo) / w).floor();
        if b.is_nan() || b < 0.0 {
            0
        } else {
            (b as usize).min(n - 1)
        }
    }

    /// Checks the description.
    pub fn validate(&self) -> Result<(), InterfaceError> {
        let err = |p: String| InterfaceError {
            what: "sensor",
            name: self.name.clone(),
            problem: p,
        };
        if self.channel > 2 {
            return Err(err(format!(
                "channel must be 0, 1 or 2, got {}",
                self.channel
            )));
        }
        // The image's bounds: finite ends and a finite width, so every bin edge is a number.
        let within = |x: f64| x.abs() <= limits::SENSOR_RANGE_LIMIT;
        if !(within(self.lo) && within(self.hi) && self.hi > self.lo) {
            return Err(err(format!(
                "need lo < hi within ±{:e}, got {}..{}",
                limits::SENSOR_RANGE_LIMIT,
                self.lo,
                self.hi
            )));
        }
        if !(1..=limits::MAX_BINS as usize).contains(&self.targets.len()) {
            return Err(err(format!(
                "needs 1..={} bins, has {}",
                limits::MAX_BINS,
                self.targets.len()
            )));
        }
        check_rate("sensor", &self.name, self.rate_hz)?;
        check_addresses("sensor", &self.name, &self.targets)
    }
}

/// Bins gyro samples and stimulates the active bin's targets until the next sample.
#[derive(Clone, Debug)]
pub struct SensorEncoder {
    spec: SensorSpec,
    bin: Option<usize>,
    train: RegularTrain,
    /// Scratch for [`Self::trains`]: the slice's spike times.
    times: Vec<u64>,
}

impl SensorEncoder {
    /// An encoder for a valid spec; silent until the first sample.
    pub fn new(spec: SensorSpec) -> Result<SensorEncoder, InterfaceError> {
        spec.validate()?;
        Ok(SensorEncoder {
            train: RegularTrain::new(spec.rate_hz),
            spec,
            bin: None,
            times: Vec::new(),
        })
    }

    /// The description.
    pub fn spec(&self) -> &SensorSpec {
        &self.spec
    }

    /// Takes a sample (all three gyro axes); returns the new bin.
    pub fn sample(&mut self, xyz: [i32; 3]) -> usize {
        let b = self.spec.bin_of(f64::from(xyz[self.spec.channel]));
        self.bin = Some(b);
        b
    }

    /// The bin of the last sample.
    pub fn bin(&self) -> Option<usize> {
        self.bin
    }

    /// Appends the stimuli for `[from, to)` as trains to `out`: their expanded form is
    /// what [`Self::stimuli`] gives.
    pub fn trains(&mut self, from: u64, to: u64, out: &mut StimulusTrains) {
        let targets = self.bin.map(|b| &self.spec.targets[b]);
        let times = &mut self.times;
        times.clear();
        self.train
            .emit(from, to, targets.is_some(), |t| times.push(t));
        if let Some(targets) = targets {
            out.push_times(times, targets);
        }
    }

    /// Appends the stimuli for `[from, to)` (time order) to `out`.
    pub fn stimuli(&mut self, from: u64, to: u64, out: &mut Vec<(u64, u32)>) {
        let targets = self.bin.map(|b| &self.spec.targets[b]);
        self.train.emit(from, to, targets.is_some(), |t| {
            for &a in targets.into_iter().flatten() {
                out.push((t, a));
            }
        });
    }
}

/// An indexed command route: value `v` stimulates `values[v]`. A switch is a command with one value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CommandSpec {
    /// Name used by experiments (`goal`, `freeze_feedback`, ...).
    pub name: String,
    /// Per value, the stimulus addresses (inhibitory or excitatory virtual synapses).
    pub values: Vec<Vec<u32>>,
    /// Stimulation rate, Hz.
    pub rate_hz: f64,
    /// The value active from t = 0 (e.g. a tonic drive), if any.
    #[serde(default)]
    pub initial: Option<usize>,
}

impl CommandSpec {
    /// Checks the description.
    pub fn validate(&self) -> Result<(), InterfaceError> {
        if !(1..=limits::MAX_VALUES as usize).contains(&self.values.len()) {
            return Err(InterfaceError {
                what: "command",
                name: self.name.clone(),
                problem: format!(
                    "needs 1..={} values, has {}",
                    limits::MAX_VALUES,
                    self.values.len()
                ),
            });
        }
        if let Some(v) = self.initial.filter(|&v| v >= self.values.len()) {
            return Err(InterfaceError {
                what: "command",
                name: self.name.clone(),
                problem: format!("initial value {v} out of 0..{}", self.values.len()),
            });
        }
        check_rate("command", &self.name, self.rate_hz)?;
        check_addresses("command", &self.name, &self.values)
    }
}

/// Stimulates the active value of every command.
#[derive(Clone, Debug)]
pub struct CommandEncoder {
    specs: Vec<CommandSpec>,
    active: Vec<Option<usize>>,
    trains: Vec<RegularTrain>,
    /// Scratch for [`Self::stimuli`]: (spike time, command) of the slice's train spikes.
    spikes: Vec<(u64, usize)>,
    /// Scratch for [`Self::trains`]: one command's spike times.
    times: Vec<u64>,
}

impl CommandEncoder {
    /// An encoder with every command at its initial value.
    pub fn new(specs: Vec<CommandSpec>) -> Result<CommandEncoder, InterfaceError> {
        for s in &specs {
            s.validate()?;
        }
        Ok(CommandEncoder {
            active: specs.iter().map(|s| s.initial).collect(),
            trains: specs.iter().map(|s| RegularTrain::new(s.rate_hz)).collect(),
            spikes: Vec::new(),
            times: Vec::new(),
            specs,
        })
    }

    /// The index of a command by name.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.specs.iter().position(|s| s.name == name)
    }

    /// The descriptions, in index order.
    pub fn specs(&self) -> &[CommandSpec] {
        &self.specs
    }

    /// Sets command `index` to `value` (`None` = off). Out-of-range values switch it off.
    pub fn set(&mut self, index: usize, value: Option<usize>) {
        if let Some(spec) = self.specs.get(index) {
            self.active[index] = value.filter(|&v| v < spec.values.len());
        }
    }

    /// The active value of command `index`.
    pub fn value(&self, index: usize) -> Option<usize> {
        self.active.get(index).copied().flatten()
    }

    /// Appends the stimuli for `[from, to)` as trains to `out`, command after command: their
    /// expanded form is what [`Self::stimuli`] gives (equal times in command order).
    pub fn trains(&mut self, from: u64, to: u64, out: &mut StimulusTrains) {
        let mut times = std::mem::take(&mut self.times);
        for (k, train) in self.trains.iter_mut().enumerate() {
            times.clear();
            train.emit(from, to, self.active[k].is_some(), |t| times.push(t));
            if let Some(v) = self.active[k] {
                out.push_times(&times, &self.specs[k].values[v]);
            }
        }
        self.times = times;
    }

    /// Appends the stimuli for `[from, to)`, sorted by time, to `out`.
    ///
    /// Equal times come in command order, each command's targets in their order (what a
    /// stable sort of the commands' streams by time gives). Each train's spikes are in time
    /// order (at most 100 kHz: the rounded times strictly increase), so only the slice's
    /// (time, command) pairs are sorted, not every stimulus (a 5 kHz command to 69 targets
    /// is 25 pairs and 1725 stimuli per 5 ms).
    pub fn stimuli(&mut self, from: u64, to: u64, out: &mut Vec<(u64, u32)>) {
        let spikes = &mut self.spikes;
        spikes.clear();
        for (k, train) in self.trains.iter_mut().enumerate() {
            train.emit(from, to, self.active[k].is_some(), |t| spikes.push((t, k)));
        }
        spikes.sort_unstable();
        for &(t, k) in spikes.iter() {
            if let Some(v) = self.active[k] {
                out.extend(self.specs[k].values[v].iter().map(|&a| (t, a)));
            }
        }
    }
}

/// A motor tap: count the spikes of `neurons` per window,
/// command = clamp(round(gain × count + offset)).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotorSpec {
    /// Name of the tap (e.g. `Mr`).
    pub name: String,
    /// The physical neurons counted.
    pub neurons: Vec<u8>,
    /// Counting window (the paper: 100 ms).
    pub window: Time,
    /// Command steps per spike.
    pub gain: f64,
    /// Constant added before rounding (0 unless the source writes one).
    #[serde(default)]
    pub offset: f64,
    /// Lowest command sent.
    pub min: i32,
    /// Highest command sent.
    pub max: i32,
}

/// One decoded motor command.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct MotorUpdate {
    /// End of the window, µs: the time the command is sent.
    pub t_us: u64,
    /// Spikes counted in the window.
    pub count: u32,
    /// The command.
    pub command: i32,
}

/// Counts output spikes per window and turns the count into a speed command.
#[derive(Clone, Debug)]
pub struct MotorDecoder {
    spec: MotorSpec,
    counted: Vec<bool>,
    window_end: u64,
    count: u32,
}

impl MotorDecoder {
    /// A decoder whose first window is `[0, window)`.
    pub fn new(spec: MotorSpec) -> Result<MotorDecoder, InterfaceError> {
        let err = |p: &str| InterfaceError {
            what: "motor",
            name: spec.name.clone(),
            problem: p.to_string(),
        };
        // The image's window bounds: one update per window, so a µs window would flood the
        // run with updates and a huge one overflow the window's end.
        let (lo, hi) = limits::WINDOW_RANGE_S;
        if !(Time::from_secs(lo)..=Time::from_secs(hi)).contains(&spec.window) {
            return Err(err(&format!(
                "window must be within {lo} ..= {hi} s, got {} µs",
                spec.window.us()
            )));
        }
        if !spec.gain.is_finite() || !spec.offset.is_finite() || spec.min > spec.max {
            return Err(err("need a finite gain and offset and min <= max"));
        }
        if spec.neurons.is_empty() {
            return Err(err("counts no neuron"));
        }
        let mut counted = vec![false; snn_rolls::NEURONS];
        for &n in &spec.neurons {
            counted[usize::from(n)] = true;
        }
        Ok(MotorDecoder {
            window_end: spec.window.us(),
            spec,
            counted,
            count: 0,
        })
    }

    /// The description.
    pub fn spec(&self) -> &MotorSpec {
        &self.spec
    }

    /// The command for a count.
    pub fn command_for(&self, count: u32) -> i32 {
        let u = (self.spec.gain * f64::from(count) + self.spec.offset).round();
        u.clamp(f64::from(self.spec.min), f64::from(self.spec.max)) as i32
    }

    /// Counts `spikes` (time order) and closes every window ending at or before `until_us`,
    /// appending one update per closed window.
    pub fn feed(&mut self, spikes: &[(u64, u8)], until_us: u64, out: &mut Vec<MotorUpdate>) {
        for &(t, n) in spikes {
            while t >= self.window_end {
                self.close(out);
            }
            if self.counted[usize::from(n)] {
                self.count += 1;
            }
        }
        while until_us >= self.window_end {
            self.close(out);
        }
    }

    fn close(&mut self, out: &mut Vec<MotorUpdate>) {
        out.push(MotorUpdate {
            t_us: self.window_end,
            count: self.count,
            command: self.command_for(self.count),
        });
        self.count = 0;
        self.window_end += self.spec.window.us();
    }
}

/// A linear rate-coded stand-in for a chip, for tests and dry runs: every stimulus adds its
/// address's weight to the target neuron's accumulator (virtual inhibitory rows subtract), and the
/// neuron fires, at that stimulus's time, each time the accumulator reaches 1. So neuron k fires
/// regularly at `w × (input rate)`. The accumulator is floored at −1 so inhibition does not bank.
#[derive(Clone, Debug)]
pub struct RateChip {
    exc_weight: f64,
    inh_weight: f64,
    acc: Vec<f64>,
    learning: bool,
}

impl RateChip {
    /// A chip where each excitatory stimulus adds `exc_weight` and each virtual inhibitory one
    /// subtracts `inh_weight`.
    pub fn new(exc_weight: f64, inh_weight: f64) -> RateChip {
        RateChip {
            exc_weight,
            inh_weight,
            acc: vec![0.0; snn_rolls::NEURONS],
            learning: false,
        }
    }

    /// Whether learning is currently enabled.
    pub fn learning(&self) -> bool {
        self.learning
    }
}

impl SpikingChip for RateChip {
    fn advance(
        &mut self,
        _until_us: u64,
        stimuli: &[(u64, u32)],
        out: &mut Vec<(u64, u8)>,
    ) -> Result<(), ChipError> {
        for &(t, a) in stimuli {
            let (row, n) = (
                a / snn_rolls::NEURONS as u32,
                (a % snn_rolls::NEURONS as u32) as usize,
            );
            let w = if (516..520).contains(&row) {
                -self.inh_weight
            } else {
                self.exc_weight
            };
            self.acc[n] = (self.acc[n] + w).max(-1.0);
            if self.acc[n] >= 1.0 {
                self.acc[n] -= 1.0;
                out.push((t, n as u8));
            }
        }
        Ok(())
    }

    fn set_learning(&mut self, enabled: bool) {
        self.learning = enabled;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What `CommandEncoder::stimuli` gave before: each command's stream, concatenated in
    /// command order and stably sorted by time.
    fn stable_sorted(
        specs: &[CommandSpec],
        from: u64,
        to: u64,
        trains: &mut [RegularTrain],
    ) -> Vec<(u64, u32)> {
        let mut out = Vec::new();
        for (k, spec) in specs.iter().enumerate() {
            let targets = spec.initial.map(|v| &spec.values[v]);
            trains[k].emit(from, to, targets.is_some(), |t| {
                for &a in targets.into_iter().flatten() {
                    out.push((t, a));
                }
            });
        }
        out.sort_by_key(|&(t, _)| t);
        out
    }

    /// A command of four targets `base + 7 i` (value 0) or one, `base + 1` (value 1).
    fn spec(name: &str, rate_hz: f64, base: u32, initial: Option<usize>) -> CommandSpec {
        CommandSpec {
            name: name.into(),
            values: vec![(0..4).map(|i| base + 7 * i).collect(), vec![base + 1]],
            rate_hz,
            initial,
        }
    }

    /// The trains of a sensor and the commands, expanded, are the events the loop sent
    /// before: the sensor's stimuli and the commands', stably merged by time.
    #[test]
    fn the_trains_expand_to_the_stimuli() {
        let specs = vec![
            spec("a", 5000.0, stimulus_address(516, 0), Some(0)),
            spec("b", 800.0, stimulus_address(515, 0), Some(0)),
            spec("c", 1000.0, stimulus_address(512, 0), None),
            spec("d", 3000.0, stimulus_address(519, 3), Some(1)),
            spec("e", 333.0, stimulus_address(513, 9), Some(0)),
        ];
        let sensor = SensorSpec {
            name: "F".into(),
            channel: 2,
            lo: -10.0,
            hi: 10.0,
            targets: vec![
                vec![stimulus_address(512, 40), stimulus_address(512, 41)],
                vec![stimulus_address(513, 3)],
            ],
            rate_hz: 800.0,
        };
        let (mut enc, mut enc2) = (
            CommandEncoder::new(specs.clone()).expect("valid"),
            CommandEncoder::new(specs).expect("valid"),
        );
        let (mut sen, mut sen2) = (
            SensorEncoder::new(sensor.clone()).expect("valid"),
            SensorEncoder::new(sensor).expect("valid"),
        );
        let mut t = 0;
        let mut trains = StimulusTrains::new();
        let (mut regular, mut split) = (0, 0);
        for (i, slice) in [5_000u64, 5_000, 1_234, 10_000, 5_000, 777]
            .into_iter()
            .enumerate()
        {
            if i == 1 {
                enc.set(3, None);
                enc2.set(3, None);
            }
            if i == 2 {
                enc.set(3, Some(0));
                enc2.set(3, Some(0));
            }
            if i > 0 {
                let g = [0, 0, 5 - 10 * (i as i32 % 2)];
                sen.sample(g);
                sen2.sample(g);
            }
            let mut want = Vec::new();
            sen.stimuli(t, t + slice, &mut want);
            let cut = want.len();
            enc.stimuli(t, t + slice, &mut want);
            let (a, b) = want.split_at(cut);
            let mut want = [a, b].concat();
            want.sort_by_key(|e| e.0);
            trains.clear();
            sen2.trains(t, t + slice, &mut trains);
            enc2.trains(t, t + slice, &mut trains);
            let mut got = Vec::new();
            trains.expand(&mut got);
            assert_eq!(got, want);
            assert_eq!(trains.events(), want.len());
            regular += trains.iter().filter(|(x, _)| x.count > 2).count();
            split += trains.iter().filter(|(x, _)| x.count <= 2).count();
            t += slice;
        }
        assert!(regular > 10 && split > 0, "{regular} {split}");
    }

    #[test]
    fn command_stimuli_come_in_the_order_of_a_stable_sort() {
        // Rates with common multiples (equal times across commands), one command off.
        let specs = vec![
            spec("a", 5000.0, stimulus_address(516, 0), Some(0)),
            spec("b", 200.0, stimulus_address(515, 0), Some(0)),
            spec("c", 1000.0, stimulus_address(512, 0), None),
            spec("d", 1000.0, stimulus_address(519, 3), Some(1)),
            spec("e", 333.0, stimulus_address(513, 9), Some(0)),
        ];
        let mut enc = CommandEncoder::new(specs.clone()).expect("valid");
        let mut trains: Vec<RegularTrain> =
            specs.iter().map(|s| RegularTrain::new(s.rate_hz)).collect();
        let mut t = 0;
        let mut ties = 0;
        for slice in [5_000u64, 5_000, 1_234, 10_000, 5_000] {
            let mut got = Vec::new();
            enc.stimuli(t, t + slice, &mut got);
            let want = stable_sorted(&specs, t, t + slice, &mut trains);
            assert_eq!(got, want);
            ties += got
                .windows(2)
                .filter(|w| {
                    w[0].0 == w[1].0
                        && w[0].1 / snn_rolls::NEURONS as u32 != w[1].1 / snn_rolls::NEURONS as u32
                })
                .count();
            t += slice;
        }
        assert!(
            ties > 10,
            "the case has equal times across commands ({ties})"
        );
    }
}
