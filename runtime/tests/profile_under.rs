//! Profiling under the program's biases (`profile::profile_chip_under`): only the bias words
//! of the image reach the chip, an image with default biases gives the paper's profile exactly,
//! and under the controller's biases the profile predicts that chip's neurons at that operating
//! point better than the default-bias profile does.

mod common;

use proptest::prelude::*;
use snn_compiler::PlaceStrategy;
use snn_rolls::AerWord;
use snn_rolls::ChipImage;
use snn_rolls::bias;
use snn_rolls::circuit::bias_set_hash;
use snn_rolls::program;
use snn_runtime::emu::{Chip, ChipConfig};
use snn_runtime::profile::{
    ProfileProtocol, correlation, measure, profile_chip, profile_chip_under,
};
use snn_runtime::session;

#[test]
fn an_image_with_default_biases_gives_the_papers_profile() {
    let proto = ProfileProtocol::default();
    let paper = profile_chip(4, ChipConfig::default(), &proto).expect("valid protocol");
    let image = ChipImage::new();
    let under =
        profile_chip_under(4, ChipConfig::default(), &proto, &image).expect("valid protocol");
    assert_eq!(under.rates_hz, paper.rates_hz);
    assert_eq!((&under.hot, &under.dead), (&paper.hot, &paper.dead));
    // The bias words carry codes: the currents the chip receives are the codes' (the default
    // currents rounded to the bias generator), the same as loading the whole empty image.
    let loaded = session::load(&image, 4, ChipConfig::default()).expect("image loads");
    assert_eq!(under.bias_hash, bias_set_hash(loaded.biases()));
}

/// Chip `seed`'s controller image (naive placement), the default protocol, and that chip's
/// profiles under the image's biases and under the paper's default biases.
fn under_and_paper(
    seed: u64,
) -> (
    ChipImage,
    ProfileProtocol,
    snn_runtime::profile::ChipProfile,
    snn_runtime::profile::ChipProfile,
) {
    let image = common::compile_for(seed, PlaceStrategy::Naive);
    let proto = ProfileProtocol::default();
    let under = profile_chip_under(seed, ChipConfig::default(), &proto, &image)
        .expect("valid protocol and image");
    let paper = profile_chip(seed, ChipConfig::default(), &proto).expect("valid protocol");
    (image, proto, under, paper)
}

#[test]
fn the_profile_runs_under_the_images_biases_and_nothing_else() {
    let (image, _, under, paper) = under_and_paper(2);
    let loaded = session::load(&image, 2, ChipConfig::default()).expect("image loads");
    assert_eq!(under.bias_hash, bias_set_hash(loaded.biases()));
    assert_ne!(under.bias_hash, paper.bias_hash);
    // The controller's 8 ms refractory period caps every neuron below 125 Hz; the defaults let
    // the typical neuron fire at about 95 Hz and the fast ones far above it.
    let max = under.rates_hz.iter().cloned().fold(0.0, f64::max);
    assert!(max < 125.0, "max {max} Hz under an 8 ms refractory period");
    assert!(
        under.mean_hz() < paper.mean_hz() - 20.0,
        "{} vs {}",
        under.mean_hz(),
        paper.mean_hz()
    );
    // No synapse, route or tap was programmed: no neuron fires in the quiet period.
    assert!(under.hot.is_empty(), "hot {:?}", under.hot);
}

#[test]
fn under_the_programs_biases_the_profile_predicts_the_chip_at_that_operating_point() {
    let (image, proto, under, paper) = under_and_paper(3);
    // A later measurement of the same chip at the program's operating point (its biases set
    // directly, not through the bias words), with other stimulus phases.
    let biases = *session::load(&image, 3, ChipConfig::default())
        .expect("image loads")
        .biases();
    let mut chip = Chip::new(3, ChipConfig::default());
    chip.set_biases(&biases)
        .expect("the image's biases are valid");
    let later = measure(&mut chip, &proto, 99).expect("valid protocol");
    // What placement does with a profile: take the neurons nearest the median. Those chosen by
    // the profile under the program's biases are alike at that operating point; those chosen
    // by the default-bias profile much less so.
    let spread = |by: &[f64]| {
        let chosen = typical(by, 25);
        let r: Vec<f64> = chosen.iter().map(|&n| later.rates_hz[n]).collect();
        let mean = r.iter().sum::<f64>() / r.len() as f64;
        (r.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / r.len() as f64).sqrt()
    };
    let (s_under, s_paper) = (spread(&under.rates_hz), spread(&paper.rates_hz));
    assert!(
        s_under < 0.5 * s_paper,
        "std of the chosen neurons: under {s_under:.2} Hz, default {s_paper:.2} Hz"
    );
    assert!(correlation(&under.rates_hz, &later.rates_hz) > 0.99);
}

