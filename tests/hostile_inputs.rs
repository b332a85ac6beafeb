//! Property test: random bytes and random mutations of the shipped text inputs (`.snn`
//! sources, experiment TOMLs, profile TOMLs) go through the same steps as on the command line
//! (UTF-8 decoding, the parser and checker of their kind, the diagnostic renderer) without a
//! panic, and every rendered line stays short. Mutations: insertions, deletions, long runs of
//! one character (past column 65 535), deep nesting.

use std::path::Path;

use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use snn_lang::{Diagnostic, Span};

/// The kinds of text input, with their shipped instances.
#[derive(Clone, Copy, Debug)]
enum Kind {
    Source,
    Experiment,
    Profile,
}

fn files(kind: Kind) -> Vec<Vec<u8>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let (dir, ext) = match kind {
        Kind::Source => ("examples", "snn"),
        Kind::Experiment => ("examples/experiments", "toml"),
        Kind::Profile => ("tests/fixtures/profiles", "toml"),
    };
    let mut paths: Vec<_> = std::fs::read_dir(root.join(dir))
        .expect("input folder")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .collect();
    paths.sort();
    assert!(!paths.is_empty(), "no .{ext} in {dir}");
    paths
        .iter()
        .map(|p| std::fs::read(p).expect("read input"))
        .collect()
}

/// Decodes, parses and checks `bytes` as input of `kind`, renders every diagnostic, and
/// asserts that no rendered line is long.
fn survives(kind: Kind, bytes: Vec<u8>) {
    let path = "input";
    let (src, diags) = match snn::render::decode_source(bytes) {
        Err(e) => {
            let (lossy, d) = *e;
            (lossy, vec![d])
        }
        Ok(src) => {
            let diags = diagnostics(kind, &src);
            (src, diags)
        }
    };
    for colour in [false, true] {
        let text = snn::render::render_diagnostics_with(path, &src, &diags, colour);
        let longest = text.lines().map(|l| l.chars().count()).max().unwrap_or(0);
        assert!(longest < 1000, "a line of {longest} characters");
    }
}

fn diagnostics(kind: Kind, src: &str) -> Vec<Diagnostic> {
    match kind {
        Kind::Source => match snn_lang::parse(src) {
            Ok(file) => snn_lang::analyse(&file).1,
            Err(diags) => diags,
        },
        Kind::Experiment => match snn_runtime::Experiment::parse(src) {
            Ok(_) => Vec::new(),
            // As `snn run` turns them into diagnostics.
            Err(errs) => errs
                .0
                .iter()
                .map(|e| {
                    let span = Span::new(e.span.start, e.span.end.max(e.span.start));
                    Diagnostic::error(snn_lang::codes::E4001, e.message.clone(), span, "here")
                })
                .collect(),
        },
        Kind::Profile => {
            snn_compiler::MismatchProfile::from_toml_for(src, &snn_rolls::Rolls::new())
                .err()
                .unwrap_or_default()
        }
    }
}

/// One edit of an input; positions are taken modulo the input's length.
#[derive(Clone, Debug)]
enum Edit {
    Insert(usize, Vec<u8>),
    Delete(usize, usize),
    /// `n` copies of `unit` (a run of one character, or deep nesting).
    Repeat(usize, &'static str, usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    let unit = prop::sample::select(vec![
        " ", "a", "-", "\t", "é", "(", "[", "{", "[[", "{a=", "x.", "-(", "\"", "\n", "/*", "0",
    ]);
    let count = prop_oneof![1usize..64, 64usize..5000, 65_530usize..70_000];
    prop_oneof![
        (any::<usize>(), prop::collection::vec(any::<u8>(), 1..16))
            .prop_map(|(at, b)| Edit::Insert(at, b)),
        (any::<usize>(), 1usize..400).prop_map(|(at, n)| Edit::Delete(at, n)),
        (any::<usize>(), unit, count).prop_map(|(at, u, n)| Edit::Repeat(at, u, n)),
    ]
}

fn apply(mut bytes: Vec<u8>, edits: &[Edit]) -> Vec<u8> {
    for e in edits {
        let at = |k: usize, len: usize| k % (len + 1);
        match e {
            Edit::Insert(k, b) => {
                let k = at(*k, bytes.len());
                bytes.splice(k..k, b.iter().copied());
            }
            Edit::Delete(k, n) => {
                let k = at(*k, bytes.len());
                let end = (k + n).min(bytes.len());
                bytes.drain(k..end);
            }
            Edit::Repeat(k, unit, n) => {
                let k = at(*k, bytes.len());
                let run = unit.repeat(*n).into_bytes();
                bytes.splice(k..k, run);
            }
        }
    }
    bytes
}

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: 64,
        rng_seed: RngSeed::Fixed(0x5eed),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn random_bytes_never_panic(kind in 0usize..3, bytes in prop::collection::vec(any::<u8>(), 0..2000)) {
        survives([Kind::Source, Kind::Experiment, Kind::Profile][kind], bytes);
    }

    #[test]
    fn mutated_sources_never_panic(pick in any::<usize>(), edits in prop::collection::vec(edit(), 1..5)) {
        let inputs = files(Kind::Source);
        let base = inputs[pick % inputs.len()].clone();
        survives(Kind::Source, apply(base, &edits));
    }

    #[test]
    fn mutated_experiments_never_panic(pick in any::<usize>(), edits in prop::collection::vec(edit(), 1..5)) {
        let inputs = files(Kind::Experiment);
        let base = inputs[pick % inputs.len()].clone();
        survives(Kind::Experiment, apply(base, &edits));
    }

    #[test]
    fn mutated_profiles_never_panic(pick in any::<usize>(), edits in prop::collection::vec(edit(), 1..5)) {
        let inputs = files(Kind::Profile);
        let base = inputs[pick % inputs.len()].clone();
        survives(Kind::Profile, apply(base, &edits));
    }
}
