//! Weight quantisation: every synapse gets one of the target's signed levels, and the level
//! currents (chip-global biases) are chosen to realise the requested real weights as closely as
//! possible.
//!
//! Units: a real weight is in multiples of the target's *unit weight*, the current of level 1
//! at the default level currents. The defaults are 1, 2, 3, 4 units (base = 1, branches 1 and 2),
//! so a program written in levels means the same as one written in reals `1.0 .. 4.0`.
//!
//! Level structure (ROLLS, `rolls-chip.md` §3.3): with `b` switchable branches a sign has `2^b`
//! levels; level `k` (1-based) carries `base + Σ w_j` over the bits `j` set in `k − 1`
//! (I1 = base, I2 = base + w0, I3 = base + w1, I4 = base + w0 + w1), all currents ≥ 0 and the
//! largest at most `TargetSpec::max_level_current`.
//!
//! Plastic synapses take no part: they have no level, their potentiated current is one
//! chip-wide value of its own ([`plastic_units`] gives it in unit weights).
//!
//! Per sign (excitatory and inhibitory static synapses separately):
//! - weights given as levels keep their level exactly;
//! - if no real weight has this sign, the currents are the defaults;
//! - otherwise minimise Σ (|w| − I_level)² over the real weights (level weights take part with
//!   their default current as the value they mean, so they keep their meaning). It is a
//!   1-D k-means with the level currents tied by the branch structure: for 4 levels and up to
//!   [`EXACT_MAX`] distinct values every assignment of sorted values to consecutive levels is
//!   tried (optimal assignments are contiguous in 1-D), each followed by a non-negative least
//!   squares fit of (base, w0, w1) and Lloyd polishing (re-assign to the nearest level, refit);
//!   beyond that, quantile starts are polished the same way. The best candidate wins; ties keep
//!   the first, so the result is deterministic.
//!
//! A real weight whose magnitude exceeds `max_level_current` is an error at its projection,
//! never clipped. Each projection gets a [`QuantReport`].
//!
//! Rounding is never silent: [`rounding_warnings`] gives a warning `W1032` at every
//! projection one of whose real weights is realised more than [`ROUNDING_WARN_REL`] (25 %)
//! off, naming the level chosen and the levels there are. Weights written as levels never warn:
//! the level is the program's own choice.

use std::collections::BTreeMap;

use snn_lang::codes;
use snn_lang::{Diagnostic, Label, Severity};

use crate::arena::Handle;
use crate::ir::{ArrayKind, LevelCurrents, Network, ProjectionId, QuantReport, Quantized, Weight};
use crate::target::Target;
use crate::validate::NetworkInfo;

/// Largest number of distinct real weights of one sign solved by exhaustive partitioning.
pub const EXACT_MAX: usize = 48;

/// Relative rounding error `|realised − requested| / |requested|` above which a projection
/// gets `W1032`. A quarter: with 4 levels per sign a weight halfway between two
/// default levels (e.g. 2.5 between 2 and 3) is at most 20 % off, so only weights the levels
/// cannot approach (more distinct magnitudes than levels, far apart) cross it.
pub const ROUNDING_WARN_REL: f64 = 0.25;

/// A value to be realised: magnitude, multiplicity, and a forced level index (0-based).
#[derive(Clone, Copy, Debug)]
struct Point {
    x: f64,
    n: f64,
    forced: Option<usize>,
}

/// Default currents for `b` branches: base 1, branch j = 2^j (levels 1, 2, 3, 4 for b = 2).
fn default_params(b: usize) -> Vec<f64> {
    std::iter::once(1.0)
        .chain((0..b).map(|j| f64::from(1u32 << j)))
        .collect()
}

fn level_current(p: &[f64], k: usize) -> f64 {
    p[0] + p[1..]
        .iter()
        .enumerate()
        .filter(|(j, _)| k & (1 << j) != 0)
        .map(|(_, w)| w)
        .sum::<f64>()
}

