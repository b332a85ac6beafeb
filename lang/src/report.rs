//! An adapter that lets miette render a [`Diagnostic`] against its source text.
//!
//! [`Report`] implements `miette::Diagnostic` (code, severity, message, primary and secondary
//! labels, notes as help) with a named source, so the CLI (and snapshot tests) can hand it to
//! `miette::GraphicalReportHandler` and get `file:line:col`, the source line and a caret.
//! Rendering itself needs miette's `fancy` feature, which only the `snn` binary (and this
//! crate's tests) enable: this crate never prints.
//!
//! Lines longer than [`LONG_LINE`] bytes are shown as an excerpt around the place at fault,
//! cut with `…`: miette cannot lay out a caret past column 65 535 (it panics), and a
//! megabyte-long line is no use to a reader anyway. The header still gives the true
//! `file:line:col`. Likewise a word of a message longer than [`LONG_WORD`] characters (a
//! name copied from the input) is shortened around a `…`.

use std::borrow::Cow;
use std::fmt;

use miette::{LabeledSpan, MietteError, MietteSpanContents, SourceCode, SourceSpan, SpanContents};

use crate::{Diagnostic, Severity, Span};

/// Lines longer than this many bytes are shown as an excerpt.
pub const LONG_LINE: usize = 240;
/// Bytes of a long line shown before the first place at fault on it.
const KEEP_BEFORE: usize = 60;
/// Bytes of a long line shown in all (besides the `…` marking each cut).
const KEEP: usize = 160;
/// What stands for the cut part of a long line.
const ELLIPSIS: &str = "…";
/// Words of a message longer than this many characters are shortened.
pub const LONG_WORD: usize = 80;
/// Characters of a long word kept before and after the `…`.
const WORD_HEAD: usize = 60;
const WORD_TAIL: usize = 10;

/// A diagnostic together with the file name and text it points into.
pub struct Report<'a> {
    diag: &'a Diagnostic,
    source: Source<'a>,
    message: Cow<'a, str>,
    help: Option<String>,
}

struct Source<'a> {
    name: &'a str,
    /// The file's text.
    text: &'a str,
    /// What miette is shown: `text` with its long lines cut (the same text if none is long).
    view: Cow<'a, str>,
    /// The cut parts, in order; each became one [`ELLIPSIS`] in `view`.
    cuts: Vec<Cut>,
}

/// Bytes `start..end` of the text, shown as the ellipsis at `view` in the view.
#[derive(Clone, Copy, Debug)]
struct Cut {
    start: usize,
    end: usize,
    view: usize,
}

impl<'a> Report<'a> {
    /// Wraps `diag`, whose spans are byte offsets into `text` (the contents of file `name`).
    pub fn new(name: &'a str, text: &'a str, diag: &'a Diagnostic) -> Self {
        let help = (!diag.notes.is_empty()).then(|| shorten(&diag.notes.join("\n")).into_owned());
        let spans: Vec<(usize, usize)> = std::iter::once(diag.primary.span)
            .chain(diag.secondary.iter().map(|l| l.span))
            .map(|s| clamp(text, s))
            .collect();
        let cuts = cuts(text, &spans);
        let view = if cuts.is_empty() {
            Cow::Borrowed(text)
        } else {
            Cow::Owned(cut_text(text, &cuts))
        };
        Report {
            diag,
            source: Source {
                name,
                text,
                view,
                cuts,
            },
            message: shorten(&diag.message),
            help,
        }
    }

    /// The span as miette sees it: clamped into the text, onto character boundaries, and into
    /// the view.
    fn view_span(&self, s: Span) -> SourceSpan {
        let (a, b) = clamp(self.source.text, s);
        let (a, b) = (self.source.to_view(a, false), self.source.to_view(b, true));
        SourceSpan::new(a.into(), b.saturating_sub(a))
    }
}

/// `s` with each word longer than [`LONG_WORD`] characters cut to its head, `…` and its tail
/// (white space kept as it is).
fn shorten(s: &str) -> Cow<'_, str> {
    if !s
        .split_whitespace()
        .any(|w| w.chars().nth(LONG_WORD).is_some())
    {
        return Cow::Borrowed(s);
    }
    let mut out = String::with_capacity(s.len().min(4096));
    let mut rest = s;
    while !rest.is_empty() {
        let word_len = rest.find(char::is_whitespace).unwrap_or(rest.len());
        let (word, tail) = rest.split_at(word_len);
        if word.chars().nth(LONG_WORD).is_some() {
            let head_end = word.char_indices().nth(WORD_HEAD).map_or(0, |(k, _)| k);
            let n = word.chars().count();
            let tail_start = word
                .char_indices()
                .nth(n - WORD_TAIL)
                .map_or(word.len(), |(k, _)| k);
            out.push_str(&word[..head_end]);
            out.push_str(ELLIPSIS);
            out.push_str(&word[tail_start..]);
        } else {
            out.push_str(word);
        }
        let space_len = tail
            .find(|c: char| !c.is_whitespace())
            .unwrap_or(tail.len());
        out.push_str(&tail[..space_len]);
        rest = &tail[space_len..];
    }
    Cow::Owned(out)
}

