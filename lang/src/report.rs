//! An adapter that lets miette render a [`Diagnostic`] against its source text.
//!
//! [`Report`] implements `miette::Diagnostic` (code, severity, message, primary and secondary
//! labels, notes as help) with a named source, so the CLI (and snapshot tests) can hand it to
//! `miette::GraphicalReportHandler` and get `file:line:col`, the source line and a caret.
//! Rendering itself needs miette's `fancy` feature, which only the `snn` binary (and this
//! crate's tests) enable: this crate never prints.

use std::fmt;

use miette::{LabeledSpan, MietteError, MietteSpanContents, SourceCode, SourceSpan, SpanContents};

use crate::{Diagnostic, Severity, Span};

/// A diagnostic together with the file name and text it points into.
pub struct Report<'a> {
    diag: &'a Diagnostic,
    source: Source<'a>,
    help: Option<String>,
}

struct Source<'a> {
    name: &'a str,
    text: &'a str,
}

impl<'a> Report<'a> {
    /// Wraps `diag`, whose spans are byte offsets into `text` (the contents of file `name`).
    pub fn new(name: &'a str, text: &'a str, diag: &'a Diagnostic) -> Self {
        let help = (!diag.notes.is_empty()).then(|| diag.notes.join("\n"));
        Report {
            diag,
            source: Source { name, text },
            help,
        }
    }

    /// The span clamped into the text and onto character boundaries.
    fn clamp(&self, s: Span) -> SourceSpan {
        let t = self.source.text;
        let fix = |mut o: usize| {
            o = o.min(t.len());
            while !t.is_char_boundary(o) {
                o -= 1;
            }
            o
        };
        let (a, b) = (fix(s.start as usize), fix(s.end as usize));
        SourceSpan::new(a.into(), b.saturating_sub(a))
    }
}

impl SourceCode for Source<'_> {
    fn read_span<'b>(
        &'b self,
        span: &SourceSpan,
        before: usize,
        after: usize,
    ) -> Result<Box<dyn SpanContents<'b> + 'b>, MietteError> {
        let inner = self.text.read_span(span, before, after)?;
        Ok(Box::new(MietteSpanContents::new_named(
            self.name.to_string(),
            inner.data(),
            *inner.span(),
            inner.line(),
            inner.column(),
            inner.line_count(),
        )))
    }
}

impl fmt::Debug for Report<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Report").field("diag", self.diag).finish()
    }
}

impl fmt::Display for Report<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.diag.message)
    }
}

impl std::error::Error for Report<'_> {}

impl miette::Diagnostic for Report<'_> {
    fn code<'b>(&'b self) -> Option<Box<dyn fmt::Display + 'b>> {
        Some(Box::new(self.diag.code))
    }

    fn severity(&self) -> Option<miette::Severity> {
        Some(match self.diag.severity {
            Severity::Error => miette::Severity::Error,
            Severity::Warning => miette::Severity::Warning,
        })
    }

    fn help<'b>(&'b self) -> Option<Box<dyn fmt::Display + 'b>> {
        self.help
            .as_ref()
            .map(|h| Box::new(h) as Box<dyn fmt::Display + 'b>)
    }

    fn source_code(&self) -> Option<&dyn SourceCode> {
        Some(&self.source)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        let primary = LabeledSpan::new_primary_with_span(
            Some(self.diag.primary.message.clone()),
            self.clamp(self.diag.primary.span),
        );
        let rest = self
            .diag
            .secondary
            .iter()
            .map(|l| LabeledSpan::new_with_span(Some(l.message.clone()), self.clamp(l.span)));
        Some(Box::new(std::iter::once(primary).chain(rest)))
    }
}