/// Solves the small dense system `a x = y` (Gaussian elimination, partial pivoting).
fn solve(mut a: Vec<Vec<f64>>, mut y: Vec<f64>) -> Option<Vec<f64>> {
    let n = y.len();
    for c in 0..n {
        let piv = (c..n).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[piv][c].abs() < 1e-12 {
            return None;
        }
        a.swap(c, piv);
        y.swap(c, piv);
        for r in c + 1..n {
            let f = a[r][c] / a[c][c];
            let (top, bottom) = a.split_at_mut(r);
            for (x, y) in bottom[0][c..n].iter_mut().zip(&top[c][c..n]) {
                *x -= f * y;
            }
            y[r] -= f * y[c];
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|k| a[r][k] * x[k]).sum();
        x[r] = (y[r] - s) / a[r][r];
    }
    Some(x)
}

/// Non-negative ridge least squares of the parameters for a fixed assignment, within `max`.
fn fit(points: &[Point], levels: &[usize], b: usize, max: f64) -> Vec<f64> {
    let np = b + 1;
    let prior = default_params(b);
    let total: f64 = points.iter().map(|p| p.n).sum();
    // A tiny pull towards the defaults fixes parameters no point determines (empty levels).
    let lambda = 1e-6 * total.max(1.0);
    let mut zero = vec![false; np];
    loop {
        let free: Vec<usize> = (0..np).filter(|&i| !zero[i]).collect();
        let mut a = vec![vec![0.0; free.len()]; free.len()];
        let mut y = vec![0.0; free.len()];
        for (pt, &k) in points.iter().zip(levels) {
            let row: Vec<f64> = free
                .iter()
                .map(|&i| {
                    if i == 0 || k & (1 << (i - 1)) != 0 {
                        1.0
                    } else {
                        0.0
                    }
                })
                .collect();
            for r in 0..free.len() {
                for c in 0..free.len() {
                    a[r][c] += pt.n * row[r] * row[c];
                }
                y[r] += pt.n * row[r] * pt.x;
            }
        }
        for (r, &i) in free.iter().enumerate() {
            a[r][r] += lambda;
            y[r] += lambda * prior[i];
        }
        let x = solve(a, y).unwrap_or_else(|| free.iter().map(|&i| prior[i]).collect());
        let mut p = vec![0.0; np];
        for (&i, v) in free.iter().zip(&x) {
            p[i] = *v;
        }
        match (0..np)
            .filter(|&i| !zero[i] && p[i] < 0.0)
            .min_by(|&i, &j| p[i].total_cmp(&p[j]))
        {
            Some(i) => zero[i] = true,
            None => {
                let top = level_current(&p, (1 << b) - 1);
                if top > max && top > 0.0 {
                    p.iter_mut().for_each(|v| *v *= max / top);
                }
                return p;
            }
        }
    }
}

fn nearest(p: &[f64], b: usize, x: f64) -> usize {
    (0..1usize << b)
        .min_by(|&i, &j| {
            (level_current(p, i) - x)
                .abs()
                .total_cmp(&(level_current(p, j) - x).abs())
        })
        .unwrap_or(0)
}

fn cost(points: &[Point], levels: &[usize], p: &[f64]) -> f64 {
    points
        .iter()
        .zip(levels)
        .map(|(pt, &k)| pt.n * (pt.x - level_current(p, k)).powi(2))
        .sum()
}

/// Lloyd polishing from a start assignment; returns (params, levels, cost).
fn polish(
    points: &[Point],
    mut levels: Vec<usize>,
    b: usize,
    max: f64,
) -> (Vec<f64>, Vec<usize>, f64) {
    let mut p = fit(points, &levels, b, max);
    let mut c = cost(points, &levels, &p);
    for _ in 0..20 {
        let next: Vec<usize> = points
            .iter()
            .zip(&levels)
            .map(|(pt, &k)| {
                pt.forced
                    .unwrap_or(if pt.n > 0.0 { nearest(&p, b, pt.x) } else { k })
            })
            .collect();
        let q = fit(points, &next, b, max);
        let c2 = cost(points, &next, &q);
        if c2 >= c - 1e-15 {
            break;
        }
        (p, levels, c) = (q, next, c2);
    }
    (p, levels, c)
}

