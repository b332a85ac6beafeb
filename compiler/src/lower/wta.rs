//! Winner-take-all groups: members plus an auxiliary inhibitory pool.
//!
//! Steps:
//! 1. every member excites every pool neuron (`excite`, default level +3);
//! 2. every pool neuron inhibits every member (`inhibit`, default level −4), so one active
//!    member silences the others through the pool (the paper's auxiliary inhibitory neurons).
//!    With a `lateral` line and no `inhibit` line this projection is left out: the members
//!    then inhibit each other directly and the pool only reports (and can gate other
//!    populations through a name given by `pool K as NAME`);
//! 3. then, in source order: `lateral w` (every member inhibits every other member, pairs
//!    in (pre, post) order), `self w` (self-excitation of each member, giving hysteresis),
//!    `from a, b w` (each source drives the members one-to-one; sizes equal);
//! 4. neuron settings of the members (e.g. `tonic 60 Hz on [0]`).
//!
//! The pool's size and name were fixed by the checker (`pool n [as NAME]`, default
//! `DEFAULT_WTA_POOL` and `<name>.pool`); it is the population declared right after the
//! members.

use snn_lang::Diagnostic;
use snn_lang::ast::{Setting, Weight as AstWeight, WeightKind, WtaDecl, WtaItem};
use snn_lang::codes;

use super::{Cx, population, weight};
use crate::ir::{ProjectionKind, Weight};

/// Member -> pool weight when the source has no `excite` line.
pub const DEFAULT_EXCITE: Weight = Weight::Level(3);
/// Pool -> member weight when the source has no `inhibit` line.
pub const DEFAULT_INHIBIT: Weight = Weight::Level(-4);

pub(crate) fn lower(cx: &mut Cx<'_>, w: &WtaDecl) {
    let name = &w.name.name;
    let pool_name = w
        .items
        .iter()
        .find_map(|it| match it {
            WtaItem::Pool { name: Some(n), .. } => Some(n.name.clone()),
            _ => None,
        })
        .unwrap_or_else(|| format!("{name}.pool"));
    let (Some(&members), Some(&pool)) = (cx.pops.get(name), cx.pops.get(&pool_name)) else {
        return;
    };
    let ms: Vec<_> = cx.net.populations[members].neurons().collect();
    let ps: Vec<_> = cx.net.populations[pool].neurons().collect();
    // Members to pool and back, lateral inhibition (fewer than one per member pair), plus
    // self-excitation and one-to-one inputs (one per member and line).
    let most = ms
        .len()
        .saturating_mul(ps.len().saturating_mul(2).saturating_add(ms.len()))
        .saturating_add(ms.len().saturating_mul(w.items.len()));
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
    let inhibit = find(|it| match it {
        WtaItem::Inhibit { weight, .. } => Some(weight),
        _ => None,
    });
    let lateral = w
        .items
        .iter()
        .any(|it| matches!(it, WtaItem::Lateral { .. }));
    // Without `inhibit`, the pool inhibits the members (default level) unless the members
    // inhibit each other directly.
    let inhibit = match inhibit {
        Some(x) => Some(x),
        None if lateral => None,
        None => Some((DEFAULT_INHIBIT, w.span)),
    };
    let to_pool: Vec<_> = ms
        .iter()
        .flat_map(|&m| ps.iter().map(move |&p| (m, p)))
        .collect();
    cx.wire(
        format!("{name} -> {pool_name}"),
        ex_span,
        ProjectionKind::WtaToPool,
        &to_pool,
        excite,
    );
    if let Some((inhibit, in_span)) = inhibit {
        let from_pool: Vec<_> = ps
            .iter()
            .flat_map(|&p| ms.iter().map(move |&m| (p, m)))
            .collect();
        cx.wire(
            format!("{pool_name} -| {name}"),
            in_span,
            ProjectionKind::WtaInhibition,
            &from_pool,
            inhibit,
        );
    }
    let mut settings: Vec<Setting> = Vec::new();
    for it in &w.items {
        match it {
            WtaItem::Lateral { weight: lw, span } => {
                let pairs: Vec<_> = ms
                    .iter()
                    .flat_map(|&a| ms.iter().filter(move |&&b| b != a).map(move |&b| (a, b)))
                    .collect();
                cx.wire(
                    format!("{name} -| {name} (lateral)"),
                    *span,
                    ProjectionKind::WtaLateral,
                    &pairs,
                    weight(lw),
                );
            }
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
                            codes::E1103,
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
