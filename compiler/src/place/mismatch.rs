//! Mismatch-aware placement: choose, for every population, physical neurons of similar
//! measured rate, never using hot or dead ones.
//!
//! Objective: the sum over populations of the squared deviations of the chosen neurons' rates
//! from their population mean (Σ_p Σ_{i∈p} (r_i − r̄_p)²), i.e. size-weighted within-population
//! variance. This is the 1-D *capacitated* (fixed-size) k-means problem.
//!
//! Algorithm (deterministic):
//! 0. **Typical band.** Only the `n + n/4` usable neurons nearest the chip's median rate are
//!    candidates (`n` neurons to place). The objective alone does not care where a population
//!    sits in the rate distribution, and the populations placed last would get the tails, so
//!    the same population would run on typical neurons on one chip and on neurons 15 % slower
//!    on the next; the band keeps every population near the median on every chip.
//! 1. **Sort-and-window seeding.** Sort the usable neurons by rate. For each population, largest
//!    first, take the window of `k` consecutive free neurons (in sorted order) with the smallest
//!    sum of squared deviations; ties go to the window whose mean is closest to the median rate
//!    of the chip (a common target rate, so populations also agree with each other), then to the
//!    lowest. With prefix sums each window costs O(1): O(P · n) in all. In 1-D an optimal
//!    fixed-size cluster is a set of consecutive sorted points (Bellman's contiguity property
//!    used by the optimal 1-D k-means DP: Wang & Song, "Ckmeans.1d.dp", R Journal 3(2), 2011),
//!    so each window is optimal for its population given the neurons still free.
//! 2. **Exact assignment refinement** (targets with at most [`HUNGARIAN_MAX`] usable neurons):
//!    with the centres `c_p` of the current solution fixed, assign all logical neurons at once
//!    by the Hungarian method (Kuhn 1955; Munkres 1957; `pathfinding::kuhn_munkres_min`) on the
//!    integer cost (r_j − c_p)² (rates in mHz); then recompute the centres and repeat while the
//!    objective decreases (the alternation of capacitated k-means, Bradley, Bennett & Demiriz,
//!    "Constrained k-means clustering", MSR-TR-2000-65). Each round cannot increase the
//!    objective: the assignment is optimal for the old centres and the mean is optimal for the
//!    new assignment. Above [`HUNGARIAN_MAX`] the O(n³) step is replaced by an O(n log n)
//!    round of the same alternation restricted to simple moves: re-deal the chosen neurons in
//!    sorted order to the populations in centre order (optimal for a fixed set of neurons and
//!    fixed centres, by the exchange argument), then swap each population's farthest member
//!    for the nearest free neuron while that is closer; re-centre and repeat.
//!
//! Changes from the cited methods: sizes are fixed per population (not free cluster sizes), the
//! seeding is greedy (largest population first) instead of the DP, and the final answer is the
//! best of {refined seeding, in-order placement over usable neurons}, so it is never worse than
//! a naive placement that merely skips flagged neurons. Ties between equal rates are broken by a
//! hash of (seed, physical id): the seed changes which of several equal neurons is used, nothing
//! else. Within a population, logical neurons get the chosen physical neurons in ascending
//! physical order.

use pathfinding::kuhn_munkres::kuhn_munkres_min;
use pathfinding::matrix::Matrix;

use super::milli_hz;
use crate::ir::{Network, PopId};
use crate::profile::MismatchProfile;

/// Largest number of usable free neurons for which the Hungarian refinement runs.
pub const HUNGARIAN_MAX: usize = 512;

/// Refinement rounds at most (it usually converges in two or three).
const MAX_ROUNDS: usize = 8;

/// A usable free neuron.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
struct Cand {
    /// Measured rate, mHz.
    rate: i64,
    /// Seeded tie-break.
    key: u64,
    /// Physical id.
    phys: u32,
}

