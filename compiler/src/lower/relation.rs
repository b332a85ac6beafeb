//! Relation arrays: a 2-D array `A[i, j]` (row i, column j) wired to 1-D codes.
//!
//! Steps:
//! 1. inputs, in order: `rows X [map] w` — X[k] excites every neuron of row r(k);
//!    `cols Y [map] w` — Y[k] excites every neuron of column c(k) (coincidence of two
//!    excitations); `release Y [map] w` — Y[k] inhibits every neuron of column c(k), so the
//!    column fires only while Y[k] is silent (the paper's double inhibition: rows excited,
//!    columns released from tonic inhibition). Without a map, k is the row/column itself.
//! 2. read-outs, in order, from every array neuron (i, j) to one output neuron:
//!    `difference`: plus[j − i] if j ≥ i, else minus[i − j − 1] (D+ / D−);
//!    `sum`: plus[min(i + j, cols − 1)] and minus[max(j − i, 0)] (R+ / R−);
//!    `out o = [e(i, j)] w when c`: o[e] for the (i, j) satisfying c.
//! 3. the array's neuron settings (e.g. `tonic`), as for a population.
//!
//! One projection per input line and per read-out output, named after it.

use snn_lang::Diagnostic;
use snn_lang::ast::{InputRole, OutDecl, Preset, Readout, RelInput, RelationDecl};
use snn_lang::codes;

use super::projection::map_targets;
use super::{Cx, population, weight};
use crate::ir::{NeuronId, PopId, ProjectionKind, Shape, Weight};

pub(crate) fn lower(cx: &mut Cx<'_>, r: &RelationDecl) {
    let Some(&arr) = cx.pops.get(&r.name.name) else {
        return;
    };
    let Shape::D2(rows, cols) = cx.net.populations[arr].shape else {
        return;
    };
    let (rows, cols) = (rows as usize, cols as usize);
    for input in &r.inputs {
        lower_input(cx, arr, rows, cols, input, &r.name.name);
    }
    for ro in &r.readouts {
        match ro {
            Readout::Preset {
                preset,
                plus,
                minus,
                weight: w,
                span,
            } => {
                let w = weight(w);
                let (p, m) = (out_pop(cx, plus), out_pop(cx, minus));
                let (Some(p), Some(m)) = (p, m) else { continue };
                let (np, nm) = (
                    cx.net.populations[p].len() as usize,
                    cx.net.populations[m].len() as usize,
                );
                let mut to_p = Vec::new();
                let mut to_m = Vec::new();
                for i in 0..rows {
                    for j in 0..cols {
                        match preset {
                            Preset::Difference if j >= i => to_p.push(((i, j), j - i)),
                            Preset::Difference => to_m.push(((i, j), i - j - 1)),
                            Preset::Sum => {
                                to_p.push(((i, j), (i + j).min(cols - 1)));
                                to_m.push(((i, j), j.saturating_sub(i)));
                            }
                        }
                    }
                }
                let what = preset.as_str();
                readout(
                    cx,
                    arr,
                    cols,
                    p,
                    np,
                    &to_p,
                    w,
                    *span,
                    format!("{} -> {} ({what})", r.name.name, plus.name.name),
                );
                readout(
                    cx,
                    arr,
                    cols,
                    m,
                    nm,
                    &to_m,
                    w,
                    *span,
                    format!("{} -> {} ({what})", r.name.name, minus.name.name),
                );
            }
            Readout::General {
                out,
                index,
                weight: w,
                when,
                span,
            } => {
                let Some(o) = out_pop(cx, out) else { continue };
                let no = cx.net.populations[o].len() as usize;
                let mut to = Vec::new();
                'cells: for i in 0..rows {
                    for j in 0..cols {
                        let vars = [("i", i as i64), ("j", j as i64)];
                        let target = cx.res.holds(when, &vars).and_then(|ok| {
                            if ok {
                                cx.res.eval(index, &vars).map(Some)
                            } else {
                                Ok(None)
                            }
                        });
                        match target {
                            Ok(Some(t)) if t >= 0 && (t as usize) < no => {
                                to.push(((i, j), t as usize))
                            }
                            Ok(Some(t)) => {
                                cx.errs.push(Diagnostic::error(
                                    codes::E1104,
                                    format!(
                                        "read-out index {t} is outside `{}` (0..{no})",
                                        out.name.name
                                    ),
                                    index.span,
                                    format!("for i = {i}, j = {j}"),
                                ));
                                break 'cells;
                            }
                            Ok(None) => {}
                            Err(d) => {
                                cx.errs.push(*d);
                                break 'cells;
                            }
                        }
                    }
                }
                readout(
                    cx,
                    arr,
                    cols,
                    o,
                    no,
                    &to,
                    weight(w),
                    *span,
                    format!("{} -> {} (out)", r.name.name, out.name.name),
                );
            }
        }
    }
    population::settings(cx, &r.name, &r.settings);
}

