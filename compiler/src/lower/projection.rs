//! `connect SRC -> DST pattern weight;` and the pattern expansion shared with relation inputs
//! and plastic projections.
//!
//! Steps: select the source and destination neurons (slices allowed); expand the pattern to
//! index pairs relative to the two selections (`one_to_one`: k -> k; `all`: every pair;
//! `map(v -> e when c)`: v -> e(v) or a range, for the v satisfying c; `pairs(a -> b, ...)`);
//! check every index against the destination (located at the pattern); add one projection.

use snn_lang::Diagnostic;
use snn_lang::ast::{Connect, Map, Pattern};
use snn_lang::check_within;
use snn_lang::codes;

use super::{Cx, weight};
use crate::ir::{NeuronId, ProjectionKind};

/// The targets `map` gives source index `v`, relative to a destination of `len` neurons;
/// `Ok(empty)` when the `when` conditions exclude `v`.
pub(crate) fn map_targets(
    cx: &Cx<'_>,
    m: &Map,
    v: usize,
    len: usize,
    dst: &str,
) -> Result<std::ops::Range<usize>, Box<Diagnostic>> {
    let vars = [(m.var.name.as_str(), v as i64)];
    if !cx.res.holds(&m.when, &vars)? {
        return Ok(0..0);
    }
    let r = cx.res.eval_index(&m.target, len, &vars)?;
    check_within(r, len, m.target.span(), dst)
        .map_err(|d| Box::new(d.with_note(format!("for `{}` = {v}", m.var.name))))
}

/// Index pairs of `pattern` between selections of `ns` and `nd` neurons.
pub(crate) fn expand(
    cx: &mut Cx<'_>,
    pattern: &Pattern,
    ns: usize,
    nd: usize,
    dst: &str,
) -> Vec<(usize, usize)> {
    let (most, span) = match pattern {
        Pattern::OneToOne(span) => (ns, *span),
        Pattern::All(span) => (ns.saturating_mul(nd), *span),
        Pattern::Map(m) => (ns.saturating_mul(nd), m.span),
        Pattern::Pairs { pairs, span } => (pairs.len().saturating_mul(nd), *span),
    };
    if !cx.budget(most, span) {
        return Vec::new();
    }
    match pattern {
        Pattern::OneToOne(span) => {
            if ns != nd {
                cx.errs.push(Diagnostic::error(
                    codes::E1103,
                    format!("one_to_one needs equal sizes, found {ns} and {nd}"),
                    *span,
                    "sizes differ",
                ));
                return Vec::new();
            }
            (0..ns).map(|k| (k, k)).collect()
        }
        Pattern::All(_) => (0..ns).flat_map(|a| (0..nd).map(move |b| (a, b))).collect(),
        Pattern::Map(m) => {
            let mut out = Vec::new();
            for v in 0..ns {
                match map_targets(cx, m, v, nd, dst) {
                    Ok(r) => out.extend(r.map(|t| (v, t))),
                    Err(d) => {
                        cx.errs.push(*d);
                        break;
                    }
                }
            }
            out
        }
        Pattern::Pairs { pairs, .. } => {
            let mut out = Vec::new();
            for p in pairs {
                let from = cx.res.eval(&p.from, &[]).and_then(|f| {
                    check_within(f..f.saturating_add(1), ns, p.from.span, "the source")
                });
                let to = cx
                    .res
                    .eval_index(&p.to, nd, &[])
                    .and_then(|r| check_within(r, nd, p.to.span(), dst));
                match (from, to) {
                    (Ok(f), Ok(t)) => out.extend(t.map(|b| (f.start, b))),
                    (Err(d), _) | (_, Err(d)) => cx.errs.push(*d),
                }
            }
            out
        }
    }
}

/// Absolute neuron pairs of a pattern between two selected neuron lists.
pub(crate) fn neuron_pairs(
    cx: &mut Cx<'_>,
    pattern: &Pattern,
    src: &[NeuronId],
    dst: &[NeuronId],
    dst_name: &str,
) -> Vec<(NeuronId, NeuronId)> {
    expand(cx, pattern, src.len(), dst.len(), dst_name)
        .into_iter()
        .map(|(a, b)| (src[a], dst[b]))
        .collect()
}

/// A short description of a pattern for projection names.
pub(crate) fn describe(p: &Pattern) -> &'static str {
    match p {
        Pattern::OneToOne(_) => "one_to_one",
        Pattern::All(_) => "all",
        Pattern::Map(_) => "map",
        Pattern::Pairs { .. } => "pairs",
    }
}

pub(crate) fn connect(cx: &mut Cx<'_>, c: &Connect) {
    let src = cx.neurons(&c.source);
    let dst = cx.neurons(&c.target);
    if src.is_empty() || dst.is_empty() {
        return;
    }
    let pairs = neuron_pairs(cx, &c.pattern, &src, &dst, &c.target.name.name);
    let arrow = if c.weight.is_inhibitory() { "-|" } else { "->" };
    let name = format!(
        "{} {arrow} {} ({})",
        c.source.name.name,
        c.target.name.name,
        describe(&c.pattern)
    );
    cx.wire(
        name,
        c.span,
        ProjectionKind::Pattern,
        &pairs,
        weight(&c.weight),
    );
}