/// Chooses currents for one sign. `points` are sorted by magnitude.
fn fit_sign(points: &[Point], b: usize, max: f64) -> Vec<f64> {
    if points.iter().all(|p| p.forced.is_some()) {
        return default_params(b);
    }
    let nl = 1usize << b;
    let reals: Vec<usize> = (0..points.len())
        .filter(|&i| points[i].forced.is_none())
        .collect();
    let m = reals.len();
    let mut starts: Vec<Vec<usize>> = Vec::new();
    let start_of = |groups: &[usize]| -> Vec<usize> {
        // groups[g] = first real index of level g + 1 (cut points).
        let mut lv: Vec<usize> = points.iter().map(|p| p.forced.unwrap_or(0)).collect();
        for (ri, &i) in reals.iter().enumerate() {
            lv[i] = groups.iter().filter(|&&g| g <= ri).count();
        }
        lv
    };
    if nl == 4 && m <= EXACT_MAX {
        for i in 0..=m {
            for j in i..=m {
                for k in j..=m {
                    starts.push(start_of(&[i, j, k]));
                }
            }
        }
    } else {
        for shift in 0..nl {
            let cuts: Vec<usize> = (1..nl).map(|g| ((g * m + shift) / nl).min(m)).collect();
            starts.push(start_of(&cuts));
        }
    }
    let mut best: Option<(Vec<f64>, f64)> = None;
    for s in starts {
        let (p, _, c) = polish(points, s, b, max);
        if best.as_ref().is_none_or(|(_, bc)| c < *bc - 1e-12) {
            best = Some((p, c));
        }
    }
    best.map_or_else(|| default_params(b), |(p, _)| p)
}

/// The potentiated weight of a plastic synapse of weight `w`, in unit weights: what the same
/// weight means on a static synapse, so a level `k` is the current of excitatory level `k` in
/// `exc` and a real weight is its magnitude. `None` for a level `exc` does not have.
pub fn plastic_units(w: Weight, exc: &LevelCurrents) -> Option<f64> {
    match w {
        Weight::Level(l) => exc
            .levels()
            .get(usize::from(l.unsigned_abs()).checked_sub(1)?)
            .copied(),
        Weight::Real(r) => Some(r.abs()),
    }
}

