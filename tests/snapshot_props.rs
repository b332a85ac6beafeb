//! The placement snapshot depends on a program's meaning only: comments, blank lines,
//! indentation and `snn fmt`'s canonical layout leave it byte-equal (docs/snapshots.md).

use std::path::Path;

use proptest::prelude::*;
use snn_compiler::{MismatchProfile, PlaceStrategy};
use snn_rolls::snapshot::{ProfileOrigin, compile_snapshot, profile_from_toml};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The shipped programs that compile, and the compile corpus.
fn sources() -> Vec<String> {
    let mut out = Vec::new();
    for dir in ["examples", "examples/tutorial", "tests/corpus/compile"] {
        let mut names: Vec<_> = std::fs::read_dir(Path::new(ROOT).join(dir))
            .expect("folder")
            .map(|e| e.expect("entry").path())
            .filter(|p| p.extension().is_some_and(|x| x == "snn"))
            .filter(|p| !p.ends_with("01_mistakes.snn"))
            .collect();
        names.sort();
        out.extend(
            names
                .iter()
                .map(|p| std::fs::read_to_string(p).expect("source")),
        );
    }
    out
}

fn profile() -> (MismatchProfile, ProfileOrigin) {
    let text = std::fs::read_to_string(Path::new(ROOT).join("examples/profiles/chip1.toml"))
        .expect("profile");
    profile_from_toml("chip1.toml", &text).expect("valid profile")
}

/// One edit that changes no meaning: a line comment after a line, a blank line before it, or
/// spaces in front of it.
#[derive(Clone, Debug)]
enum Edit {
    Comment(usize, String),
    Blank(usize),
    Indent(usize, usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), "[a-z0-9 ;{}>-]{0,20}").prop_map(|(l, t)| Edit::Comment(l, t)),
        any::<usize>().prop_map(Edit::Blank),
        (any::<usize>(), 1usize..9).prop_map(|(l, n)| Edit::Indent(l, n)),
    ]
}

fn apply(src: &str, edits: &[Edit]) -> String {
    let mut lines: Vec<String> = src.lines().map(str::to_owned).collect();
    for e in edits {
        let n = lines.len().max(1);
        match e {
            Edit::Comment(l, t) => {
                if let Some(line) = lines.get_mut(l % n) {
                    line.push_str(&format!(" // {t}"));
                }
            }
            Edit::Blank(l) => lines.insert(l % n, String::new()),
            Edit::Indent(l, k) => {
                if let Some(line) = lines.get_mut(l % n) {
                    *line = format!("{}{line}", " ".repeat(*k));
                }
            }
        }
    }
    lines.join("\n") + "\n"
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn comments_and_layout_leave_the_snapshot_equal(
        pick in any::<usize>(),
        edits in prop::collection::vec(edit(), 1..12),
        seed in 0u64..4,
    ) {
        let all = sources();
        let src = &all[pick % all.len()];
        let (p, origin) = profile();
        let snap = |s: &str| compile_snapshot(s, &p, &origin, PlaceStrategy::Mismatch, seed)
            .unwrap_or_else(|e| panic!("{e:?}\n{s}"));
        let base = snap(src);
        let edited = apply(src, &edits);
        prop_assert_eq!(&base, &snap(&edited));
        let formatted = snn_lang::format_source(&edited).expect("formats");
        prop_assert_eq!(&base, &snap(&formatted));
    }
}

#[test]
fn a_weight_changes_the_snapshot() {
    // The property above could not fail if the snapshot ignored the source altogether.
    let (p, origin) = profile();
    let src = std::fs::read_to_string(Path::new(ROOT).join("examples/reflex.snn")).unwrap();
    let snap = |s: &str| compile_snapshot(s, &p, &origin, PlaceStrategy::Mismatch, 0).unwrap();
    assert_ne!(snap(&src), snap(&src.replace("+3;", "+2;")));
}

#[test]
fn the_library_gives_the_text_the_cli_commits() {
    // examples/snn.toml: chip 1's profile, seed 0, mismatch-aware placement.
    let (p, origin) = profile();
    for name in ["reflex", "adder", "controller"] {
        let src = std::fs::read_to_string(Path::new(ROOT).join(format!("examples/{name}.snn")))
            .expect("source");
        let committed = std::fs::read_to_string(
            Path::new(ROOT).join(format!("examples/snapshots/{name}.snap")),
        )
        .expect("committed snapshot");
        let text = compile_snapshot(&src, &p, &origin, PlaceStrategy::Mismatch, 0).expect(name);
        assert_eq!(text, committed, "{name}");
    }
}