fn out_pop(cx: &Cx<'_>, o: &OutDecl) -> Option<PopId> {
    cx.pops.get(&o.name.name).copied()
}

#[allow(clippy::too_many_arguments)]
fn readout(
    cx: &mut Cx<'_>,
    arr: PopId,
    cols: usize,
    out: PopId,
    len: usize,
    cells: &[((usize, usize), usize)],
    w: Weight,
    span: snn_lang::Span,
    name: String,
) {
    let mut pairs: Vec<(NeuronId, NeuronId)> = Vec::new();
    for &((i, j), t) in cells {
        if t >= len {
            cx.errs.push(Diagnostic::error(
                codes::E1104,
                format!(
                    "read-out needs `{}` to have at least {} neurons, it has {len}",
                    cx.net.populations[out].name,
                    t + 1
                ),
                span,
                format!("cell ({i}, {j})"),
            ));
            return;
        }
        if let (Some(a), Some(b)) = (
            cx.net.neuron(arr, (i * cols + j) as u32),
            cx.net.neuron(out, t as u32),
        ) {
            pairs.push((a, b));
        }
    }
    cx.wire(name, span, ProjectionKind::RelationReadout, &pairs, w);
}

fn lower_input(cx: &mut Cx<'_>, arr: PopId, rows: usize, cols: usize, input: &RelInput, rel: &str) {
    let src = cx.neurons(&input.source);
    if src.is_empty() {
        return;
    }
    let lines = if input.role == InputRole::Rows {
        rows
    } else {
        cols
    };
    let axis = if input.role == InputRole::Rows {
        "rows"
    } else {
        "columns"
    };
    // Each input neuron drives whole rows (columns); a map may give it many.
    let per_neuron = if input.map.is_some() {
        rows * cols
    } else {
        rows * cols / lines.max(1)
    };
    if !cx.budget(src.len().saturating_mul(per_neuron), input.span) {
        return;
    }
    let mut pairs = Vec::new();
    for (k, &pre) in src.iter().enumerate() {
        let targets = match &input.map {
            None if src.len() == lines => k..k + 1,
            None => {
                cx.errs.push(Diagnostic::error(
                    codes::E1103,
                    format!(
                        "`{}` has {} neurons but `{rel}` has {lines} {axis}",
                        input.source.name.name,
                        src.len()
                    ),
                    input.span,
                    "sizes differ; add a map(k -> ...)",
                ));
                return;
            }
            Some(m) => match map_targets(cx, m, k, lines, &format!("the {axis} of `{rel}`")) {
                Ok(r) => r,
                Err(d) => {
                    cx.errs.push(*d);
                    return;
                }
            },
        };
        for line in targets {
            for x in 0..(if input.role == InputRole::Rows {
                cols
            } else {
                rows
            }) {
                let cell = if input.role == InputRole::Rows {
                    line * cols + x
                } else {
                    x * cols + line
                };
                if let Some(post) = cx.net.neuron(arr, cell as u32) {
                    pairs.push((pre, post));
                }
            }
        }
    }
    let kind = if input.role == InputRole::Rows {
        ProjectionKind::RelationRows
    } else {
        ProjectionKind::RelationColumns
    };
    let name = format!(
        "{} -> {rel} ({})",
        input.source.name.name,
        input.role.as_str()
    );
    cx.wire(name, input.span, kind, &pairs, weight(&input.weight));
}
