//! The whole pipeline from a parsed file to placed, quantised neurons, driven top to bottom
//! (Cranelift `context.rs` style): lower -> validate -> place -> quantise -> rates. Each stage's errors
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
    /// The rate checks' warnings (predicted silent or saturated drives), empty if the target
    /// has no rate model.
    pub warnings: Vec<Diagnostic>,
}

/// Compiles `file` for `target` using the chip's measured `profile`.
pub fn compile(
    file: &File,
    target: &dyn Target,
    profile: &MismatchProfile,
    cfg: &PlaceConfig,
) -> Result<Compiled, Vec<Diagnostic>> {
    let mut network = crate::lower::lower(file)?;
    let mut info = validate(&network, target)?;
    let placement = place(&network, &info, target, profile, cfg)?;
    let quantized = quantise(&network, &info, target)?;
    // Placement does not read input rates or rows, so the rate stage may set them last.
    let warnings = match target.rate_model(&network, &quantized) {
        Some(model) => crate::rates::apply(
            &mut network,
            &mut info,
            &quantized,
            &*model,
            target.spec().virtual_exc_rows,
        )?,
        None => Vec::new(),
    };
    Ok(Compiled {
        network,
        info,
        placement,
        quantized,
        warnings,
    })
}