/// Quantises every static synapse of `net` for `target` (plastic synapses keep level 0).
pub fn quantise(
    net: &Network,
    info: &NetworkInfo,
    target: &dyn Target,
) -> Result<Quantized, Vec<Diagnostic>> {
    let spec = target.spec();
    let _ = info; // Only validated networks get here; the facts are not needed beyond that.
    let mut errs = Vec::new();
    let mut params = Vec::new();
    for inh in [false, true] {
        let nl = spec.levels(inh) as usize;
        if !nl.is_power_of_two() {
            errs.push(Diagnostic::error(
                codes::E1030,
                format!(
                    "{} has {nl} {} levels; quantisation needs a power of two (base + branches)",
                    spec.name,
                    if inh { "inhibitory" } else { "excitatory" }
                ),
                Default::default(),
                "target",
            ));
            params.push(Vec::new());
            continue;
        }
        let b = nl.trailing_zeros() as usize;
        // Distinct magnitudes with multiplicities, sorted: reals and forced levels separately.
        let mut real: BTreeMap<u64, f64> = BTreeMap::new();
        let mut forced: BTreeMap<usize, f64> = BTreeMap::new();
        let mut too_big: BTreeMap<ProjectionId, f64> = BTreeMap::new();
        for (_, s) in net.synapses.iter() {
            if s.weight.is_inhibitory() != inh || s.array == ArrayKind::Plastic {
                continue;
            }
            match s.weight {
                Weight::Level(l) => {
                    *forced
                        .entry(usize::from(l.unsigned_abs()).saturating_sub(1))
                        .or_default() += 1.0
                }
                Weight::Real(w) if w.abs() > spec.max_level_current => {
                    too_big.entry(s.projection).or_insert(w);
                }
                Weight::Real(w) => *real.entry(w.abs().to_bits()).or_default() += 1.0,
            }
        }
        for (proj, w) in too_big {
            let j = &net.projections[proj];
            errs.push(
                Diagnostic::error(
                    codes::E1031,
                    format!("weight {w} of `{}` is beyond the largest level current {} of {}", j.name, spec.max_level_current, spec.name),
                    j.span,
                    "weight out of range",
                )
                .with_note("weights are in unit weights (level 1 at default currents); scale the weights down"),
            );
        }
        let defaults = default_params(b);
        let mut points: Vec<Point> = real
            .iter()
            .map(|(&x, &n)| Point {
                x: f64::from_bits(x),
                n,
                forced: None,
            })
            .collect();
        points.extend(forced.iter().map(|(&k, &n)| Point {
            x: level_current(&defaults, k),
            n,
            forced: Some(k),
        }));
        points.sort_by(|a, b| a.x.total_cmp(&b.x));
        params.push(fit_sign(&points, b, spec.max_level_current));
    }
    if !errs.is_empty() {
        return Err(errs);
    }
    let to_currents = |p: &[f64]| LevelCurrents {
        base: p[0],
        branches: p[1..].to_vec(),
    };
    let (pe, pi) = (&params[0], &params[1]);
    let mut levels = vec![0i8; net.synapses.len()];
    let mut per: BTreeMap<ProjectionId, Acc> = BTreeMap::new();
    for (h, s) in net.synapses.iter() {
        if s.array == ArrayKind::Plastic {
            continue;
        }
        let inh = s.weight.is_inhibitory();
        let (p, b) = if inh {
            (pi, pi.len() - 1)
        } else {
            (pe, pe.len() - 1)
        };
        let (k, err, rel, req) = match s.weight {
            Weight::Level(l) => (
                usize::from(l.unsigned_abs()).saturating_sub(1),
                0.0,
                0.0,
                None,
            ),
            Weight::Real(w) => {
                let k = nearest(p, b, w.abs());
                let e = (level_current(p, k) - w.abs()).abs();
                (k, e, e / w.abs(), Some(w))
            }
        };
        let signed = (k as i8 + 1) * if inh { -1 } else { 1 };
        levels[h.index()] = signed;
        let acc = per.entry(s.projection).or_default();
        acc.synapses += 1;
        acc.max_abs = acc.max_abs.max(err);
        acc.max_rel = acc.max_rel.max(rel);
        if let Some(w) = req {
            acc.by_level.entry(signed).or_default().insert(w.to_bits());
        } else {
            acc.by_level.entry(signed).or_default();
        }
    }
    let reports = per
        .into_iter()
        .map(|(projection, a)| QuantReport {
            projection,
            synapses: a.synapses,
            levels_used: a.by_level.keys().copied().collect(),
            max_abs_error: a.max_abs,
            max_rel_error: a.max_rel,
            merged: a
                .by_level
                .values()
                .filter(|ws| ws.len() > 1)
                .map(|ws| ws.len() as u32)
                .sum(),
        })
        .collect();
    Ok(Quantized {
        levels,
        exc: to_currents(pe),
        inh: to_currents(pi),
        reports,
    })
}

/// The worst-rounded synapse of one projection: requested weight, signed level, realised
/// magnitude, relative error; and how many of its synapses are over the threshold.
struct Worst {
    weight: f64,
    level: i8,
    realised: f64,
    rel: f64,
    over: u32,
    synapses: u32,
}

