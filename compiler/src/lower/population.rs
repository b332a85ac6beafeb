//! Populations and their neuron settings.
//!
//! Steps:
//! 1. `declare`: one IR population per population the checker resolved, in declaration order:
//!    `pop` (1-D), relation arrays (2-D, `rows × cols`, row-major) and their outputs (1-D), WTA
//!    members (1-D) followed by their inhibitory pool: auxiliary `<name>.pool`, or a regular
//!    population when the source names it with `pool K as NAME`.
//! 2. `settings` (per item, in source order): `tonic R` adds a tonic excitatory input route at
//!    R to every selected neuron; `leak tau1` selects the alternative leak (`tau2` is the
//!    chip default); `at a..b` pins the population to physical neurons `a..b`.

use snn_lang::PopKind;
use snn_lang::ast::{Ident, Index, Setting};
use snn_lang::codes;
use snn_lang::{Diagnostic, Span};

use super::Cx;
use crate::ir::{AuxKind, InputSource, Pin, Polarity, PopRole, Shape, TauSelect};

pub(crate) fn declare(cx: &mut Cx<'_>) {
    for info in &cx.res.pops {
        let shape = match info.kind {
            PopKind::RelationArray { rows, cols } => Shape::D2(rows as u32, cols as u32),
            _ => Shape::D1(info.size as u32),
        };
        // An unnamed WTA pool is compiler-made (auxiliary); one the source names with
        // `pool K as NAME` is a population of the file like any other (it can be connected,
        // and `snn run` shows it), so it is regular.
        let role = match &info.kind {
            PopKind::WtaPool { group } if info.name == format!("{group}.pool") => {
                PopRole::Auxiliary(AuxKind::WtaPool)
            }
            _ => PopRole::Regular,
        };
        let p = cx
            .net
            .add_population(info.name.clone(), shape, info.span, role);
        cx.pops.insert(info.name.clone(), p);
    }
}

/// Applies the settings of the population named `name`.
pub(crate) fn settings(cx: &mut Cx<'_>, name: &Ident, settings: &[Setting]) {
    let Some(&pop) = cx.pops.get(&name.name) else {
        return;
    };
    let len = cx.net.populations[pop].len() as usize;
    for s in settings {
        match s {
            Setting::Tonic {
                rate,
                on,
                row,
                span,
            } => {
                let Ok(row) = cx.virtual_row(row.as_ref()) else {
                    continue;
                };
                let idx = match on {
                    None => 0..len,
                    Some(ix) => match selection(cx, ix, len, &name.name) {
                        Some(r) => r,
                        None => continue,
                    },
                };
                for i in idx {
                    if let Some(n) = cx.net.neuron(pop, i as u32) {
                        let i = cx.net.add_input(
                            InputSource::Tonic,
                            n,
                            Polarity::Exc,
                            rate.si(),
                            *span,
                        );
                        cx.net.inputs[i].row = row;
                    }
                }
            }
            Setting::Leak { which, span } => {
                cx.net.populations[pop].settings.tau = match which.name.as_str() {
                    "tau1" => TauSelect::Alternative,
                    "tau2" => TauSelect::Default,
                    other => {
                        cx.errs.push(Diagnostic::error(
                            codes::E1101,
                            format!("unknown leak `{other}`"),
                            *span,
                            "expected `tau1` or `tau2`",
                        ));
                        continue;
                    }
                };
            }
            Setting::Pins { range, span } => pins(cx, pop, range, *span),
        }
    }
}

fn selection(
    cx: &mut Cx<'_>,
    ix: &Index,
    len: usize,
    name: &str,
) -> Option<std::ops::Range<usize>> {
    let r = cx
        .res
        .eval_index(ix, len, &[])
        .map_err(|d| cx.errs.push(*d))
        .ok()?;
    snn_lang::check_within(r, len, ix.span(), name)
        .map_err(|d| cx.errs.push(*d))
        .ok()
}

fn pins(cx: &mut Cx<'_>, pop: crate::ir::PopId, range: &snn_lang::ast::Range, span: Span) {
    let len = cx.net.populations[pop].len() as usize;
    match cx.res.eval_range(range, len, &[]) {
        Ok(r) if r.start >= 0 && r.end >= r.start && r.end <= i64::from(u32::MAX) => {
            // Size and chip range are checked by validation, against the target.
            cx.net.populations[pop].pin = Some(Pin {
                first: r.start as u32,
                count: (r.end - r.start) as u32,
                span,
            });
        }
        Ok(r) => cx.errs.push(Diagnostic::error(
            codes::E1102,
            format!(
                "pin range {}..{} is not a range of physical neurons",
                r.start, r.end
            ),
            range.span,
            "invalid range",
        )),
        Err(d) => cx.errs.push(*d),
    }
}
