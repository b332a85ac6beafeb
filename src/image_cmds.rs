//! `snn compile`, `snn inspect` and `snn diff`: from a `.snn` file to a chip image, and reading
//! images back for people.

use std::path::Path;

use clap::ValueEnum;
use snn_compiler::{PlaceStrategy, dump};

use crate::pipeline::{self, Failure};

/// Placement strategies offered on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Placement {
    /// Similar neurons for one population, from the measured profile.
    Mismatch,
    /// The first free neurons in order (baseline for comparison).
    Naive,
}

impl From<Placement> for PlaceStrategy {
    fn from(p: Placement) -> Self {
        match p {
            Placement::Mismatch => PlaceStrategy::Mismatch,
            Placement::Naive => PlaceStrategy::Naive,
        }
    }
}

/// What `snn compile --emit` prints or writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Emit {
    /// The binary `.rolls` image (the default; needs `-o`).
    Image,
    /// The lowered network IR (text, stdout).
    Ir,
    /// The validation facts: numbering, virtual rows, fan-in (text, stdout).
    Info,
    /// The placement table with per-population rate statistics (text, stdout).
    Placement,
    /// The quantisation report (text, stdout).
    Quant,
    /// The chip image in its readable text form (stdout, or `-o`).
    Text,
    /// The AER programming word stream (binary, needs `-o`; `--listing` prints it as text).
    Aer,
    /// The population graph in Graphviz `dot` syntax (text, stdout, or `-o`).
    Dot,
}

/// Options of `snn compile`.
pub struct CompileArgs<'a> {
    /// The `.snn` source.
    pub file: &'a Path,
    /// Measured mismatch profile of the target chip.
    pub profile: Option<&'a Path>,
    /// Placement strategy.
    pub placement: Placement,
    /// Placement seed.
    pub seed: u64,
    /// Output file.
    pub out: Option<&'a Path>,
    /// What to produce.
    pub emit: Emit,
    /// With [`Emit::Aer`]: the readable listing instead of the binary words.
    pub listing: bool,
}

/// Runs `snn compile`; returns the exit code.
pub fn compile(a: &CompileArgs<'_>) -> i32 {
    pipeline::exit_code(compile_inner(a))
}

/// A note when the profile at `path` was measured under other biases than the program's: the
/// placement then predicts the neurons at another operating point (`docs/placement.md`,
/// "Profiling under the program's biases"). Empty when they match, for a naive placement
/// (which ignores the profile), for a synthetic profile (no biases recorded), or when the
/// image's bias hash cannot be computed.
fn operating_point_note(path: &Path, file: &Path, built: &pipeline::Built) -> String {
    // Synthetic profiles record the hash of the empty bias set: no operating point to compare.
    let synthetic = snn_compiler::Protocol::default_test().bias_hash;
    let unknown = built.profile.protocol.bias_hash == synthetic;
    if built.compiled.placement.strategy != PlaceStrategy::Mismatch || unknown {
        return String::new();
    }
    // `snn profile` names chip N `rolls-000N`; another chip id keeps the placeholder.
    let chip = built
        .profile
        .chip
        .strip_prefix("rolls-")
        .and_then(|n| n.parse::<u64>().ok())
        .map_or("N".to_string(), |n| n.to_string());
    match snn_rolls::program::bias_hash(&built.image) {
        Ok(h) if h != built.profile.protocol.bias_hash => format!(
            "note: {} was measured under other biases than {}'s, so mismatch-aware placement \
             predicts its neurons at another operating point; measure the chip with \
             `snn profile --chip {chip} --biases {}`\n",
            path.display(),
            file.display(),
            file.display()
        ),
        _ => String::new(),
    }
}

