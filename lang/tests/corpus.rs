//! Corpus tests: every file in `tests/corpus/` against its snapshot.
//!
//! - `syntax/ok/*.snn` must parse and check clean; the AST dump is snapshotted, and
//!   formatting is idempotent and preserves the tree.
//! - `syntax/err/*.snn` must fail to parse; the rendered diagnostic is snapshotted.
//! - `check/*.snn` must parse and produce exactly the codes listed in its `// expect: CODE`
//!   lines (in source order); the rendered diagnostics are snapshotted.
//!
//! Bless with `INSTA_UPDATE=always cargo test -p snn-lang --test corpus`, then review.

mod common;

use common::{corpus, render, without_spans};

fn snapshot(name: &str, text: &str) {
    insta::with_settings!({ snapshot_path => "snapshots", prepend_module_to_snapshot => false }, {
        insta::assert_snapshot!(name.to_string(), text);
    });
}

/// The codes a corpus file expects, from its `// expect: CODE` lines.
fn expected_codes(src: &str) -> Vec<String> {
    src.lines()
        .filter_map(|l| l.trim().strip_prefix("// expect:"))
        .flat_map(|rest| rest.split_whitespace().map(str::to_string))
        .collect()
}

#[test]
fn syntax_ok_files_parse_check_and_round_trip() {
    let files = corpus("tests/corpus/syntax/ok");
    assert!(files.len() >= 10, "corpus too small: {}", files.len());
    for (name, src) in files {
        let file =
            snn_lang::parse(&src).unwrap_or_else(|d| panic!("{name}: {}", render(&name, &src, &d)));
        let diags = snn_lang::check(&file);
        assert!(diags.is_empty(), "{name}:\n{}", render(&name, &src, &diags));
        snapshot(&format!("syntax_ok__{name}"), &file.dump());
        let once = snn_lang::format_file(&file, &src);
        let reparsed =
            snn_lang::parse(&once).unwrap_or_else(|d| panic!("{name} fmt:\n{once}\n{d:?}"));
        assert_eq!(
            without_spans(&reparsed),
            without_spans(&file),
            "{name}: fmt changed the tree"
        );
        assert_eq!(
            snn_lang::format_file(&reparsed, &once),
            once,
            "{name}: fmt not idempotent"
        );
        let comments = |f: &snn_lang::ast::File| {
            f.comments
                .iter()
                .map(|c| c.text.clone())
                .collect::<Vec<_>>()
        };
        assert_eq!(
            comments(&reparsed),
            comments(&file),
            "{name}: fmt lost comments"
        );
    }
}

#[test]
fn syntax_err_files_fail_with_located_errors() {
    let files = corpus("tests/corpus/syntax/err");
    assert!(files.len() >= 10);
    for (name, src) in files {
        let diags = match snn_lang::parse(&src) {
            Ok(_) => panic!("{name}: parsed but should not"),
            Err(d) => d,
        };
        assert_eq!(diags.len(), 1, "{name}");
        assert!(
            (diags[0].primary.span.start as usize) <= src.len(),
            "{name}"
        );
        snapshot(
            &format!("syntax_err__{name}"),
            &render(&format!("{name}.snn"), &src, &diags),
        );
    }
}

#[test]
fn check_files_report_exactly_the_expected_codes() {
    let files = corpus("tests/corpus/check");
    let mut distinct = std::collections::BTreeSet::new();
    for (name, src) in &files {
        let file =
            snn_lang::parse(src).unwrap_or_else(|d| panic!("{name}: {}", render(name, src, &d)));
        let diags = snn_lang::check(&file);
        let got: Vec<String> = diags.iter().map(|d| d.code.to_string()).collect();
        let want = expected_codes(src);
        assert!(!want.is_empty(), "{name}: no `// expect:` line");
        assert_eq!(got, want, "{name}:\n{}", render(name, src, &diags));
        distinct.insert(name.clone());
        snapshot(
            &format!("check__{name}"),
            &render(&format!("{name}.snn"), src, &diags),
        );
    }
    assert!(
        distinct.len() >= 30,
        "need at least 30 distinct error cases"
    );
}

#[test]
fn every_documented_code_is_exercised_and_every_emitted_code_documented() {
    let docs = common::read("docs/language.md");
    let documented: std::collections::BTreeSet<String> = docs
        .lines()
        .filter_map(|l| l.strip_prefix("| E"))
        .filter_map(|rest| rest.split_whitespace().next().map(|n| format!("E{n}")))
        .collect();
    let mut emitted = std::collections::BTreeSet::new();
    for (_, src) in corpus("tests/corpus/check") {
        let file = snn_lang::parse(&src).unwrap();
        emitted.extend(
            snn_lang::check(&file)
                .into_iter()
                .map(|d| d.code.to_string()),
        );
    }
    for (_, src) in corpus("tests/corpus/syntax/err") {
        emitted.extend(
            snn_lang::parse(&src)
                .unwrap_err()
                .into_iter()
                .map(|d| d.code.to_string()),
        );
    }
    // E0001 (invalid UTF-8) is produced by the CLI and tested in tests/cli_check.rs; E0305
    // (min/max without arguments) cannot be written, the grammar requires an argument.
    let untestable = ["E0001", "E0305"];
    for code in &documented {
        assert!(
            emitted.contains(code) || untestable.contains(&code.as_str()),
            "{code} has no corpus case"
        );
    }
    for code in &emitted {
        assert!(
            documented.contains(code),
            "{code} is not in the table of docs/language.md"
        );
    }
}
