//! Placement: a total, injective map from logical neurons to physical neurons, computed as a
//! pure, deterministic function of (network, info, target, profile, config).
//!
//! Two strategies ([`PlaceStrategy`]):
//! - `Mismatch` (default): excludes hot and dead neurons and gives each population neurons of
//!   similar measured rate; algorithm and citations in [`mismatch`].
//! - `Naive`: the first free neurons in physical order, population after population in handle
//!   order, skipping nothing but pinned neurons: the usual sequential allocation (e.g. Rockpool's
//!   block assignment), kept as the baseline that shows what placement buys.
//!
//! Both honour user pins (`population p at 0..5`): a pinned population gets exactly its range.
//! `Mismatch` rejects a pin that covers a hot or dead neuron, with the pin's span. Rates enter
//! the algorithms as integer milli-hertz so every comparison is exact and platform independent.

mod mismatch;

use snn_lang::codes;
use snn_lang::{Diagnostic, Span};

use crate::arena::Handle;
use crate::ir::{Network, PlaceStrategy, Placement, PopCost, PopId, RateStats};
use crate::profile::MismatchProfile;
use crate::target::Target;
use crate::validate::NetworkInfo;

/// Configuration of one placement run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PlaceConfig {
    /// Seed; only breaks ties between neurons of exactly equal measured rate.
    pub seed: u64,
    /// Which algorithm.
    pub strategy: PlaceStrategy,
}

/// A measured rate in integer milli-hertz (rates are finite and ≥ 0 by profile loading).
pub(crate) fn milli_hz(rate_hz: f64) -> i64 {
    (rate_hz * 1000.0).round() as i64
}

/// Places `net` on `target` using the measured `profile`.
pub fn place(
    net: &Network,
    info: &NetworkInfo,
    target: &dyn Target,
    profile: &MismatchProfile,
    cfg: &PlaceConfig,
) -> Result<Placement, Vec<Diagnostic>> {
    let spec = target.spec();
    let phys_count = spec.neurons as usize;
    if profile.neurons.len() != phys_count {
        return Err(vec![Diagnostic::error(
            codes::E1020,
            format!(
                "the profile of `{}` has {} neurons but {} has {}",
                profile.chip,
                profile.neurons.len(),
                spec.name,
                spec.neurons
            ),
            Span::default(),
            "profile for another target",
        )]);
    }
    if info.neurons as usize != net.neurons.len() {
        return Err(vec![Diagnostic::error(
            codes::E1000,
            "internal: NetworkInfo does not belong to this network",
            Span::default(),
            "here",
        )]);
    }
    let mismatch = cfg.strategy == PlaceStrategy::Mismatch;
    let mut phys = vec![u32::MAX; net.neurons.len()];
    let mut taken = vec![false; phys_count];
    let mut errs = Vec::new();
    for (_, pop) in net.populations.iter() {
        let Some(pin) = pop.pin else { continue };
        for (i, n) in pop.neurons().enumerate() {
            let p = pin.first as usize + i;
            if p >= phys_count || taken[p] {
                // Validation rejects these; guard so a hand-made NetworkInfo cannot panic here.
                errs.push(Diagnostic::error(
                    codes::E1009,
                    format!("pin of `{}` is out of range or overlaps", pop.name),
                    pin.span,
                    "pin",
                ));
                break;
            }
            let np = &profile.neurons[p];
            if mismatch && !np.usable() {
                let why = if np.hot {
                    "hot (fires without input)"
                } else {
                    "dead (silent with input)"
                };
                errs.push(
                    Diagnostic::error(
                        codes::E1021,
                        format!(
                            "pin of `{}` covers physical neuron {p}, which is {why}",
                            pop.name
                        ),
                        pin.span,
                        format!("includes phys{p}"),
                    )
                    .with_note(format!(
                        "profile of chip `{}`; move the pin or drop it",
                        profile.chip
                    )),
                );
            }
            taken[p] = true;
            phys[n.index()] = p as u32;
        }
    }
    let free: Vec<u32> = (0..phys_count as u32)
        .filter(|&p| !taken[p as usize] && (!mismatch || profile.neurons[p as usize].usable()))
        .collect();
    let unpinned: Vec<PopId> = net
        .populations
        .iter()
        .filter(|(_, p)| p.pin.is_none() && !p.is_empty())
        .map(|(h, _)| h)
        .collect();
    let need: usize = unpinned
        .iter()
        .map(|&p| net.populations[p].len() as usize)
        .sum();
    if need > free.len() {
        errs.push(capacity_error(
            net,
            &unpinned,
            need,
            free.len(),
            phys_count,
            profile,
            mismatch,
        ));
    }
    if !errs.is_empty() {
        return Err(errs);
    }
    let chosen = if mismatch {
        mismatch::assign(net, &unpinned, &free, profile, cfg.seed)
    } else {
        naive(net, &unpinned, &free)
    };
    for (pop, physs) in chosen {
        for (n, p) in net.populations[pop].neurons().zip(physs) {
            phys[n.index()] = p;
        }
    }
    Ok(finish(net, phys, profile, cfg))
}

