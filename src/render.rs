//! Rendering diagnostics for people: miette's graphical report with `file:line:col`, the
//! source line and a caret under the place at fault, plus labels and notes.
//!
//! Every subcommand that reports on a source text (a `.snn` file, a profile, an experiment
//! file) renders through [`render_diagnostics`], so all of them look the same. Colour is used
//! only when standard error is a terminal; otherwise (pipes, files, tests) the plain Unicode
//! theme is used so the output is stable.

use std::io::IsTerminal;

use miette::{GraphicalReportHandler, GraphicalTheme};
use snn_lang::Diagnostic;
use snn_lang::Report;
use snn_lang::codes;

/// Diagnostics shown per file; the rest are counted. Each costs a pass over the file, and a
/// mangled file can carry thousands.
pub const MAX_RENDERED: usize = 50;

/// Renders `diags` (byte spans into `src`, the contents of `path`), colour only on a terminal
/// and when `NO_COLOR` is unset or empty (no-color.org, as clap's own messages).
pub fn render_diagnostics(path: &str, src: &str, diags: &[Diagnostic]) -> String {
    let no_colour = std::env::var_os("NO_COLOR").is_some_and(|v| !v.is_empty());
    render_diagnostics_with(
        path,
        src,
        diags,
        std::io::stderr().is_terminal() && !no_colour,
    )
}

/// Renders `diags` with or without colour (80 columns, Unicode box drawing).
pub fn render_diagnostics_with(
    path: &str,
    src: &str,
    diags: &[Diagnostic],
    colour: bool,
) -> String {
    let theme = if colour {
        GraphicalTheme::unicode()
    } else {
        GraphicalTheme::unicode_nocolor()
    };
    let handler = GraphicalReportHandler::new_themed(theme).with_width(80);
    let mut out = String::new();
    for d in diags.iter().take(MAX_RENDERED) {
        let report = Report::new(path, src, d);
        if handler.render_report(&mut out, &report).is_err() {
            // Rendering into a String cannot fail for I/O reasons; keep the facts anyway.
            let (line, col) = snn_lang::line_col(src, d.primary.span.start as usize);
            out.push_str(&format!("{path}:{line}:{col}: {}: {}\n", d.code, d.message));
        }
    }
    if diags.len() > MAX_RENDERED {
        let more = diags.len() - MAX_RENDERED;
        out.push_str(&format!("{path}: {more} more diagnostics not shown\n"));
    }
    out
}

/// Decodes a source file; invalid UTF-8 becomes a located diagnostic (code `E0001`) and the
/// text is returned lossily decoded so that the diagnostic can still show the line.
pub fn decode_source(bytes: Vec<u8>) -> Result<String, Box<(String, Diagnostic)>> {
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let len = e.utf8_error().error_len().unwrap_or(1);
        let lossy = String::from_utf8_lossy(e.as_bytes()).into_owned();
        // The prefix before `at` is valid, so `at` is the same offset in the lossy text; the
        // bad bytes became one U+FFFD (3 bytes) each sequence.
        let span = snn_lang::Span::new(at, at + 3.min(lossy.len() - at));
        let d = Diagnostic::error(
            codes::E0001,
            "file is not valid UTF-8",
            span,
            format!("{len} invalid byte(s) here"),
        )
        .with_note(".snn files must be UTF-8 text");
        Box::new((lossy, d))
    })
}
