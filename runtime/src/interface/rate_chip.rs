//! A linear rate-coded stand-in for a chip (feature `test-support`).

use super::{ChipError, SpikingChip};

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