/// The `k` neurons whose rates are nearest the median of `rates`.
fn typical(rates: &[f64], k: usize) -> Vec<usize> {
    let mut sorted = rates.to_vec();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    let mut idx: Vec<usize> = (0..rates.len()).collect();
    idx.sort_by(|&a, &b| {
        (rates[a] - median)
            .abs()
            .total_cmp(&(rates[b] - median).abs())
    });
    idx.truncate(k);
    idx
}

/// The hash of the biases an emulated chip holds after only `image`'s bias words are applied
/// at power-up: what `profile_chip_under` records.
fn emulated_bias_hash(image: &ChipImage) -> String {
    let mut chip = Chip::new(0, ChipConfig::default());
    for w in program::encode(image).expect("valid image") {
        if matches!(w, AerWord::Bias { .. }) {
            chip.apply(w).expect("bias words apply");
        }
    }
    bias_set_hash(chip.biases())
}

#[test]
fn the_images_bias_hash_is_the_one_the_emulated_chip_holds_for_every_example() {
    let root = format!("{}/../examples", env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    let mut dirs = vec![std::path::PathBuf::from(root)];
    while let Some(d) = dirs.pop() {
        for e in std::fs::read_dir(&d).expect("examples/ is readable") {
            let p = e.expect("entry").path();
            if p.is_dir() {
                dirs.push(p);
            } else if p.extension().is_some_and(|x| x == "snn") {
                files.push(p);
            }
        }
    }
    files.sort();
    let ideal = snn_compiler::MismatchProfile::ideal("ideal", 256, 100.0);
    let mut compiled = 0;
    for f in &files {
        let src = std::fs::read_to_string(f).expect("readable example");
        // The tutorial's files of mistakes do not compile: they have no image.
        let Ok(file) = snn_lang::parse(&src) else {
            continue;
        };
        let cfg = snn_compiler::PlaceConfig {
            seed: 0,
            strategy: PlaceStrategy::Mismatch,
        };
        let rolls = snn_rolls::Rolls::new();
        let Ok(c) = snn_compiler::compile(&file, &rolls, &ideal, &cfg) else {
            continue;
        };
        let meta = snn_rolls::EmitMeta {
            source: src.clone(),
            profile_chip_id: ideal.chip.clone(),
        };
        let image = snn_rolls::emit(&c.network, &c.info, &c.placement, &c.quantized, &meta)
            .unwrap_or_else(|e| panic!("{}: emit: {e:?}", f.display()));
        assert_eq!(
            program::bias_hash(&image).as_ref(),
            Ok(&emulated_bias_hash(&image)),
            "{}",
            f.display()
        );
        compiled += 1;
    }
    assert!(
        compiled >= 6,
        "only {compiled} of {} examples compiled",
        files.len()
    );
    let empty = ChipImage::new();
    assert_eq!(program::bias_hash(&empty), Ok(emulated_bias_hash(&empty)));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Any valid code of any bias (the special SSP/SSN included) hashes the same way in the
    /// back end as in the emulated chip.
    #[test]
    fn any_bias_codes_hash_as_the_emulated_chip_holds_them(
        codes in proptest::collection::vec((0u8..bias::COARSE_COUNT, any::<u8>(), any::<bool>()), 67)
    ) {
        let mut image = ChipImage::new();
        for (b, &(coarse, fine, enable)) in image.biases.iter_mut().zip(&codes) {
            if bias::is_special(b.id) {
                b.code.fine = fine % 64;
            } else {
                b.code.coarse = coarse;
                b.code.fine = fine;
            }
            b.code.enable = enable;
        }
        prop_assert_eq!(program::bias_hash(&image), Ok(emulated_bias_hash(&image)));
    }
}
