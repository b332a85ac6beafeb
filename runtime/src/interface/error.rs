//! The interface's errors, and the checks the sensor and command descriptions share.

use super::STIMULUS_ADDRESSES;

/// A chip that could not run a step.
#[derive(Debug, thiserror::Error)]
pub enum ChipError {
    /// The emulated chip rejected a stimulus (an address outside the stimulus space, a time
    /// before its clock).
    #[error("chip: {0}")]
    Emu(#[from] crate::emu::EmuError),
    /// The connection to a chip outside the process (hardware, a remote emulator) failed.
    #[error("chip: {0}")]
    Link(#[from] std::io::Error),
}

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

pub(super) fn check_addresses(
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

pub(super) fn check_rate(what: &'static str, name: &str, rate: f64) -> Result<(), InterfaceError> {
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
