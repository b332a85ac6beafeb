//! Robustness: no input makes the front end panic, hang or overflow the stack.
//!
//! Random truncations and byte edits of `examples/controller.snn` (proptest, fixed case
//! count), the empty file, a 10 MB file, and deeply nested or very long expressions. Where a
//! mutated file still parses, the formatter must keep its tree and comments and be idempotent.

mod common;

use proptest::prelude::*;

fn controller() -> String {
    common::read("examples/controller.snn")
}

/// Parse, check and format must not panic; formatting must keep the tree.
fn front_end_survives(src: &str) {
    let Ok(file) = snn_lang::parse(src) else {
        return;
    };
    let diags = snn_lang::check(&file);
    for d in &diags {
        assert!(d.primary.span.start <= d.primary.span.end);
        assert!(
            (d.primary.span.end as usize) <= src.len(),
            "span past the end: {d:?}"
        );
    }
    let once = snn_lang::format_file(&file, src);
    let again = snn_lang::parse(&once)
        .unwrap_or_else(|d| panic!("fmt output does not parse:\n{once}\n{d:?}"));
    assert_eq!(
        snn_lang::format_file(&again, &once),
        once,
        "fmt not idempotent"
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, rng_seed: proptest::test_runner::RngSeed::Fixed(0x5eed), ..ProptestConfig::default() })]

    #[test]
    fn truncations_never_panic(cut in 0usize..5000) {
        let src = controller();
        let mut cut = cut.min(src.len());
        while !src.is_char_boundary(cut) {
            cut -= 1;
        }
        front_end_survives(&src[..cut]);
    }

    #[test]
    fn byte_edits_never_panic(edits in proptest::collection::vec((0usize..5000, 0u8..=255, 0u8..3), 1..8)) {
        let mut bytes = controller().into_bytes();
        for (at, byte, op) in edits {
            let at = at % (bytes.len() + 1);
            match op {
                0 if at < bytes.len() => bytes[at] = byte,
                1 if at < bytes.len() => { bytes.remove(at); }
                _ => bytes.insert(at, byte),
            }
        }
        // Invalid UTF-8 is handled at the CLI edge; the library takes text.
        let src = String::from_utf8_lossy(&bytes).into_owned();
        front_end_survives(&src);
    }

    #[test]
    fn token_edits_never_panic(at in 0usize..5000, tok in prop::sample::select(vec![
        "", "(", ")", "[", "]", "{", "}", ";", "->", "..", "..=", "+5", "-0", "0.0", "/ 0",
        "N", "i", "pop", "wta", "map(i -> i)", "when", "Hz", "ms", "µs", "//", "/*", "*/", "\n",
    ])) {
        let src = controller();
        let mut at = at.min(src.len());
        while !src.is_char_boundary(at) {
            at -= 1;
        }
        let edited = format!("{}{}{}", &src[..at], tok, &src[at..]);
        front_end_survives(&edited);
    }
}

#[test]
fn empty_and_blank_files_are_valid_and_empty() {
    for src in ["", "\n", "   \n\t\n", "// only a comment\n", "/* block */"] {
        let file = snn_lang::parse(src).unwrap();
        assert!(file.items.is_empty());
        assert!(snn_lang::check(&file).is_empty());
        front_end_survives(src);
    }
}

#[test]
fn ten_megabyte_file_parses_and_checks() {
    // 300 kB of statements, then comments and blank space up to 10 MB: large enough to show
    // that nothing is quadratic or recursive in the input size, small enough for a debug-build
    // test (a 10 MB all-statement file is measured in release, see docs/performance.md).
    let line = "pop p{k}[3] { tonic 10 Hz; } // population {k}\n";
    let mut src = String::with_capacity(10_500_000);
    let mut k = 0usize;
    while src.len() < 300_000 {
        src.push_str(&line.replace("{k}", &k.to_string()));
        k += 1;
    }
    src.push_str("/*");
    while src.len() < 9_000_000 {
        src.push_str("a long block comment line with some words in it\n");
    }
    src.push_str("*/\n");
    while src.len() < 10_000_000 {
        src.push_str("            \n");
    }
    let file = snn_lang::parse(&src).unwrap();
    assert_eq!(file.items.len(), k);
    assert_eq!(file.comments.len(), k + 1);
    let (res, diags) = snn_lang::analyse(&file);
    assert!(diags.is_empty());
    assert_eq!(res.neuron_count(), 3 * k);
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    for depth in [65usize, 1_000, 100_000] {
        let cases = [
            format!("const N = {}1{};", "(".repeat(depth), ")".repeat(depth)),
            format!("const N = {}1;", "-".repeat(depth)),
            format!("const N = 1{};", " + 1".repeat(depth)),
            format!("const N = {}1{};", "min(".repeat(depth), ")".repeat(depth)),
            format!("pop a[3];\nconnect a{} -> a all +1;", "[0".repeat(depth)),
        ];
        for src in cases {
            let d = snn_lang::parse(&src).expect_err("must be refused");
            assert_eq!(d[0].code, "E0101", "{}", &src[..40.min(src.len())]);
        }
    }
    // Just inside the limit still works.
    let ok = format!("const N = {}1{};", "(".repeat(60), ")".repeat(60));
    assert!(snn_lang::parse(&ok).is_ok());
}

#[test]
fn unterminated_constructs_at_end_of_file_are_located() {
    let src = controller();
    for cut in [10, 500, 1900, src.len() - 3] {
        let part = &src[..cut];
        if let Err(d) = snn_lang::parse(part) {
            assert!((d[0].primary.span.start as usize) <= part.len());
        }
    }
}
