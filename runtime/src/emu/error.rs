//! The emulator API's errors.

use snn_rolls::AerWordError;
use snn_rolls::circuit::CircuitError;

/// Errors of the emulator API (all are caller input errors).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum EmuError {
    /// A stimulus address outside `[0, 133120)`.
    #[error("stimulus address {0} is outside [0, 133120)")]
    BadAddress(u32),
    /// A stimulus earlier than the chip's clock.
    #[error("stimulus at {t_us} µs is before the chip's time {now_us} µs")]
    InThePast {
        /// Stimulus time.
        t_us: u64,
        /// Chip time.
        now_us: u64,
    },
    /// A bias id above 66.
    #[error("bias id {0} is not in 0..=66")]
    BadBiasId(u8),
    /// A bias current that cannot be read.
    #[error(transparent)]
    Circuit(#[from] CircuitError),
    /// A raw word that does not decode.
    #[error("AER word {word:#x}: {error}")]
    Decode {
        /// The raw word.
        word: u32,
        /// Why it does not decode.
        error: AerWordError,
    },
}
