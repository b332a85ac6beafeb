//! The interface layer between the robot and the chip, driven by data (the image's routes/taps).
//!
//! Glatz et al., "Interfaces computed in software": the gyro, sampled at 200 Hz, is binned into one
//! of 5 ranges and the bin's feedback neuron is stimulated at 800 Hz; the goal is set by stimulating
//! inhibitory synapses of one goal neuron; the motor command is proportional to the spike count of
//! the rate-coded motor population in 100 ms windows. Nothing here knows those numbers: they come
//! from [`SensorBinding`], [`CommandBinding`] and [`MotorSpec`].
//!
//! Stimuli are AER stimulus events `(t_us, address)` with `address = row·256 + neuron`
//! (`rolls-chip.md` §2.1; rows 512–515 are virtual excitatory, 516–519 virtual inhibitory
//! synapses). Chip output is `(t_us, neuron)`. The chip is anything implementing [`SpikingChip`].
//!
//! **Bins.** With `w = (hi − lo)/bins`, bin `b` covers `[lo + b·w, lo + (b+1)·w)`; the last bin is
//! closed at `hi`, and readings outside `[lo, hi]` are clamped into the first or last bin.
//! **Trains** are regular at the spec's rate and phase-continuous: switching the target (a new bin)
//! does not restart the train; a train that was silent restarts at the time it is switched on.

mod chip;
mod command;
mod error;
mod motor;
#[cfg(any(test, feature = "test-support"))]
mod rate_chip;
mod sensor;
#[cfg(test)]
mod tests;
mod train;

pub use chip::{STIMULUS_ADDRESSES, SpikingChip, StimulusTrain, StimulusTrains, stimulus_address};
pub use command::{CommandBinding, CommandEncoder};
pub use error::{ChipError, InterfaceError};
pub use motor::{MotorDecoder, MotorSpec, MotorUpdate};
#[cfg(any(test, feature = "test-support"))]
pub use rate_chip::RateChip;
pub use sensor::{SensorBinding, SensorEncoder};
