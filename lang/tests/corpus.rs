//! Corpus tests: every file in `tests/corpus/` against its snapshot, one test per file.
//!
//! - `syntax/ok/*.snn` must parse and check clean; the AST dump is snapshotted, and
//!   formatting is idempotent and preserves the tree.
//! - `syntax/err/*.snn` must fail to parse; the rendered diagnostic is snapshotted.
//! - `check/*.snn` must parse and produce exactly the codes listed in its `// expect: CODE @ LINE`
//!   lines (in source order), each at the line given (the line of its primary label); the
//!   rendered diagnostics are snapshotted.
//!
//! The files are listed below (one `#[test]` each, named after the file); `*_list_is_the_folder`
//! fails when a folder and its list differ. Bless with
//! `INSTA_UPDATE=always cargo test -p snn-lang --test corpus`, then review.

mod common;

use common::{corpus, render, without_spans};

fn snapshot(name: &str, text: &str) {
    insta::with_settings!({ snapshot_path => "snapshots", prepend_module_to_snapshot => false }, {
        insta::assert_snapshot!(name.to_string(), text);
    });
}

/// One `#[test]` per name, each calling `$run` with its file's name and text, and a test
/// that the names are exactly the `.snn` files of `$dir`.
macro_rules! corpus_tests {
    ($dir:literal, $run:path, [$($name:ident),* $(,)?]) => {
        $(
            #[test]
            fn $name() {
                let name = stringify!($name);
                $run(name, &common::read(&format!("{}/{name}.snn", $dir)));
            }
        )*

        #[test]
        fn list_is_the_folder() {
            let listed = [$(stringify!($name)),*];
            let files: Vec<String> = corpus($dir).into_iter().map(|(n, _)| n).collect();
            assert_eq!(files, listed, "{}: add or remove the file's name in its list", $dir);
        }
    };
}

/// The codes a corpus file expects with the line of each, from its `// expect:` lines
/// (`// expect: E0201 @ 3`); the line is none where the file does not give one.
fn expected(src: &str) -> Vec<(String, Option<usize>)> {
    let mut out: Vec<(String, Option<usize>)> = Vec::new();
    let lines = src
        .lines()
        .filter_map(|l| l.trim().strip_prefix("// expect:"));
    let mut words = lines.flat_map(str::split_whitespace).peekable();
    while let Some(code) = words.next() {
        let line = words.next_if_eq(&"@").map(|_| {
            let n = words.next().unwrap_or_default();
            n.parse()
                .unwrap_or_else(|_| panic!("`{code} @ {n}`: not a line number"))
        });
        out.push((code.to_string(), line));
    }
    out
}

/// The check files whose `// expect:` line is inside their own snippet (the whole file is
/// shown), so a line number there would change the snapshot: they give the codes only.
const LINE_IN_SNIPPET: [&str; 5] = [
    "const_before_def",
    "duplicate_const",
    "duplicate_population",
    "sensor_no_target",
    "wta_pool_name_taken",
];

