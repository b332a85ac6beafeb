//! The paper's controller (`examples/controller.snn`) through the whole pipeline: parse, lower,
//! validate, place on the measured profile `measured-a`, quantise, emit; then properties of
//! the image (no snapshot here: the controller is tuned in its own file, and the CLI's corpus
//! tests hold its snapshots).

use snn_compiler::{MismatchProfile, PlaceConfig, PlaceStrategy, lower, place, quantise, validate};
use snn_rolls::ChipImage;
use snn_rolls::Rolls;
use snn_rolls::{EmitMeta, emit};
use snn_rolls::{binary, program, text};

fn read(rel: &str) -> String {
    let path = format!("{}/../../{rel}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn compile(strategy: PlaceStrategy) -> ChipImage {
    let src = read("examples/controller.snn");
    let file = snn_lang::parse(&src).unwrap_or_else(|e| panic!("parse: {e:?}"));
    let net = lower(&file).unwrap_or_else(|e| panic!("lower: {e:?}"));
    let target = Rolls::new();
    let info = validate(&net, &target).unwrap_or_else(|e| panic!("validate: {e:?}"));
    let profile = MismatchProfile::from_toml(&read("tests/fixtures/profiles/measured-a.toml"))
        .unwrap_or_else(|e| panic!("profile: {e:?}"));
    let cfg = PlaceConfig { seed: 1, strategy };
    let placement =
        place(&net, &info, &target, &profile, &cfg).unwrap_or_else(|e| panic!("place: {e:?}"));
    let quantized = quantise(&net, &info, &target).unwrap_or_else(|e| panic!("quantise: {e:?}"));
    let meta = EmitMeta {
        source: src.clone(),
        profile_chip_id: profile.chip.clone(),
    };
    emit(&net, &info, &placement, &quantized, &meta).unwrap_or_else(|e| panic!("emit: {e:?}"))
}

#[test]
fn controller_image_is_complete_deterministic_and_round_trips() {
    let img = compile(PlaceStrategy::Mismatch);
    assert!(
        img.neurons_used() > 50 && img.neurons_used() < 100,
        "{}",
        img.neurons_used()
    );
    assert!(img.stp.count_set() > 0 && img.ltp.count_set() > 0);
    assert!(!img.routes.is_empty() && !img.taps.is_empty());
    assert_eq!(
        img.meta
            .populations
            .iter()
            .map(|p| p.phys.len())
            .sum::<usize>(),
        img.neurons_used()
    );
    let bytes = binary::encode(&img).unwrap_or_default();
    let again = binary::encode(&compile(PlaceStrategy::Mismatch)).unwrap_or_default();
    assert_eq!(bytes, again, "same inputs, same bytes");
    assert_eq!(binary::decode(&bytes).as_ref(), Ok(&img));
    let t = text::to_text(&img);
    assert_eq!(text::from_text(&t).map(|i| text::to_text(&i)), Ok(t));
    assert_eq!(program::replay(&img), Ok(img.clone()));
    let naive = compile(PlaceStrategy::Naive);
    assert_eq!(naive.neurons_used(), img.neurons_used());
    assert_eq!(naive.stp.count_set(), img.stp.count_set());
}
