//! The emulated chip behind the closed loop's [`SpikingChip`] trait.

use crate::interface::{ChipError, SpikingChip, StimulusTrains};

use super::Chip;

impl Chip {
    /// Runs to `until_us` and appends the output spikes as `(t_us, neuron)` to `out` (the
    /// loop's form).
    fn run_to(&mut self, until_us: u64, out: &mut Vec<(u64, u8)>) {
        let mut ev = std::mem::take(&mut self.out_events);
        ev.clear();
        self.run_until(until_us, &mut ev);
        out.extend(ev.iter().map(|e| (e.t_us, e.neuron)));
        self.out_events = ev;
    }
}

impl SpikingChip for Chip {
    /// Queues `stimuli` (time µs, address) and runs to `until_us`; a stimulus the chip rejects
    /// (bad address, in the past) ends the run with its message.
    fn advance(
        &mut self,
        until_us: u64,
        stimuli: &[(u64, u32)],
        out: &mut Vec<(u64, u8)>,
    ) -> Result<(), ChipError> {
        self.push_events(stimuli)?;
        self.run_to(until_us, out);
        Ok(())
    }

    /// [`Self::advance`] with the stimuli as trains ([`Chip::push_trains`]).
    fn advance_trains(
        &mut self,
        until_us: u64,
        stimuli: &StimulusTrains,
        out: &mut Vec<(u64, u8)>,
    ) -> Result<(), ChipError> {
        self.push_trains(stimuli)?;
        self.run_to(until_us, out);
        Ok(())
    }

    fn set_learning(&mut self, enabled: bool) {
        Chip::set_learning(self, enabled);
    }
}
