//! The source-to-image pipeline shared by `snn compile`, `snn run FILE.snn` and `snn demo`:
//! read and parse the `.snn` file, load the mismatch profile, compile for ROLLS and emit the
//! chip image. Every failure is returned as rendered text naming the file, line and column;
//! warnings (a weight the quantiser had to round far, `W1032`; a drive predicted to leave its
//! neurons silent or saturated, `W1040`/`W1041`) come back rendered the same way
//! beside the result.

use std::path::Path;

use snn_compiler::{Compiled, MismatchProfile, PlaceStrategy};
use snn_lang::Diagnostic;
use snn_rolls::ChipImage;
use snn_rolls::Rolls;

use crate::render::{decode_source, render_diagnostics};

/// A failure, already rendered for a person (diagnostics with their source lines).
#[derive(Debug)]
pub struct Failure {
    /// The rendered report.
    pub report: String,
    /// The process exit code it calls for (docs/cli.md, "Exit codes").
    pub code: i32,
}

impl Failure {
    /// A one-line failure with exit code 1 (the inputs are wrong, or a step failed).
    pub fn msg(message: impl Into<String>) -> Self {
        Failure {
            report: format!("error: {}\n", message.into()),
            code: 1,
        }
    }

    /// A one-line failure of the command line itself, exit code [`crate::cli::EXIT_USAGE`].
    pub fn usage(message: impl Into<String>) -> Self {
        Failure {
            report: format!("error: {}\n", message.into()),
            code: crate::cli::EXIT_USAGE,
        }
    }

    /// Prints the report on standard error and returns the exit code.
    pub fn exit(self) -> i32 {
        eprint!("{}", self.report);
        self.code
    }
}

/// The exit code of a command's result, its failure's report printed.
pub fn exit_code(r: Result<(), Failure>) -> i32 {
    r.map_or_else(Failure::exit, |()| 0)
}

/// Prints `v` as pretty JSON on standard output; returns the exit code.
pub fn print_json(v: &serde_json::Value) -> i32 {
    match serde_json::to_string_pretty(v) {
        Ok(s) => {
            outln!("{s}");
            0
        }
        Err(e) => {
            eprintln!("error: cannot write JSON: {e}");
            1
        }
    }
}

/// Writes `data` to `path` atomically.
pub fn write_file(path: &Path, data: &[u8]) -> Result<(), Failure> {
    crate::fsio::write_atomic(path, data).map_err(|e| Failure::msg(e.to_string()))
}

/// Writes a chip's profile as `profile.toml` and `image` as `dir/image_name` (a `.rolls`).
pub fn write_profile_and_image(
    dir: &Path,
    profile: &MismatchProfile,
    image: &ChipImage,
    image_name: &str,
) -> Result<(), Failure> {
    write_file(&dir.join("profile.toml"), profile.to_toml().as_bytes())?;
    let bytes = snn_rolls::binary::encode(image)
        .map_err(|e| Failure::msg(format!("cannot encode image: {e}")))?;
    write_file(&dir.join(image_name), &bytes)
}

/// Reads a UTF-8 text file (within [`crate::limits::TEXT_LIMIT`]); invalid UTF-8 is a located
/// diagnostic.
pub fn read_source(path: &Path) -> Result<String, Failure> {
    let bytes = crate::limits::read_text(path).map_err(|e| Failure {
        report: format!("error: {e}\n"),
        code: 1,
    })?;
    decode_source(bytes).map_err(|e| {
        let (lossy, d) = *e;
        Failure {
            report: render_diagnostics(&path.display().to_string(), &lossy, &[d]),
            code: 1,
        }
    })
}

/// Loads a mismatch profile for ROLLS, or the ideal chip (every neuron alike) if `path` is
/// `None`.
pub fn load_profile(path: Option<&Path>) -> Result<MismatchProfile, Failure> {
    let Some(path) = path else {
        return Ok(ideal_profile());
    };
    let src = read_source(path)?;
    MismatchProfile::from_toml_for(&src, &Rolls::new()).map_err(|diags| Failure {
        report: render_diagnostics(&path.display().to_string(), &src, &diags),
        code: 1,
    })
}

/// What the pipeline produced.
pub struct Built {
    /// The compiler's outputs (network, facts, placement, quantisation).
    pub compiled: Compiled,
    /// The chip image.
    pub image: ChipImage,
    /// The profile used for placement.
    pub profile: MismatchProfile,
    /// The compiler's warnings (weights rounded more than the quantiser's threshold),
    /// rendered like diagnostics; empty if none. Callers print them on standard error.
    pub warnings: String,
}

/// Compiles the source text `src` (read from `path`) for ROLLS with `profile`.
pub fn build(
    path: &Path,
    src: &str,
    profile: MismatchProfile,
    strategy: PlaceStrategy,
    seed: u64,
) -> Result<Built, Failure> {
    let name = path.display().to_string();
    let (compiled, image, rounded) =
        build_diags(src, &profile, strategy, seed).map_err(|diags| Failure {
            report: render_diagnostics(&name, src, &diags),
            code: 1,
        })?;
    let warnings = if rounded.is_empty() {
        String::new()
    } else {
        render_diagnostics(&name, src, &rounded)
    };
    Ok(Built {
        compiled,
        image,
        profile,
        warnings,
    })
}

/// What `snn check` learns from compiling a file for the default target.
pub struct Checked {
    /// The image's used neurons, auxiliary ones (gate inverters) included.
    pub neurons: usize,
    /// The compiler's warnings (`W1032`).
    pub warnings: Vec<Diagnostic>,
}

/// Runs every check `snn compile` runs without `--profile` (ROLLS, the ideal profile,
/// mismatch-aware placement, seed 0) up to the emitted image, which is validated but not
/// encoded: `Ok` exactly when `snn compile` would write an image.
pub fn check(src: &str) -> Result<Checked, Vec<Diagnostic>> {
    let (_, image, warnings) = build_diags(src, &ideal_profile(), PlaceStrategy::Mismatch, 0)?;
    Ok(Checked {
        neurons: image.neurons.iter().filter(|n| n.used).count(),
        warnings,
    })
}

/// The ideal ROLLS chip (every neuron alike), the profile of `snn compile` without `--profile`.
fn ideal_profile() -> MismatchProfile {
    MismatchProfile::ideal("ideal", snn_rolls::NEURONS as u32, 100.0)
}

/// The pipeline on diagnostics: the compiled network, its image and the rounding warnings,
/// or the errors of the first failing stage.
fn build_diags(
    src: &str,
    profile: &MismatchProfile,
    strategy: PlaceStrategy,
    seed: u64,
) -> Result<(Compiled, ChipImage, Vec<Diagnostic>), Vec<Diagnostic>> {
    let (compiled, image) =
        snn_rolls::compile_image(src, profile, strategy, seed, src.to_string())?;
    let mut rounded = snn_compiler::rounding_warnings(
        &compiled.network,
        &compiled.quantized,
        snn_compiler::ROUNDING_WARN_REL,
    );
    rounded.extend(compiled.warnings.iter().cloned());
    Ok((compiled, image, rounded))
}

/// Reads a `.rolls` image (within [`crate::limits::IMAGE_LIMIT`]), naming the file and byte
/// offset of any defect.
pub fn read_image(path: &Path) -> Result<ChipImage, Failure> {
    let bytes = crate::limits::read_image(path).map_err(|e| Failure {
        report: format!("error: {e}\n"),
        code: 1,
    })?;
    snn_rolls::binary::decode(&bytes)
        .map_err(|e| Failure::msg(format!("{}: not a valid ROLLS image: {e}", path.display())))
}