/// splitmix64 of (seed, id): a fixed, portable tie-break order.
fn mix(seed: u64, id: u32) -> u64 {
    let mut z = seed ^ (u64::from(id).wrapping_mul(0x9E37_79B9_7F4A_7C15));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Chooses physical neurons for the `unpinned` populations among `free` (usable, not pinned;
/// the caller checked there are enough). Returns each population's neurons in ascending order.
pub(crate) fn assign(
    net: &Network,
    unpinned: &[PopId],
    free: &[u32],
    profile: &MismatchProfile,
    seed: u64,
) -> Vec<(PopId, Vec<u32>)> {
    let mut cands: Vec<Cand> = free
        .iter()
        .map(|&p| Cand {
            rate: milli_hz(profile.neurons[p as usize].rate_hz),
            key: mix(seed, p),
            phys: p,
        })
        .collect();
    cands.sort_unstable();
    let sizes: Vec<usize> = unpinned
        .iter()
        .map(|&p| net.populations[p].len() as usize)
        .collect();
    let cands = typical_band(cands, sizes.iter().sum());
    // Solutions are index lists into `cands`, one per population (same order as `unpinned`).
    let mut best = seed_windows(&cands, &sizes);
    let mut best_cost = objective(&cands, &best);
    // The objective is a sum of squares: at zero (equal rates in every window, e.g. on the
    // ideal profile) no solution is strictly better, so the refinements could change nothing.
    if best_cost > 0.0 {
        let (refined, cost) = if cands.len() <= HUNGARIAN_MAX {
            refine(&cands, best.clone(), best_cost)
        } else {
            reblock(&cands, best.clone(), best_cost)
        };
        if cost < best_cost {
            (best, best_cost) = (refined, cost);
        }
        let in_order = in_physical_order(&cands, &sizes);
        if objective(&cands, &in_order) < best_cost {
            best = in_order;
        }
    }
    unpinned
        .iter()
        .zip(best)
        .map(|(&p, idx)| {
            let mut ps: Vec<u32> = idx.iter().map(|&i| cands[i].phys).collect();
            ps.sort_unstable();
            (p, ps)
        })
        .collect()
}

/// Step 0: keep the `needed + needed / 4` usable neurons nearest the chip's median rate (a
/// window of the sorted candidates centred on the median; all of them if there are fewer).
/// Without it, the populations placed last get the tightest windows left, which lie in the
/// tails of the rate distribution, so the same population runs on typical neurons on one chip
/// and on neurons 15 % slower on the next. The quarter of slack leaves room for tight groups.
fn typical_band(cands: Vec<Cand>, needed: usize) -> Vec<Cand> {
    let m = needed.saturating_add(needed / 4);
    if m >= cands.len() {
        return cands;
    }
    let start = (cands.len() / 2).saturating_sub(m / 2).min(cands.len() - m);
    cands[start..start + m].to_vec()
}

/// k · SSD of a set of rates: k·Σr² − (Σr)², exact in i128.
fn k_ssd(k: i128, s1: i128, s2: i128) -> i128 {
    k * s2 - s1 * s1
}

/// Σ_p SSD_p in mHz² (as f64; only compared between solutions).
fn objective(cands: &[Cand], sol: &[Vec<usize>]) -> f64 {
    sol.iter()
        .filter(|idx| !idx.is_empty())
        .map(|idx| {
            let (s1, s2) = idx.iter().fold((0i128, 0i128), |(a, b), &i| {
                let r = i128::from(cands[i].rate);
                (a + r, b + r * r)
            });
            k_ssd(idx.len() as i128, s1, s2) as f64 / idx.len() as f64
        })
        .sum()
}

/// Step 1: greedy windows, largest population first.
fn seed_windows(cands: &[Cand], sizes: &[usize]) -> Vec<Vec<usize>> {
    let target = i128::from(cands.get(cands.len() / 2).map_or(0, |c| c.rate));
    let mut order: Vec<usize> = (0..sizes.len()).collect();
    order.sort_by_key(|&i| (std::cmp::Reverse(sizes[i]), i));
    let mut remaining: Vec<usize> = (0..cands.len()).collect();
    let mut sol = vec![Vec::new(); sizes.len()];
    let mut s1 = Vec::with_capacity(cands.len() + 1);
    let mut s2 = Vec::with_capacity(cands.len() + 1);
    for &pi in &order {
        let k = sizes[pi];
        if k == 0 || k > remaining.len() {
            continue;
        }
        s1.clear();
        s2.clear();
        s1.push(0i128);
        s2.push(0i128);
        for &i in &remaining {
            let r = i128::from(cands[i].rate);
            s1.push(s1[s1.len() - 1] + r);
            s2.push(s2[s2.len() - 1] + r * r);
        }
        let ki = k as i128;
        let key = |start: usize| {
            let a = s1[start + k] - s1[start];
            let b = s2[start + k] - s2[start];
            (k_ssd(ki, a, b), (a - ki * target).abs())
        };
        let best = (0..=remaining.len() - k)
            .min_by_key(|&s| (key(s), s))
            .unwrap_or(0);
        sol[pi] = remaining.drain(best..best + k).collect();
    }
    sol
}

/// The first usable neurons in physical order (the fallback candidate).
fn in_physical_order(cands: &[Cand], sizes: &[usize]) -> Vec<Vec<usize>> {
    let mut by_phys: Vec<usize> = (0..cands.len()).collect();
    by_phys.sort_by_key(|&i| cands[i].phys);
    let mut next = by_phys.into_iter();
    sizes
        .iter()
        .map(|&k| next.by_ref().take(k).collect())
        .collect()
}

/// Step 2: alternate exact assignment to fixed centres and re-centring.
fn refine(cands: &[Cand], mut sol: Vec<Vec<usize>>, mut cost: f64) -> (Vec<Vec<usize>>, f64) {
    let rows: Vec<usize> = sol
        .iter()
        .enumerate()
        .flat_map(|(p, idx)| std::iter::repeat_n(p, idx.len()))
        .collect();
    if rows.is_empty() || rows.len() > cands.len() {
        return (sol, cost);
    }
    for _ in 0..MAX_ROUNDS {
        let centres: Vec<i64> = sol
            .iter()
            .map(|idx| {
                let s: i128 = idx.iter().map(|&i| i128::from(cands[i].rate)).sum();
                (s / (idx.len().max(1) as i128)) as i64
            })
            .collect();
        let m = Matrix::from_fn(rows.len(), cands.len(), |(r, c)| {
            // Clamp at 4 kHz of deviation so sums of 512 costs stay far inside i64.
            let d = (cands[c].rate - centres[rows[r]]).clamp(-4_000_000, 4_000_000);
            d * d
        });
        let (_, cols) = kuhn_munkres_min(&m);
        let mut next = vec![Vec::new(); sol.len()];
        for (r, &c) in cols.iter().enumerate() {
            next[rows[r]].push(c);
        }
        let next_cost = objective(cands, &next);
        if next_cost >= cost {
            break;
        }
        (sol, cost) = (next, next_cost);
    }
    (sol, cost)
}

/// Mean rate of a population's members (mHz, f64: only used to order and compare).
fn centre(cands: &[Cand], idx: &[usize]) -> f64 {
    idx.iter().map(|&i| cands[i].rate as f64).sum::<f64>() / idx.len().max(1) as f64
}

/// Step 2 for large targets, O(n log n) per round: with the centres fixed, (a) re-deal the
/// chosen neurons in sorted order to the populations in centre order, consecutive blocks
/// (optimal for a fixed set and fixed centres: any crossing pair can be swapped without loss),
/// then (b) replace a population's member farthest from its centre by the free neuron nearest
/// to it while that is closer; re-centre and repeat while the objective decreases.
fn reblock(cands: &[Cand], mut sol: Vec<Vec<usize>>, mut cost: f64) -> (Vec<Vec<usize>>, f64) {
    for _ in 0..MAX_ROUNDS {
        let centres: Vec<f64> = sol.iter().map(|idx| centre(cands, idx)).collect();
        let mut order: Vec<usize> = (0..sol.len()).filter(|&p| !sol[p].is_empty()).collect();
        order.sort_by(|&a, &b| centres[a].total_cmp(&centres[b]).then(a.cmp(&b)));
        let mut chosen: Vec<usize> = sol.iter().flatten().copied().collect();
        // `cands` is sorted by rate, so index order is rate order.
        chosen.sort_unstable();
        let mut next = vec![Vec::new(); sol.len()];
        let mut it = chosen.into_iter();
        for &p in &order {
            next[p] = it.by_ref().take(sol[p].len()).collect();
        }
        let mut used = vec![false; cands.len()];
        next.iter().flatten().for_each(|&i| used[i] = true);
        let mut free: std::collections::BTreeSet<usize> =
            (0..cands.len()).filter(|&i| !used[i]).collect();
        for &p in &order {
            let c = centres[p];
            let members = &mut next[p];
            members.sort_unstable();
            loop {
                // Farthest member: one of the two extremes of the sorted members.
                let (lo, hi) = (members[0], members[members.len() - 1]);
                let d = |i: usize| (cands[i].rate as f64 - c).abs();
                let (far_pos, far) = if d(lo) >= d(hi) {
                    (0, lo)
                } else {
                    (members.len() - 1, hi)
                };
                let split = cands.partition_point(|x| (x.rate as f64) < c);
                let below = free.range(..split).next_back().copied();
                let above = free.range(split..).next().copied();
                let near = match (below, above) {
                    (Some(a), Some(b)) => Some(if d(a) <= d(b) { a } else { b }),
                    (a, b) => a.or(b),
                };
                match near {
                    Some(f) if d(f) < d(far) => {
                        free.remove(&f);
                        free.insert(far);
                        members.remove(far_pos);
                        let at = members.partition_point(|&m| m < f);
                        members.insert(at, f);
                    }
                    _ => break,
                }
            }
        }
        let next_cost = objective(cands, &next);
        if next_cost >= cost {
            break;
        }
        (sol, cost) = (next, next_cost);
    }
    (sol, cost)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cands(profile: &MismatchProfile) -> Vec<Cand> {
        let mut c: Vec<Cand> = (0..profile.neurons.len() as u32)
            .filter(|&p| profile.neurons[p as usize].usable())
            .map(|p| Cand {
                rate: milli_hz(profile.neurons[p as usize].rate_hz),
                key: mix(0, p),
                phys: p,
            })
            .collect();
        c.sort_unstable();
        c
    }

    fn is_partial_permutation(sol: &[Vec<usize>], sizes: &[usize]) -> bool {
        let mut all: Vec<usize> = sol.iter().flatten().copied().collect();
        let n = all.len();
        all.sort_unstable();
        all.dedup();
        all.len() == n && sol.iter().zip(sizes).all(|(s, &k)| s.len() == k)
    }

    #[test]
    fn reblock_and_hungarian_never_worsen_the_seeding() {
        for seed in 0..6 {
            let profile = MismatchProfile::synthetic("t", 1024, 95.0, 0.12, 5, 5, seed);
            let c = cands(&profile);
            let sizes: Vec<usize> = [300, 7, 120, 3, 64, 25, 200, 1, 50].to_vec();
            let s = seed_windows(&c, &sizes);
            let cost = objective(&c, &s);
            let (r, rc) = reblock(&c, s.clone(), cost);
            assert!(
                rc <= cost && is_partial_permutation(&r, &sizes),
                "seed {seed}: {rc} > {cost}"
            );
            let small: Vec<Cand> = c[..400].to_vec();
            let sizes = [120, 30, 5, 5, 60];
            let s = seed_windows(&small, &sizes);
            let cost = objective(&small, &s);
            let (h, hc) = refine(&small, s, cost);
            assert!(hc <= cost && is_partial_permutation(&h, &sizes));
        }
    }

    #[test]
    fn windows_are_tight_and_near_the_median() {
        // Rates 0, 1, ..., 9 Hz and one population of 3: every window has the same spread, the
        // tie goes to the window whose mean is closest to the median (5 Hz): 4, 5, 6.
        let c: Vec<Cand> = (0..10)
            .map(|i| Cand {
                rate: i * 1000,
                key: 0,
                phys: i as u32,
            })
            .collect();
        let s = seed_windows(&c, &[3]);
        assert_eq!(s, [vec![4, 5, 6]]);
    }
}