fn syntax_ok(name: &str, src: &str) {
    let file = snn_lang::parse(src).unwrap_or_else(|d| panic!("{name}: {}", render(name, src, &d)));
    let diags = snn_lang::check(&file);
    assert!(diags.is_empty(), "{name}:\n{}", render(name, src, &diags));
    snapshot(&format!("syntax_ok__{name}"), &file.dump());
    let once = snn_lang::format_file(&file, src);
    let reparsed = snn_lang::parse(&once).unwrap_or_else(|d| panic!("{name} fmt:\n{once}\n{d:?}"));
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

fn syntax_err(name: &str, src: &str) {
    let diags = match snn_lang::parse(src) {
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
        &render(&format!("{name}.snn"), src, &diags),
    );
}

fn check(name: &str, src: &str) {
    let file = snn_lang::parse(src).unwrap_or_else(|d| panic!("{name}: {}", render(name, src, &d)));
    let diags = snn_lang::check(&file);
    let got: Vec<String> = diags.iter().map(|d| d.code.to_string()).collect();
    let want = expected(src);
    assert!(!want.is_empty(), "{name}: no `// expect:` line");
    let codes: Vec<String> = want.iter().map(|(c, _)| c.clone()).collect();
    assert_eq!(got, codes, "{name}:\n{}", render(name, src, &diags));
    let line_of = |offset: usize| src[..offset.min(src.len())].matches('\n').count() + 1;
    for (d, (code, line)) in diags.iter().zip(&want) {
        match line {
            Some(l) => assert_eq!(
                line_of(d.primary.span.start as usize),
                *l,
                "{name}: {code} is reported at another line\n{}",
                render(name, src, &diags)
            ),
            None => assert!(
                LINE_IN_SNIPPET.contains(&name),
                "{name}: write the line of {code}: `// expect: {code} @ LINE`"
            ),
        }
    }
    snapshot(
        &format!("check__{name}"),
        &render(&format!("{name}.snn"), src, &diags),
    );
}

mod syntax_ok {
    use super::*;
    corpus_tests!(
        "tests/corpus/syntax/ok",
        syntax_ok,
        [
            command_row,
            comments,
            expressions,
            forward_refs,
            interface,
            minimal,
            motor_offset,
            params_units,
            patterns,
            pins_leak,
            plastic,
            relation_general,
            relation_presets,
            tonic_row,
            wta,
            wta_lateral,
        ]
    );
}

mod syntax_err {
    use super::*;
    corpus_tests!(
        "tests/corpus/syntax/err",
        syntax_err,
        [
            bad_arrow,
            bad_expression,
            command_missing_rate,
            deep_nesting,
            int_too_large,
            keyword_as_name,
            keyword_prefix,
            long_chain,
            map_missing_arrow,
            missing_pattern,
            missing_semicolon,
            missing_size,
            missing_weight,
            non_ascii_inside_name,
            non_ascii_name,
            relation_bad_item,
            unclosed_block,
            unit_without_number,
            unknown_statement,
            unterminated_comment,
            weight_word,
        ]
    );
}

mod check {
    use super::*;
    corpus_tests!(
        "tests/corpus/check",
        check,
        [
            bins_mismatch,
            clamp_empty,
            command_row_negative,
            command_size_mismatch,
            command_unknown_target,
            const_before_def,
            div_by_zero,
            duplicate_const,
            duplicate_interface,
            duplicate_param,
            duplicate_population,
            duplicate_setting,
            empty_range,
            gate_active_excitatory,
            gate_silent_excitatory,
            index_var_outside,
            leak_unknown,
            map_out_of_range,
            missing_unit,
            motor_empty,
            motor_number_out_of_bounds,
            negative_size,
            one_to_one_mismatch,
            open_pins,
            overflow,
            pins_count,
            plastic_inhibitory,
            plastic_no_gate,
            pop_as_const,
            preset_size_mismatch,
            rate_in_ms,
            rate_too_high,
            rate_zero,
            readout_out_of_range,
            real_weight_range,
            relation_input_mismatch,
            relation_no_cols,
            relation_no_rows,
            release_excitatory,
            sensor_empty_range,
            sensor_no_target,
            sensor_range_out_of_bounds,
            slice_out_of_range,
            three_mistakes,
            tonic_row_negative,
            unknown_const,
            unknown_population,
            unknown_unit,
            unsigned_weight,
            virtual_row_negative,
            weight_level_5,
            weight_zero,
            window_is_rate,
            window_too_long,
            wta_excite_negative,
            wta_from_mismatch,
            wta_lateral_excitatory,
            wta_lateral_twice,
            wta_pool_name_taken,
            wta_pool_zero,
            zero_size,
        ]
    );
}

#[test]
fn the_corpora_are_large_enough() {
    assert!(
        corpus("tests/corpus/syntax/ok").len() >= 10,
        "corpus too small"
    );
    assert!(corpus("tests/corpus/syntax/err").len() >= 10);
    assert!(
        corpus("tests/corpus/check").len() >= 30,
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