/// `s` clamped into `t` and onto character boundaries, as byte offsets.
fn clamp(t: &str, s: Span) -> (usize, usize) {
    let fix = |mut o: usize| {
        o = o.min(t.len());
        while !t.is_char_boundary(o) {
            o -= 1;
        }
        o
    };
    let a = fix(s.start as usize);
    (a, fix(s.end as usize).max(a))
}

/// The largest character boundary of `t` at or below `o`.
fn floor_boundary(t: &str, mut o: usize) -> usize {
    while !t.is_char_boundary(o) {
        o -= 1;
    }
    o
}

/// The parts of the long lines of `text` not shown: each long line keeps [`KEEP`] bytes from
/// [`KEEP_BEFORE`] bytes before the start of the primary span (`spans[0]`) if on that line,
/// else the first span start or end on it, else its start.
fn cuts(text: &str, spans: &[(usize, usize)]) -> Vec<Cut> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut removed = 0usize;
    let mut cut = |start: usize, end: usize, out: &mut Vec<Cut>| {
        if end > start {
            out.push(Cut {
                start,
                end,
                view: start - removed,
            });
            removed += end - start - ELLIPSIS.len();
        }
    };
    let mut ls = 0usize;
    while ls <= b.len() {
        // Line breaks as miette counts them: `\n`, `\r` (and `\r\n`, an empty line between).
        let le = b[ls..]
            .iter()
            .position(|&c| c == b'\n' || c == b'\r')
            .map_or(b.len(), |k| ls + k);
        if le - ls > LONG_LINE {
            let on_line = |o: &usize| (ls..=le).contains(o);
            // The primary span's start first: the header's column is read from it.
            let anchor = spans
                .first()
                .map(|s| s.0)
                .filter(on_line)
                .or_else(|| spans.iter().map(|s| s.0).filter(on_line).min())
                .or_else(|| spans.iter().map(|s| s.1).filter(on_line).min())
                .unwrap_or(ls);
            let mut ws = floor_boundary(text, anchor.saturating_sub(KEEP_BEFORE).max(ls));
            if ws - ls <= ELLIPSIS.len() {
                ws = ls;
            }
            let mut we = floor_boundary(text, (ws + KEEP).min(le));
            if le - we <= ELLIPSIS.len() {
                we = le;
            }
            cut(ls, ws, &mut out);
            cut(we, le, &mut out);
        }
        ls = le + 1;
    }
    out
}

/// `text` with each cut replaced by [`ELLIPSIS`].
fn cut_text(text: &str, cuts: &[Cut]) -> String {
    let mut view = String::new();
    let mut at = 0;
    for c in cuts {
        view.push_str(&text[at..c.start]);
        view.push_str(ELLIPSIS);
        at = c.end;
    }
    view.push_str(&text[at..]);
    view
}

impl Source<'_> {
    /// Text offset `o` in the view; inside a cut, the start of its ellipsis (or its end, for
    /// the end of a span, so that a span in a cut underlines the ellipsis).
    fn to_view(&self, o: usize, end: bool) -> usize {
        let i = self.cuts.partition_point(|c| c.end <= o);
        match self.cuts.get(i) {
            Some(c) if c.start < o => c.view + if end { ELLIPSIS.len() } else { 0 },
            _ => match i.checked_sub(1).map(|k| self.cuts[k]) {
                Some(c) => c.view + ELLIPSIS.len() + (o - c.end),
                None => o,
            },
        }
    }

    /// View offset `v` in the text; inside an ellipsis, the start of its cut.
    fn to_text(&self, v: usize) -> usize {
        let i = self.cuts.partition_point(|c| c.view + ELLIPSIS.len() <= v);
        match self.cuts.get(i) {
            Some(c) if c.view <= v => c.start,
            _ => match i.checked_sub(1).map(|k| self.cuts[k]) {
                Some(c) => c.end + (v - c.view - ELLIPSIS.len()),
                None => v,
            },
        }
    }
}

impl SourceCode for Source<'_> {
    fn read_span<'b>(
        &'b self,
        span: &SourceSpan,
        before: usize,
        after: usize,
    ) -> Result<Box<dyn SpanContents<'b> + 'b>, MietteError> {
        let inner = self.view.as_ref().read_span(span, before, after)?;
        // Lines are the same in the view (no line break is cut); a column is the text's.
        let column = if self.cuts.is_empty() || inner.column() == 0 {
            inner.column()
        } else {
            let o = self.to_text(inner.span().offset());
            let line_start = self.text.as_bytes()[..o]
                .iter()
                .rposition(|&c| c == b'\n' || c == b'\r')
                .map_or(0, |k| k + 1);
            o - line_start
        };
        Ok(Box::new(MietteSpanContents::new_named(
            self.name.to_string(),
            inner.data(),
            *inner.span(),
            inner.line(),
            column,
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
        f.write_str(&self.message)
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
            Some(shorten(&self.diag.primary.message).into_owned()),
            self.view_span(self.diag.primary.span),
        );
        let rest = self.diag.secondary.iter().map(|l| {
            LabeledSpan::new_with_span(
                Some(shorten(&l.message).into_owned()),
                self.view_span(l.span),
            )
        });
        Some(Box::new(std::iter::once(primary).chain(rest)))
    }
}
