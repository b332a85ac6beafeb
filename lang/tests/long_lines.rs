//! Diagnostics on very long lines and names: the report shows an excerpt around the place at
//! fault (miette cannot lay out a caret past column 65 535), the header keeps the true
//! `file:line:col`, and no part of the output grows with the input's line length.

mod common;

use snn_lang::{Diagnostic, Span};

/// The rendered line holding `marker` after the gutter, and the caret line under it.
fn line_and_caret(text: &str, marker: char) -> (&str, &str) {
    let lines: Vec<&str> = text.lines().collect();
    let k = lines
        .iter()
        .position(|l| l.contains(" │ ") && l.contains(marker))
        .unwrap_or_else(|| panic!("no line with {marker:?} in:\n{text}"));
    (lines[k], lines[k + 1])
}

/// Column (in characters) of the first `c` in `s`.
fn col_of(s: &str, c: impl Fn(char) -> bool) -> usize {
    s.chars().position(c).expect("character present")
}

fn assert_short(text: &str) {
    let longest = text.lines().map(|l| l.chars().count()).max().unwrap_or(0);
    assert!(
        longest < 300,
        "a line of {longest} characters in:\n{text:.3000}"
    );
}

#[test]
fn a_syntax_error_past_column_65535_is_rendered_as_an_excerpt() {
    for pad in [65_540, 300, 1_000_000] {
        let src = format!("const N = 3;\n{}@\n", " ".repeat(pad));
        let diags = snn_lang::parse(&src).expect_err("`@` is a syntax error");
        let text = common::render("col.snn", &src, &diags);
        assert!(
            text.contains(&format!("[col.snn:2:{}]", pad + 1)),
            "{text:.3000}"
        );
        assert_short(&text);
        let (line, caret) = line_and_caret(&text, '@');
        assert!(line.contains('…'), "{line}");
        assert_eq!(
            col_of(line, |c| c == '@'),
            col_of(caret, |c| c == '┬'),
            "caret under the `@`:\n{text}"
        );
    }
}

#[test]
fn labels_on_both_sides_of_a_cut_stay_in_order() {
    // A primary label at the end of a long line, a secondary one at its start: the secondary
    // one falls in the cut part and is drawn on its `…`.
    let src = format!("x{}y\n", "-".repeat(100_000));
    let y = src.find('y').unwrap();
    let d = Diagnostic::error(
        snn_lang::Code {
            id: "E9999",
            meaning: "test",
        },
        "test",
        Span::new(y, y + 1),
        "primary",
    )
    .with_secondary(Span::new(0, 1), "secondary");
    let text = common::render("two.snn", &src, &[d]);
    assert!(text.contains("[two.snn:1:100002]"), "{text}");
    assert!(
        text.contains("primary") && text.contains("secondary"),
        "{text}"
    );
    assert_short(&text);
}

#[test]
fn short_lines_are_shown_whole() {
    let src = format!("const N = {};\nconst M = @;\n", "1 + ".repeat(40) + "1");
    let diags = snn_lang::parse(&src).expect_err("syntax error");
    let text = common::render("ok.snn", &src, &diags);
    assert!(!text.contains('…'), "{text}");
}

#[test]
fn a_long_name_is_shortened_in_messages() {
    let name = "a".repeat(70_000);
    let src = format!("const {name} = 3;\nconst {name} = 4;\npop p[{name}x];\n");
    let file = snn_lang::parse(&src).expect("parses");
    let diags = snn_lang::check(&file);
    assert!(diags.iter().any(|d| d.code == "E0201"), "{diags:?}");
    let text = common::render("id.snn", &src, &diags);
    assert!(text.contains("id.snn:2:7"), "{text:.3000}");
    assert_short(&text);
    assert!(text.lines().count() < 60, "{text:.3000}");
}
