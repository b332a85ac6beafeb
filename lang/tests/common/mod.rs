//! Helpers shared by the snn-lang integration tests: file access and diagnostic rendering.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use miette::{GraphicalReportHandler, GraphicalTheme};
use snn_lang::Diagnostic;
use snn_lang::Report;

/// The repository root (the parent of the `lang/` crate).
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Reads a file relative to the repository root.
pub fn read(rel: &str) -> String {
    std::fs::read_to_string(root().join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

/// Every `*.snn` file in a corpus directory (relative to the root), sorted by name.
pub fn corpus(dir: &str) -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> = std::fs::read_dir(root().join(dir))
        .unwrap_or_else(|e| panic!("{dir}: {e}"))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "snn"))
        .map(|p| {
            let name = p
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or_default()
                .to_string();
            let text =
                std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            (name, text)
        })
        .collect();
    out.sort();
    out
}

/// Renders diagnostics the way the CLI does, without colours, 80 columns wide.
pub fn render(path: &str, src: &str, diags: &[Diagnostic]) -> String {
    let handler =
        GraphicalReportHandler::new_themed(GraphicalTheme::unicode_nocolor()).with_width(80);
    let mut out = String::new();
    for d in diags {
        let report = Report::new(path, src, d);
        if handler.render_report(&mut out, &report).is_err() {
            out.push_str("<render failed>\n");
        }
    }
    out
}

/// Debug text of a tree with every span and comment removed, for "same tree" comparisons.
pub fn without_spans(file: &snn_lang::ast::File) -> String {
    let mut f = file.clone();
    f.comments.clear();
    let text = format!("{:?}", f.items);
    let mut out = String::with_capacity(text.len());
    let mut rest = text.as_str();
    while let Some(k) = rest.find("Span { start: ") {
        out.push_str(&rest[..k]);
        let after = &rest[k..];
        let close = after.find('}').map_or(after.len(), |c| c + 1);
        out.push('S');
        rest = &after[close..];
    }
    out.push_str(rest);
    out.replace("-0.0", "0.0")
}
