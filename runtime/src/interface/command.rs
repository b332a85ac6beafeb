//! Command encoding: each command's active value stimulated as a regular train.

use serde::{Deserialize, Serialize};
use snn_rolls::limits;

use super::error::{check_addresses, check_rate};
use super::train::RegularTrain;
use super::{InterfaceError, StimulusTrains};

/// A command bound to the chip: value `v` stimulates `values[v]`; a switch has one value. The
/// image declares the command ([`snn_rolls::CommandSpec`]: name, select or switch) and
/// its routes separately; [`crate::ImageDescription`] joins them into this, and
/// adds the image's tonic routes as commands on from t = 0.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CommandBinding {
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

impl CommandBinding {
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
    specs: Vec<CommandBinding>,
    active: Vec<Option<usize>>,
    trains: Vec<RegularTrain>,
    /// Scratch for [`Self::stimuli`]: (spike time, command) of the slice's train spikes.
    spikes: Vec<(u64, usize)>,
    /// Scratch for [`Self::trains`]: one command's spike times.
    times: Vec<u64>,
}

impl CommandEncoder {
    /// An encoder with every command at its initial value.
    pub fn new(specs: Vec<CommandBinding>) -> Result<CommandEncoder, InterfaceError> {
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
    pub fn specs(&self) -> &[CommandBinding] {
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