/// One `W1032` warning per projection of `net` that has a real weight realised more
/// than `threshold` (relative) off by `q` (normally [`ROUNDING_WARN_REL`]), at the
/// projection's span, in projection order. Each names the worst weight, the level chosen for
/// it and its current, how many synapses of the projection are over the threshold, and the
/// currents of every level of that sign.
pub fn rounding_warnings(net: &Network, q: &Quantized, threshold: f64) -> Vec<Diagnostic> {
    let (exc, inh) = (q.exc.levels(), q.inh.levels());
    let mut per: BTreeMap<ProjectionId, Worst> = BTreeMap::new();
    for (h, s) in net.synapses.iter() {
        let Some(&level) = q
            .levels
            .get(h.index())
            .filter(|_| s.array != ArrayKind::Plastic)
        else {
            continue;
        };
        let w = per.entry(s.projection).or_insert(Worst {
            weight: 0.0,
            level,
            realised: 0.0,
            rel: 0.0,
            over: 0,
            synapses: 0,
        });
        w.synapses += 1;
        let Weight::Real(requested) = s.weight else {
            continue;
        };
        let currents = if level < 0 { &inh } else { &exc };
        let Some(&realised) = currents.get(usize::from(level.unsigned_abs()).wrapping_sub(1))
        else {
            continue;
        };
        let rel = (realised - requested.abs()).abs() / requested.abs();
        if rel > threshold {
            w.over += 1;
        }
        if rel > w.rel {
            (w.weight, w.level, w.realised, w.rel) = (requested, level, realised, rel);
        }
    }
    per.into_iter()
        .filter(|(_, w)| w.over > 0)
        .map(|(proj, w)| {
            let j = &net.projections[proj];
            let (sign, currents) = if w.level < 0 {
                ("inhibitory", &inh)
            } else {
                ("excitatory", &exc)
            };
            // Inhibitory currents are magnitudes; show them with the sign the program writes.
            let signed = if w.level < 0 { -1.0 } else { 1.0 };
            let list = currents
                .iter()
                .zip(1i8..)
                .map(|(c, k)| format!("{:+} = {:.2}", k * signed as i8, c * signed))
                .collect::<Vec<_>>()
                .join(", ");
            let pct = |x: f64| format!("{:.0} %", x * 100.0);
            let mut notes = Vec::new();
            if w.over > 1 {
                let of = if w.over == w.synapses {
                    format!("all {}", w.synapses)
                } else {
                    format!("{} of the {}", w.over, w.synapses)
                };
                notes.push(format!(
                    "{of} synapses of this projection are more than {} off",
                    pct(threshold)
                ));
            }
            notes.push(format!(
                "the {} {sign} levels, shared by every {sign} synapse and fitted to all requested \
                 weights, carry {list} unit weights",
                currents.len()
            ));
            notes.push(format!(
                "use weights near those levels (at most {} distinct magnitudes per sign), or \
                 write a level (`{:+}`) to choose one; {} is given above {} relative \
                 error",
                currents.len(),
                w.level,
                codes::W1032,
                pct(threshold)
            ));
            Diagnostic {
                code: codes::W1032.id,
                severity: Severity::Warning,
                message: format!(
                    "weight {} of `{}` is realised as level {:+} ({:.2} units), {} off",
                    w.weight,
                    j.name,
                    w.level,
                    w.realised * signed,
                    pct(w.rel)
                ),
                primary: Label::new(j.span, format!("rounded to level {:+}", w.level)),
                secondary: Vec::new(),
                notes,
            }
        })
        .collect()
}

#[derive(Default)]
struct Acc {
    synapses: u32,
    max_abs: f64,
    max_rel: f64,
    by_level: BTreeMap<i8, std::collections::BTreeSet<u64>>,
}
