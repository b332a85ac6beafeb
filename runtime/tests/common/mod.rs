//! Shared by the runtime's tests: sources (the controller and others) compiled for the ideal
//! chip or for one emulated chip.

use snn_compiler::{MismatchProfile, PlaceConfig, PlaceStrategy};
use snn_rolls::ChipImage;
use snn_rolls::Rolls;
use snn_rolls::{EmitMeta, emit};
use snn_runtime::emu::ChipConfig;
use snn_runtime::profile::{ProfileProtocol, profile_chip_under};

/// A file of the repository, by its path from the workspace root.
pub fn read(rel: &str) -> String {
    let path = format!("{}/../{rel}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// Compiles the controller for chip `seed` with the placement from that chip's profile (the
/// paper's protocol under the controller's own biases), as `snn run --chip` does.
#[allow(dead_code)] // the resolution tests compile other sources only
pub fn compile_for(seed: u64, strategy: PlaceStrategy) -> ChipImage {
    compile_source_for(&read("examples/controller.snn"), seed, strategy)
}

/// [`compile_for`] for the source text `src` (e.g. the controller at another resolution).
pub fn compile_source_for(src: &str, seed: u64, strategy: PlaceStrategy) -> ChipImage {
    // Biases do not depend on placement: the image placed without a profile has the program's.
    let ideal = MismatchProfile::ideal("ideal", 256, 100.0);
    let unplaced = compile_with(src, &ideal, PlaceStrategy::Naive);
    let prof = profile_chip_under(
        seed,
        ChipConfig::default(),
        &ProfileProtocol::default(),
        &unplaced,
    )
    .expect("default protocol and a valid image")
    .to_mismatch_profile();
    compile_with(src, &prof, strategy)
}

/// Compiles the source `src` for the ideal chip (every neuron alike), as `snn compile` does
/// without `--profile`.
#[allow(dead_code)] // not every test binary compiles on the ideal chip
pub fn ideal_image(src: &str) -> ChipImage {
    let ideal = MismatchProfile::ideal("ideal", 256, 100.0);
    compile_with(src, &ideal, PlaceStrategy::Mismatch)
}

/// Compiles the source `src` with the profile `prof`.
pub fn compile_with(src: &str, prof: &MismatchProfile, strategy: PlaceStrategy) -> ChipImage {
    let file = snn_lang::parse(src).unwrap_or_else(|e| panic!("parse: {e:?}"));
    let cfg = PlaceConfig { seed: 0, strategy };
    let c = snn_compiler::compile(&file, &Rolls::new(), prof, &cfg)
        .unwrap_or_else(|e| panic!("compile: {e:?}"));
    let meta = EmitMeta {
        source: src.to_string(),
        profile_chip_id: prof.chip.clone(),
    };
    emit(&c.network, &c.info, &c.placement, &c.quantized, &meta)
        .unwrap_or_else(|e| panic!("emit: {e:?}"))
}