fn capacity_error(
    net: &Network,
    unpinned: &[PopId],
    need: usize,
    free: usize,
    total: usize,
    profile: &MismatchProfile,
    mismatch: bool,
) -> Diagnostic {
    let largest = unpinned
        .iter()
        .copied()
        .max_by_key(|&p| (net.populations[p].len(), std::cmp::Reverse(p)))
        .map(|p| &net.populations[p]);
    let span = largest.map_or(Span::default(), |p| p.span);
    let flagged = profile.neurons.iter().filter(|n| !n.usable()).count();
    let mut d = Diagnostic::error(
        codes::E1022,
        format!("{need} unpinned neurons do not fit in the {free} free neurons"),
        span,
        largest.map_or(String::new(), |p| {
            format!("`{}`: {} neurons (largest)", p.name, p.len())
        }),
    );
    if mismatch {
        d = d.with_note(format!(
            "{flagged} of {total} neurons of chip `{}` are hot or dead and are never used",
            profile.chip
        ));
    }
    d
}

/// First free neurons in physical order, populations in handle order.
fn naive(net: &Network, unpinned: &[PopId], free: &[u32]) -> Vec<(PopId, Vec<u32>)> {
    let mut next = free.iter().copied();
    unpinned
        .iter()
        .map(|&p| {
            (
                p,
                next.by_ref()
                    .take(net.populations[p].len() as usize)
                    .collect(),
            )
        })
        .collect()
}

/// Mean, population std and range of `rates` (Hz).
pub fn rate_stats(rates: &[f64]) -> RateStats {
    if rates.is_empty() {
        return RateStats::default();
    }
    let n = rates.len() as f64;
    let mean = rates.iter().sum::<f64>() / n;
    let var = rates.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / n;
    let (lo, hi) = rates
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &r| {
            (a.min(r), b.max(r))
        });
    RateStats {
        count: rates.len() as u32,
        mean,
        std: var.sqrt(),
        range: hi - lo,
    }
}

fn finish(
    net: &Network,
    phys: Vec<u32>,
    profile: &MismatchProfile,
    cfg: &PlaceConfig,
) -> Placement {
    let pops: Vec<PopCost> = net
        .populations
        .iter()
        .map(|(h, pop)| {
            let ps: Vec<usize> = pop.neurons().map(|n| phys[n.index()] as usize).collect();
            let rates: Vec<f64> = ps.iter().map(|&p| profile.neurons[p].rate_hz).collect();
            let stats = rate_stats(&rates);
            let ssd = rates.iter().map(|r| (r - stats.mean).powi(2)).sum();
            let flagged = ps.iter().filter(|&&p| !profile.neurons[p].usable()).count() as u32;
            PopCost {
                pop: h,
                stats,
                ssd,
                flagged,
            }
        })
        .collect();
    let objective = pops.iter().map(|c| c.ssd).sum();
    let usable: Vec<f64> = profile
        .neurons
        .iter()
        .filter(|n| n.usable())
        .map(|n| n.rate_hz)
        .collect();
    Placement {
        phys,
        strategy: cfg.strategy,
        seed: cfg.seed,
        pops,
        objective,
        chip: rate_stats(&usable),
    }
}
