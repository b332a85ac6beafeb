//! Shared helpers of the compiler's integration tests and benchmarks: a ROLLS-like test target
//! (the compiler must not depend on snn-rolls), a fake source text to give hand-built networks
//! real spans, and a plain-text diagnostic renderer for snapshots.
#![allow(dead_code)]

use snn_compiler::TargetSpec;
use snn_lang::line_col;
use snn_lang::{Diagnostic, Span};

/// The test target: [`TargetSpec::single_core`] (ROLLS-like numbers) named `TEST`.
pub fn test_target(neurons: u32) -> TargetSpec {
    TargetSpec::single_core("TEST", neurons)
}

/// A source text built line by line; each line's span labels one hand-built IR item.
#[derive(Default)]
pub struct Src {
    /// The text so far.
    pub text: String,
}

impl Src {
    /// Appends `line` and returns its span (without the newline).
    pub fn line(&mut self, line: &str) -> Span {
        let start = self.text.len();
        self.text.push_str(line);
        let end = self.text.len();
        self.text.push('\n');
        Span::new(start, end)
    }
}

fn render_label(out: &mut String, src: &str, span: Span, msg: &str, mark: char) {
    let (line, col) = line_col(src, span.start as usize);
    let text = src.lines().nth(line - 1).unwrap_or("");
    let width = span
        .len()
        .max(1)
        .min(text.len().saturating_sub(col - 1).max(1));
    out.push_str(&format!("  --> {line}:{col}\n   | {text}\n   | "));
    out.push_str(&" ".repeat(col - 1));
    out.push_str(&mark.to_string().repeat(width));
    out.push_str(&format!(" {msg}\n"));
}

/// Renders diagnostics as plain text (`error[CODE]: msg` or `warning[CODE]: msg`, location,
/// source line, carets).
pub fn render(diags: &[Diagnostic], src: &str) -> String {
    let mut out = String::new();
    for d in diags {
        let kind = if d.is_error() { "error" } else { "warning" };
        out.push_str(&format!("{kind}[{}]: {}\n", d.code, d.message));
        render_label(&mut out, src, d.primary.span, &d.primary.message, '^');
        for l in &d.secondary {
            render_label(&mut out, src, l.span, &l.message, '-');
        }
        for n in &d.notes {
            out.push_str(&format!("   = note: {n}\n"));
        }
        out.push('\n');
    }
    out
}

/// A network of 1-D populations `p0, p1, ...` of the given sizes, no synapses.
pub fn pops_network(sizes: &[u32]) -> snn_compiler::Network {
    use snn_compiler::{Network, PopRole, Shape};
    let mut net = Network::new();
    for (i, &k) in sizes.iter().enumerate() {
        net.add_population(
            format!("p{i}"),
            Shape::D1(k),
            Span::new(i, i + 1),
            PopRole::Regular,
        );
    }
    net
}

/// Population sizes of the paper's controller at N = 5 (97 neurons).
pub const CONTROLLER_SIZES: [u32; 12] = [5, 5, 25, 5, 4, 25, 5, 5, 5, 3, 5, 5];
