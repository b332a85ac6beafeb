//! The compile corpus (`tests/corpus/compile/*.snn`, one or two constructs per file) through the
//! whole pipeline on the ROLLS target with the `measured-a` profile: for every file, insta
//! snapshots of the IR dump, the quantisation dump and the image text form (its placement is
//! snapshot in `snn snapshot`'s format, `tests/corpus/compile/snapshots/`, checked by
//! `tests/cli_snapshot.rs`),
//! plus the check that compiling twice gives the same `.rolls` bytes and a snapshot of their
//! blake3 hashes (so an unintended change of the binary output shows in review).
//!
//! The stage snapshots are one `#[test]` per file, named after it; `list_is_the_folder` fails
//! when `tests/corpus/compile/` and the list differ.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use snn_compiler::{Compiled, MismatchProfile, PlaceConfig, PlaceStrategy, compile, dump};
use snn_rolls::ChipImage;
use snn_rolls::Rolls;
use snn_rolls::{EmitMeta, emit};
use snn_rolls::{binary, text};

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The corpus files, sorted by name (the test order and the hash list are stable).
fn corpus() -> Vec<PathBuf> {
    let dir = PathBuf::from(format!("{ROOT}/tests/corpus/compile"));
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "snn"))
        .collect();
    files.sort();
    files
}

fn stem(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

fn profile() -> MismatchProfile {
    let path = PathBuf::from(format!("{ROOT}/tests/fixtures/profiles/measured-a.toml"));
    MismatchProfile::from_toml_for(&read(&path), &Rolls::new())
        .unwrap_or_else(|e| panic!("profile: {e:?}"))
}

/// Parse, compile (mismatch-aware placement, seed 1) and emit one corpus file.
fn build(path: &Path, profile: &MismatchProfile) -> (Compiled, ChipImage) {
    let name = stem(path);
    let src = read(path);
    let file = snn_lang::parse(&src).unwrap_or_else(|e| panic!("{name}: parse: {e:?}"));
    let target = Rolls::new();
    let cfg = PlaceConfig {
        seed: 1,
        strategy: PlaceStrategy::Mismatch,
    };
    let c =
        compile(&file, &target, profile, &cfg).unwrap_or_else(|e| panic!("{name}: compile: {e:?}"));
    let meta = EmitMeta {
        source: src,
        profile_chip_id: profile.chip.clone(),
    };
    let img = emit(&c.network, &c.info, &c.placement, &c.quantized, &meta)
        .unwrap_or_else(|e| panic!("{name}: emit: {e:?}"));
    (c, img)
}

/// The IR, quantisation and image snapshots of one corpus file.
fn stage_snapshots(name: &str) {
    let profile = profile();
    let path = PathBuf::from(format!("{ROOT}/tests/corpus/compile/{name}.snn"));
    let (c, img) = build(&path, &profile);
    insta::assert_snapshot!(format!("{name}_ir"), dump::network(&c.network));
    insta::assert_snapshot!(
        format!("{name}_quant"),
        dump::quantized(&c.network, &c.quantized)
    );
    insta::assert_snapshot!(format!("{name}_image"), text::to_text(&img));
}

/// One `#[test]` per corpus file (at the crate's top level: insta names the snapshots after
/// the module), and a test that the list is the folder.
macro_rules! corpus_tests {
    ($($name:ident),* $(,)?) => {
        $(
            #[test]
            fn $name() {
                stage_snapshots(stringify!($name));
            }
        )*

        #[test]
        fn list_is_the_folder() {
            let files: Vec<String> = corpus().iter().map(|p| stem(p)).collect();
            assert_eq!(
                files,
                [$(stringify!($name)),*],
                "tests/corpus/compile: add or remove the file's name in the list"
            );
        }
    };
}

corpus_tests!(
    command_row,
    interface,
    motor_offset,
    params,
    pins,
    plastic_gates,
    real_weights,
    relation_difference,
    relation_sum,
    tonic_row,
    wta,
    wta_lateral,
);

#[test]
fn corpus_compiles_to_the_same_bytes_twice() {
    let profile = profile();
    let mut hashes = String::new();
    for path in corpus() {
        let name = stem(&path);
        let once = binary::encode(&build(&path, &profile).1)
            .unwrap_or_else(|e| panic!("{name}: encode: {e:?}"));
        let twice = binary::encode(&build(&path, &profile).1)
            .unwrap_or_else(|e| panic!("{name}: encode: {e:?}"));
        assert_eq!(once, twice, "{name}: same inputs, same bytes");
        let back = binary::decode(&once).map(|i| binary::encode(&i));
        assert_eq!(
            back,
            Ok(Ok(once.clone())),
            "{name}: bytes -> image -> bytes"
        );
        let _ = writeln!(hashes, "{name} {}", blake3::hash(&once).to_hex());
    }
    // If a hash changes, the `.rolls` output of that file changed: check that it is intended
    // (the stage snapshots show what changed) and update this snapshot in the same commit.
    insta::assert_snapshot!("corpus_rolls_blake3", hashes);
}
