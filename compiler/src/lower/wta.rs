//! Winner-take-all groups: members plus an auxiliary inhibitory pool.
//!
//! Steps:
//! 1. every member excites every pool neuron (`excite`, default level +3);
//! 2. every pool neuron inhibits every member (`inhibit`, default level −4), so one active
//!    member silences the others through the pool (the paper's auxiliary inhibitory neurons);
//! 3. optional self-excitation of each member (`self`), giving hysteresis;
//! 4. `from a, b w`: each source drives the members one-to-one (sizes equal);
//! 5. neuron settings of the members (e.g. `tonic 60 Hz on [0]`).
//!
//! The pool's size was fixed by the checker (`pool n`, default `DEFAULT_WTA_POOL`).

use snn_lang::Diagnostic;
use snn_lang::ast::{Setting, Weight as AstWeight, WeightKind, WtaDecl, WtaItem};

use super::{Cx, population, weight};
use crate::ir::{ProjectionKind, Weight};

/// Member -> pool weight when the source has no `excite` line.
pub const DEFAULT_EXCITE: Weight = Weight::Level(3);
/// Pool -> member weight when the source has no `inhibit` line.
pub const DEFAULT_INHIBIT: Weight = Weight::Level(-4);

pub(crate) fn lower(cx: &mut Cx<'_>, w: &WtaDecl) {
    let name = &w.name.name;
    let (Some(&members), Some(&pool)) = (cx.pops.get(name), cx.pops.get(&format!("{name}.pool")))
    else {
        return;
    };
    let ms: Vec<_> = cx.net.populations[members].neurons().collect();
    let ps: Vec<_> = cx.net.populations[pool].neurons().collect();
    // Members to pool and back, plus self-excitation and one-to-one inputs (one per member).
    let most = ms.len().saturating_mul(2 * ps.len() + w.items.len());
    if !cx.budget(most, w.span) {
        return;
    }
    let find = |f: fn(&WtaItem) -> Option<&AstWeight>| {
        w.items
            .iter()
            .find_map(|it| f(it).map(|x| (weight(x), it.span())))
    };
    let (excite, ex_span) = find(|it| match it {
        WtaItem::Excite { weight, .. } => Some(weight),
        _ => None,
    })
    .unwrap_or((DEFAULT_EXCITE, w.span));
    let (inhibit, in_span) = find(|it| match it {
        WtaItem::Inhibit { weight, .. } => Some(weight),
        _ => None,
    })
    .unwrap_or((DEFAULT_INHIBIT, w.span));
    let to_pool: Vec<_> = ms
        .iter()
        .flat_map(|&m| ps.iter().map(move |&p| (m, p)))
        .collect();
    cx.wire(
        format!("{name} -> {name}.pool"),
        ex_span,
        ProjectionKind::WtaToPool,
        &to_pool,
        excite,
    );
    let from_pool: Vec<_> = ps
        .iter()
        .flat_map(|&p| ms.iter().map(move |&m| (p, m)))
        .collect();
    cx.wire(
        format!("{name}.pool -| {name}"),
        in_span,
        ProjectionKind::WtaInhibition,
        &from_pool,
        inhibit,
    );
    let mut settings: Vec<Setting> = Vec::new();
    for it in &w.items {
        match it {
            WtaItem::SelfExcite { weight: sw, span } => {
                let pairs: Vec<_> = ms.iter().map(|&m| (m, m)).collect();
                cx.wire(
                    format!("{name} -> {name} (self)"),
                    *span,
                    ProjectionKind::WtaSelf,
                    &pairs,
                    weight(sw),
                );
            }
            WtaItem::From {
                sources,
                weight: fw,
                span,
            } => {
                for s in sources {
                    let src = cx.neurons(s);
                    if src.is_empty() {
                        continue;
                    }
                    if src.len() != ms.len() {
                        cx.errs.push(Diagnostic::error(
                            "E1103",
                            format!(
                                "`{}` has {} neurons but WTA group `{name}` has {}",
                                s.name.name,
                                src.len(),
                                ms.len()
                            ),
                            s.span,
                            "sizes differ",
                        ));
                        continue;
                    }
                    let pairs: Vec<_> = src.iter().copied().zip(ms.iter().copied()).collect();
                    let arrow = if matches!(fw.kind, WeightKind::Level(l) if l < 0) {
                        "-|"
                    } else {
                        "->"
                    };
                    cx.wire(
                        format!("{} {arrow} {name} (one_to_one)", s.name.name),
                        *span,
                        ProjectionKind::Pattern,
                        &pairs,
                        weight(fw),
                    );
                }
            }
            WtaItem::Setting(s) => settings.push(s.clone()),
            WtaItem::Pool { .. } | WtaItem::Excite { .. } | WtaItem::Inhibit { .. } => {}
        }
    }
    population::settings(cx, &w.name, &settings);
}
