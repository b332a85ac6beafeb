//! The whole pipeline from a parsed file to placed, quantised neurons, driven top to bottom
//! (Cranelift `context.rs` style): lower -> validate -> place -> quantise. Each stage's errors
//! stop the pipeline; within a stage every error is reported.

use snn_lang::Diagnostic;
use snn_lang::ast::File;

use crate::ir::{Network, Placement, Quantized};
use crate::place::{PlaceConfig, place};
use crate::profile::MismatchProfile;
use crate::quant::quantise;
use crate::target::Target;
use crate::validate::{NetworkInfo, validate};

/// Everything the back ends need.
#[derive(Clone, Debug, PartialEq)]
pub struct Compiled {
    /// The lowered network.
    pub network: Network,
    /// Validation facts.
    pub info: NetworkInfo,
    /// Logical -> physical neurons.
    pub placement: Placement,
    /// Level per synapse and level currents.
    pub quantized: Quantized,
}

/// Compiles `file` for `target` using the chip's measured `profile`.
pub fn compile(
    file: &File,
    target: &dyn Target,
    profile: &MismatchProfile,
    cfg: &PlaceConfig,
) -> Result<Compiled, Vec<Diagnostic>> {
    let network = crate::lower::lower(file)?;
    let info = validate(&network, target)?;
    let placement = place(&network, &info, target, profile, cfg)?;
    let quantized = quantise(&network, &info, target)?;
    Ok(Compiled {
        network,
        info,
        placement,
        quantized,
    })
}
