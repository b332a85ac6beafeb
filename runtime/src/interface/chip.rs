//! The chip boundary: stimulus addresses, the [`SpikingChip`] trait and [`StimulusTrains`],
//! one slice's stimuli as regular trains.

use super::ChipError;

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