fn compile_inner(a: &CompileArgs<'_>) -> Result<(), Failure> {
    if a.listing && a.emit != Emit::Aer {
        return Err(Failure::usage("`--listing` applies to `--emit aer` only"));
    }
    let binary = a.emit == Emit::Image || (a.emit == Emit::Aer && !a.listing);
    if binary && a.out.is_none() {
        return Err(Failure::usage(
            "`-o FILE` is required to write a binary output",
        ));
    }
    // Before anything is read or built: `-o` onto the source or the profile would replace it.
    if let Some(out) = a.out {
        let inputs: Vec<&Path> = std::iter::once(a.file).chain(a.profile).collect();
        crate::fsio::refuse_input_as_output(out, &inputs)
            .map_err(|e| Failure::msg(e.to_string()))?;
    }
    let src = pipeline::read_source(a.file)?;
    let profile = pipeline::load_profile(a.profile)?;
    let built = pipeline::build(a.file, &src, profile, a.placement.into(), a.seed)?;
    eprint!("{}", built.warnings);
    if let Some(path) = a.profile {
        eprint!("{}", operating_point_note(path, a.file, &built));
    }
    let c = &built.compiled;
    let text = match a.emit {
        Emit::Ir => Some(dump::network(&c.network)),
        Emit::Info => Some(dump::info(&c.network, &c.info)),
        Emit::Placement => Some(dump::placement(&c.network, &c.placement, &built.profile)),
        Emit::Quant => Some(dump::quantized(&c.network, &c.quantized)),
        Emit::Text => Some(snn_rolls::text::to_text(&built.image)),
        Emit::Aer if a.listing => Some(snn_rolls::program::listing(
            &snn_rolls::program::encode(&built.image)
                .map_err(|e| Failure::msg(format!("cannot encode AER words: {e}")))?,
        )),
        Emit::Dot => Some(snn_compiler::NetGraph::new(&c.network).to_dot(&c.network)),
        Emit::Image | Emit::Aer => None,
    };
    if let Some(text) = text {
        return match a.out {
            Some(out) => write(out, text.as_bytes()),
            None => {
                out!("{text}");
                Ok(())
            }
        };
    }
    let out = a
        .out
        .ok_or_else(|| Failure::usage("`-o FILE` is required to write a binary output"))?;
    let bytes = match a.emit {
        Emit::Aer => {
            let words = snn_rolls::program::encode_raw(&built.image)
                .map_err(|e| Failure::msg(format!("cannot encode AER words: {e}")))?;
            snn_rolls::program::to_bytes(&words)
        }
        _ => snn_rolls::binary::encode(&built.image)
            .map_err(|e| Failure::msg(format!("cannot encode image: {e}")))?,
    };
    write(out, &bytes)?;
    eprintln!(
        "{}: {} neurons, {} bytes, blake3 {}",
        out.display(),
        built.image.neurons.iter().filter(|n| n.used).count(),
        bytes.len(),
        snn_rolls::binary::digest(&bytes)
    );
    Ok(())
}

fn write(path: &Path, data: &[u8]) -> Result<(), Failure> {
    crate::fsio::write_atomic(path, data).map_err(|e| Failure::msg(e.to_string()))
}

/// Runs `snn inspect IMAGE [--json]`.
pub fn inspect(path: &Path, json: bool) -> i32 {
    match pipeline::read_image(path) {
        Ok(img) => {
            if json {
                return pipeline::print_json(&snn_rolls::inspect::to_json(&img));
            }
            out!("{}", snn_rolls::inspect::summary(&img));
            0
        }
        Err(f) => f.exit(),
    }
}

/// Runs `snn diff A B`: 0 if the images are equal, 1 if they differ or cannot be read.
pub fn diff(a: &Path, b: &Path) -> i32 {
    let (ia, ib) = match (pipeline::read_image(a), pipeline::read_image(b)) {
        (Ok(x), Ok(y)) => (x, y),
        (Err(f), _) | (_, Err(f)) => {
            eprint!("{}", f.report);
            return f.code;
        }
    };
    let changes = snn_rolls::inspect::diff(&ia, &ib);
    if changes.is_empty() {
        outln!("images are identical");
        0
    } else {
        for c in &changes {
            outln!("{c}");
        }
        1
    }
}
