//! The fast soma solvers of [`NeuronState`] (method and measured errors in
//! `docs/emulator.md`).
//!
//! Between breakpoints (pulse starts and ends, recurrent arrivals, window caps) the synaptic
//! drive is constant, so the DPIs are exact exponentials and the soma sees their exact mean
//! over the step. The soma equation `τ(1 + I_th/u) du/dt = A(x) − B(x) x` (u = I_mem + I_0,
//! teili `i_model_template`) is then solved
//! * **exactly** where the positive feedback `I_a` is constant, i.e. more than 12 I_anorm
//!   below or above I_ath (`I_a` = 0 or I_again to 6e-6): the equation is separable, time to
//!   any level (threshold, floor, regime boundary) is explicit and `u(h)` one Newton solve;
//! * by an adaptive **Dormand–Prince 5(4)** step (Dormand & Prince 1980) in the transition
//!   region around I_ath, where `I_a` is the sigmoid, and in the rare degenerate cases.
//!
//! Steps are any whole number of ticks up to 128 (`2^(LEVELS−1)`); decays use `e^{−m DT/τ}`
//! as a power of the one-tick decay.

use snn_rolls::circuit::{I_0, I_ANORM};

use super::fastmath::Tables;
use super::{AHP, DT, FastTol, LEVELS, NeuronConsts, NeuronState};

/// Dormand–Prince 5(4) tableau (the stages of an autonomous scalar ODE need no c_i).
const A2: [f64; 1] = [1.0 / 5.0];
const A3: [f64; 2] = [3.0 / 40.0, 9.0 / 40.0];
const A4: [f64; 3] = [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0];
const A5: [f64; 4] = [
    19372.0 / 6561.0,
    -25360.0 / 2187.0,
    64448.0 / 6561.0,
    -212.0 / 729.0,
];
const A6: [f64; 5] = [
    9017.0 / 3168.0,
    -355.0 / 33.0,
    46732.0 / 5247.0,
    49.0 / 176.0,
    -5103.0 / 18656.0,
];
/// Fifth-order weights (k2 has weight 0).
const B5: [f64; 6] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
];
/// Fifth minus fourth order weights, k1..k7.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

/// Sigmoid table: `1/(1 + e^{−s})` at `s = −SIG_HALF + k/SIG_RES`, k = 0..=2 SIG_HALF SIG_RES.
const SIG_HALF: f64 = 32.0;
/// Table points per unit of `s`.
const SIG_RES: f64 = 128.0;
/// Points of the sigmoid table.
const SIG_N: usize = (2.0 * SIG_HALF * SIG_RES) as usize + 1;

/// The logistic function `1/(1 + e^{−s})` for the transition solver: linear interpolation in
/// a table of spacing 1/128 on [−32, 32] (interpolation error ≤ d²/8 · max|σ''| = 7.4e-7,
/// tested), the exact formula outside it. The band is ±12, but the solver's stages overshoot
/// it, so the table reaches well beyond. In the tails σ'' is tiny, so there the table is
/// within ≈ 1e-12 of the formula.
#[inline]
pub fn sigmoid(s: f64) -> f64 {
    sigmoid_in(sigmoid_table(), s)
}

/// [`sigmoid`] with the table at hand (the transition solver fetches it once per step).
/// The table is a fixed-size array, so the bound test is one compare with a constant.
#[inline]
fn sigmoid_in(tab: &[f64; SIG_N], s: f64) -> f64 {
    let pos = (s + SIG_HALF) * SIG_RES;
    if pos >= 0.0 {
        // Through i64: one truncating conversion (`as usize` of an f64 costs a range fix-up).
        let k = pos as i64 as usize;
        if k < SIG_N - 1 {
            let (a, b) = (tab[k], tab[k + 1]);
            return a + (pos - k as f64) * (b - a);
        }
    }
    logistic_exact(s)
}

/// `1/(1 + e^{−s})` with `std`'s `exp`: [`sigmoid_in`] outside its table. Out of line and
/// cold on purpose: `exp` is a pure intrinsic, so inlined, the compiler would hoist the
/// transition solver's first-stage sigmoid out of its attempt loop and evaluate the `exp`
/// on every [`NeuronState::step_dp`] call, although the table covers nearly all of them.
#[cold]
#[inline(never)]
fn logistic_exact(s: f64) -> f64 {
    1.0 / (1.0 + (-s).exp())
}

fn sigmoid_table() -> &'static [f64; SIG_N] {
    static TAB: std::sync::OnceLock<[f64; SIG_N]> = std::sync::OnceLock::new();
    TAB.get_or_init(|| {
        let mut tab = [0.0; SIG_N];
        for (k, t) in tab.iter_mut().enumerate() {
            *t = 1.0 / (1.0 + (SIG_HALF - k as f64 / SIG_RES).exp());
        }
        tab
    })
}

/// Half-width of the transition band `I_ath ± BAND · I_anorm`, where the transition solver
/// runs (outside it the positive feedback is constant and the exact solver runs).
const BAND: f64 = 12.0;

/// Bins of one I_anorm across the transition band, for the transition solver's step memory.
pub(super) const DP_BINS: usize = 2 * BAND as usize;

/// The step-size factor `0.9 (scale/err)^{1/5}` clamped to [0.2, 2] (5 for a zero error).
/// The fifth root is the exponent-bits estimate `2^{log2(r)/5}` (the bits of an f64 are an
/// affine function of log2 of its value, to ±0.09 in log2; relative error of the root up to
/// 6 %) refined by one Newton step for `y⁵ = r` (below 0.7 %, tested): a step-size heuristic
/// needs no more, and it takes far fewer instructions than `powf`.
#[inline]
pub(super) fn step_factor(scale: f64, err: f64) -> f64 {
    if err <= 0.0 {
        return 5.0;
    }
    let r = scale / err;
    // Outside [(0.2/0.9)^5, (2/0.9)^5] the factor is clamped anyway (and the bits trick
    // would need guards for subnormals and infinities).
    if r >= 54.2 {
        return 2.0;
    }
    if r <= 5.42e-4 {
        return 0.2;
    }
    const ONE: i64 = 1023 << 52;
    let y = f64::from_bits(((r.to_bits() as i64 - ONE) / 5 + ONE) as u64);
    let y2 = y * y;
    let y = 0.2 * (4.0 * y + r / (y2 * y2));
    (0.9 * y).clamp(0.2, 2.0)
}

impl NeuronState {
    /// Decay factors `e^{−m DT/τ}` of the five DPIs and the adaptation over `m` ticks, and
    /// the mean soma input and adaptation over that step (exact for the constant drive
    /// between breakpoints: the mean of a unit exponential excess is `(1 − e)/(m DT/τ)`).
    // Always inlined: a call (register saves, the arrays returned through memory) is a
    // large part of its cost, and it runs once per soma step attempt.
    #[inline(always)]
    fn step_means(&self, c: &NeuronConsts, m: u64) -> ([f64; 6], f64, f64) {
        let mut e = [1.0; 6];
        let mut ex = [I_0; 5];
        let inv_m = 1.0 / m as f64;
        let mut bits = self.live;
        while bits != 0 {
            let j = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            let d = &self.dpi[j];
            e[j] = c.decay_pow(j, m);
            let inf = c.gain[j] * d.drive;
            ex[j] = (inf + (d.i - inf) * (1.0 - e[j]) * inv_m * c.inv_z1[j]).max(I_0);
        }
        let mut ahp = 0.0;
        if self.ahp > 0.0 {
            e[AHP] = c.decay_pow(AHP, m);
            ahp = self.ahp * (1.0 - e[AHP]) * inv_m * c.inv_z1[AHP];
        }
        (e, self.iin(c, &ex), ahp)
    }

    /// Apply the decay factors of [`Self::step_means`] (constant drive over the step).
    #[inline]
    fn linear_by(&mut self, c: &NeuronConsts, e: &[f64; 6]) {
        let mut bits = self.live;
        while bits != 0 {
            let j = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            let d = &mut self.dpi[j];
            let inf = c.gain[j] * d.drive;
            d.i = (inf + (d.i - inf) * e[j]).max(I_0);
            if d.idle() {
                self.live &= !(1 << j);
            }
        }
        self.ahp *= e[AHP];
        if self.ahp < 1e-18 {
            self.ahp = 0.0;
        }
    }

    /// The exact soma step where the positive feedback is constant (`I_a` = 0 below
    /// `I_ath − 12 I_anorm`, `I_a = I_again` above `I_ath + 12 I_anorm`; the sigmoid differs
    /// from these by < 6e-6 I_again there). With the input frozen at its exact mean over the
    /// step the soma ODE `τ(1 + I_th/u) du/dt = D − B u` (u = I_mem + I_0, D = A + B I_0) is
    /// separable: with `u∞ = D/B`, `P = I_th/u∞`, `w = −ln((u∞ − u)/(u∞ − u0))`,
    /// `B t/τ = (1 + P) w + P ln(u/u0)`. The time to reach a level is explicit (threshold
    /// crossing, the floor, regime boundaries) and `u(h)` is one safeguarded Newton solve in
    /// `w` (`f'(w) = 1 + I_th/u > 0`). The step is `m ≤ 128` ticks, any length (no power-of-two
    /// ladder up to a breakpoint). Returns `None` (use the adaptive midpoint step) in the
    /// transition region around `I_ath`, when the step would leave the regime within one tick,
    /// or in degenerate cases (`u∞ ≈ 0`, no convergence).
    pub(super) fn step_exact(&mut self, c: &NeuronConsts, room: u64) -> Option<Option<u64>> {
        let x0 = self.i_mem;
        let lo = c.i_ath - BAND * I_ANORM;
        let hi = c.i_ath + BAND * I_ANORM;
        let ia = if x0 <= lo {
            0.0
        } else if x0 >= hi {
            c.i_again
        } else {
            return None;
        };
        if self.floor_pinned(c, room) {
            // Held at the floor up to the next breakpoint, however far: one step.
            self.hold_floor(c, room);
            return Some(None);
        }
        let leak = self.leak;
        let (g, inv_it, tau) = (c.gain_soma[leak], c.inv_i_tau[leak], c.tau[leak]);
        // Inline `exp`/`ln` (rounding-level differences from `std`, see `fastmath`).
        let fm = super::fastmath::tables();
        let mut m = room.min(1 << (LEVELS - 1));
        let mut cut = false;
        loop {
            let (e, iin, ahp) = self.step_means(c, m);
            let a = g * (iin + I_0 + ia - ahp) - c.i_th;
            let b = 1.0 + (ahp - ia) * inv_it;
            if b.abs() < 1e-6 {
                return None;
            }
            let u0 = x0 + I_0;
            let uinf = (a + b * I_0) / b;
            if uinf.abs() < 0.5 * I_0 {
                return None;
            }
            let p = c.i_th / uinf;
            let q = 1.0 + p;
            let d0 = uinf - u0;
            let h = m as f64 * DT;
            let floor_u = 2.0 * I_0;
            // At the floor and pushed down: the reference's clamp holds it there exactly.
            if ia == 0.0 && uinf <= u0 && x0 <= I_0 {
                self.steps += 1;
                self.linear_by(c, &e);
                self.t += m;
                self.retire(self.t);
                self.i_mem = I_0;
                self.in_dp = false;
                return Some(None);
            }
            // Time to reach level u (infinite if the trajectory never gets there).
            let time_to = |u: f64| {
                let r = (uinf - u) / d0;
                if r.is_nan() || r <= 0.0 || u <= 0.0 {
                    return f64::INFINITY;
                }
                let tt = tau / b * (q * -fm.ln(r) + p * fm.ln(u / u0));
                if tt >= 0.0 { tt } else { f64::INFINITY }
            };
            let x_new = if ia == 0.0 && uinf < floor_u && time_to(floor_u) <= h {
                I_0
            } else if d0.abs() <= 1e-12 * uinf.abs() {
                x0
            } else {
                let u_end = newton_u(fm, c.i_th, u0, uinf, b * h / tau)?;
                (u_end - I_0).max(I_0)
            };
            // The trajectory is monotone: it crossed a level inside the step iff it ends past it.
            if ia > 0.0 && x_new > c.i_spkthr {
                let ts = time_to(c.i_spkthr + I_0).min(h);
                self.steps += 1;
                let spike = self.t + ((ts / DT - 1e-9).ceil().max(1.0) as u64).min(m);
                self.spike_at(c, spike);
                return Some(Some(spike));
            }
            let crossed = if ia == 0.0 { x_new > lo } else { x_new < hi };
            if crossed {
                // Leaves the regime inside the step: end the step on the last tick before.
                // A step already cut does not use the time to the boundary: two `ln` fewer.
                let fit = if cut {
                    0
                } else {
                    let ub = if ia == 0.0 { lo } else { hi } + I_0;
                    (time_to(ub).min(h) / DT).floor() as u64
                };
                if cut || fit == 0 || fit >= m {
                    // Within the slack of the frozen mean, accept the state; else hand over.
                    let slack = if ia == 0.0 {
                        x_new <= lo + 2.0 * I_ANORM
                    } else {
                        x_new >= hi - 2.0 * I_ANORM
                    };
                    if !slack {
                        return None;
                    }
                } else {
                    m = fit;
                    cut = true;
                    continue;
                }
            }
            self.steps += 1;
            self.in_dp = false;
            self.linear_by(c, &e);
            self.t += m;
            self.retire(self.t);
            self.i_mem = x_new;
            return Some(None);
        }
    }

    /// The floor step of [`Self::step_exact`]: the soma held at the floor for `room` ticks.
    /// Out of line with [`Self::spike_at`]: the exact solver's frame then saves fewer
    /// registers (the linear steps and the calcium `exp` of the spike need their own).
    #[inline(never)]
    fn hold_floor(&mut self, c: &NeuronConsts, room: u64) {
        self.steps += 1;
        self.linear_to(c, room);
        self.t += room;
        self.retire(self.t);
        self.in_dp = false;
    }

    /// The spike step of [`Self::step_exact`]: the linear integrators to the spike tick
    /// `spike`, then the spike.
    #[inline(never)]
    fn spike_at(&mut self, c: &NeuronConsts, spike: u64) {
        self.linear_to(c, spike - self.t);
        self.t = spike;
        self.retire(spike);
        self.on_spike(c, spike);
        self.in_dp = false;
    }

    /// [`Self::on_spike`] out of line for the transition solver (the calcium `exp` and the
    /// refractory bookkeeping stay out of its frame).
    #[inline(never)]
    fn fire(&mut self, c: &NeuronConsts, t: u64) {
        self.on_spike(c, t);
    }

    /// u and ln(u/u0) at `w − dw` from their values `up`, `lp` at `w`, by series instead of
    /// `exp` and `ln` when the correction is small (`u(w) = u∞ − d0 e^{−w}`, so
    /// `u(w − dw) − u(w) = −(u∞ − u(w)) (e^{dw} − 1)`): `expm1` and `ln_1p` to the fifth
    /// order: for |dw| and |δu/u| under 0.03 the errors are below dw⁶/720 ≈ 1e-12 (of u∞ − u,
    /// in u) and (δu/u)⁶/6 ≈ 1.3e-10 (absolute, in the log), far inside the Newton stop's
    /// 1e-8. `None` if either is larger.
    #[inline]
    fn near(uinf: f64, up: f64, lp: f64, dw: f64) -> Option<(f64, f64)> {
        const SMALL: f64 = 0.03;
        if dw.abs() >= SMALL {
            return None;
        }
        let em1 = dw * (1.0 + dw * (0.5 + dw * (1.0 / 6.0 + dw * (1.0 / 24.0 + dw / 120.0))));
        let du = -(uinf - up) * em1;
        let r = du / up;
        if r.abs() >= SMALL {
            return None;
        }
        let l1p = r * (1.0 - r * (0.5 - r * (1.0 / 3.0 - r * (0.25 - r * 0.2))));
        Some((up + du, lp + l1p))
    }

    /// True if the soma is at the floor and provably stays there for the next `h` ticks,
    /// up to which there is no breakpoint: not refractory, and even with every excitatory DPI
    /// at the larger and every inhibitory one at the smaller end of its exponential over the
    /// `h` ticks (each moves monotonically towards its drive level between breakpoints) and
    /// no adaptation, the drive at the floor is ≤ 0.
    pub(crate) fn floor_pinned(&self, c: &NeuronConsts, h: u64) -> bool {
        if self.i_mem > I_0 || self.t < self.free {
            return false;
        }
        self.pinned_now(c, h, false)
    }

    /// [`Self::pinned_bound`] with no pulses to come (`extra` = 0). True at once, without the
    /// decay powers, if no excitatory DPI is live and the rest is stable on this leak
    /// (`NeuronConsts::rest_stable`): then the bound gives true as well, in floating point
    /// too. Every excitatory term of its sum is `I_0 − I_0 = 0`, the inhibitory ones are
    /// `≥ 0` and subtracted, so the sum is `≤ 0` and the input `≤ (I_0 + i_dc).max(I_0)`,
    /// the rest's; the drive `g (iin + I_0 + ia) − I_th − (1 − ia/I_τ) I_0` is computed in
    /// the same operations as the rest test's `A − B I_0` (no adaptation) and rounding is
    /// monotone, so it is `≤` the rest's, which is `≤ 0`.
    #[inline]
    pub(crate) fn pinned_now(&self, c: &NeuronConsts, h: u64, ends_inside: bool) -> bool {
        /// The excitatory DPIs (0 non-plastic, 2 plastic, 3 virtual).
        const EXC: u8 = 0b0_1101;
        (self.live & EXC == 0 && c.rest_stable[self.leak])
            || self.pinned_bound(c, h, ends_inside, &[0.0; 5])
    }

    /// The drive at the floor is ≤ 0 for the next `h` ticks with the DPIs bounded from the
    /// state now: an excitatory DPI by the larger end of its exponential under its present
    /// drive (pulse ends only lower it), plus `extra[j]`, a bound of the pulses still to
    /// come; an inhibitory one by the smaller end of its exponential, or, if pulses may end
    /// inside (`ends_inside`), by its value decayed for `h` ticks with no drive (drive only
    /// adds); no adaptation (it only inhibits). Inlined: its callers are few, and with the
    /// call gone the zero `extra` of two of them folds away.
    #[inline(always)]
    pub(crate) fn pinned_bound(
        &self,
        c: &NeuronConsts,
        h: u64,
        ends_inside: bool,
        extra: &[f64; 5],
    ) -> bool {
        let mut ex = [I_0; 5];
        for (j, e) in extra.iter().enumerate() {
            ex[j] += e;
        }
        let mut bits = self.live;
        while bits != 0 {
            let j = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            let d = &self.dpi[j];
            let inf = c.gain[j] * d.drive;
            let p = c.decay_pow(j, h);
            ex[j] = if j == 1 || j == 4 {
                if ends_inside {
                    d.i * p
                } else {
                    d.i.min(inf + (d.i - inf) * p)
                }
                .max(I_0)
            } else {
                d.i.max(inf + (d.i - inf) * p).max(I_0) + extra[j]
            };
        }
        // `A − B I_0` of `NeuronConsts::coeffs` at the floor with no adaptation.
        let (g, inv_it) = (c.gain_soma[self.leak], c.inv_i_tau[self.leak]);
        let a = g * (self.iin(c, &ex) + I_0 + c.ia_floor) - c.i_th;
        a - (1.0 - c.ia_floor * inv_it) * I_0 <= 0.0
    }

    /// One adaptive Dormand–Prince 5(4) step of at most `room` ticks (and at most 128), the
    /// input frozen at its exact mean over the step. The local error estimate (5th minus 4th
    /// order) must stay below `rtol·|x| + atol`; a rejected step shrinks by the usual
    /// `0.9 (tol/err)^{1/5}` rule ([`step_factor`]). A step that would cross the spike
    /// threshold is shortened until it does not (or is one tick), so the crossing itself is
    /// found by the exact solver above I_ath.
    ///
    /// The first attempt's length: at the entry of a passage the first accepted step of the
    /// previous passage (`dp_entry`); inside a passage the step last accepted from the same
    /// bin of the band (`dp_mem`, bins of I_anorm), else the `0.9 (tol/err)^{1/5}` rule's
    /// proposal kept in [`NeuronState::level`]. The rule assumes an error ∝ h⁵, which does
    /// not hold here: the sigmoid's knee is a feature of fixed width in I_mem that the soma
    /// crosses at 2-7 pA per tick, so the error of a step grows far faster than h⁵ while its
    /// end approaches the knee (the estimate rises from 1e-3 to 2 tol between 10 and 22 ticks
    /// from 5.7 I_anorm below I_ath) and then saturates once the step spans it (the estimate
    /// stays ≈ 1 tol from 22 to 60 ticks from I_ath). A step grown by the rule after a
    /// short one is rejected two or three times in a row (37 % of the attempts were
    /// rejections). Firing is nearly periodic, so the passages repeat: the remembered length
    /// of the same bin is accepted most of the time; an accepted first attempt probes 1/8
    /// longer next time, a rejection stores the length finally accepted. The acceptance test
    /// is unchanged, so this only picks other step lengths under the same tolerance.
    pub(super) fn step_dp(&mut self, c: &NeuronConsts, room: u64, tol: &FastTol) -> Option<u64> {
        let mmax = room.min(1 << (LEVELS - 1));
        let entry = !self.in_dp;
        let leak = self.leak;
        let x0 = self.i_mem;
        // Bin of the band the step starts in (a start just outside the band, where the exact
        // solver handed over, counts to the edge bin).
        let bin = (((x0 - c.i_ath) * (1.0 / I_ANORM) + BAND).max(0.0) as usize).min(DP_BINS - 1);
        let start = match self.dp_mem[bin] {
            _ if entry => self.dp_entry,
            0 => self.level as u64,
            remembered => u64::from(remembered),
        };
        let mut m = start.clamp(1, mmax);
        let tab = sigmoid_table();
        loop {
            self.steps += 1;
            let (e, iin, ahp) = self.step_means(c, m);
            let h = m as f64 * DT;
            // `(A − B x)/τ_eff` of `NeuronConsts::coeffs` with one division and the sigmoid
            // from the table: `A = a0 + g I_a`, `B = b0 − I_a/I_τ`,
            // `1/τ_eff = (x + I_0)/(τ (x + I_0 + I_th))`.
            let (g, inv_it) = (c.gain_soma[leak], c.inv_i_tau[leak]);
            let a0 = g * (iin + I_0 - ahp) - c.i_th;
            let b0 = 1.0 + ahp * inv_it;
            let inv_tau = 1.0 / c.tau[leak];
            let f = |x: f64| {
                let x = x.max(I_0);
                let ia = c.i_again * sigmoid_in(tab, (x - c.i_ath) * (1.0 / I_ANORM));
                let u = x + I_0;
                // `1/τ_eff` apart, off the sigmoid's dependency chain.
                let r = u * inv_tau / (u + c.i_th);
                (a0 - b0 * x + ia * (g + inv_it * x)) * r
            };
            let k1 = f(x0);
            let k2 = f(x0 + h * A2[0] * k1);
            let k3 = f(x0 + h * (A3[0] * k1 + A3[1] * k2));
            let k4 = f(x0 + h * (A4[0] * k1 + A4[1] * k2 + A4[2] * k3));
            let k5 = f(x0 + h * (A5[0] * k1 + A5[1] * k2 + A5[2] * k3 + A5[3] * k4));
            let k6 = f(x0 + h * (A6[0] * k1 + A6[1] * k2 + A6[2] * k3 + A6[3] * k4 + A6[4] * k5));
            let x5 = x0 + h * (B5[0] * k1 + B5[2] * k3 + B5[3] * k4 + B5[4] * k5 + B5[5] * k6);
            let k7 = f(x5);
            let err =
                (h * (E[0] * k1 + E[2] * k3 + E[3] * k4 + E[4] * k5 + E[5] * k6 + E[6] * k7)).abs();
            let scale = tol.rtol * x5.abs().max(x0) + tol.atol;
            // The step factor only where it is used: not for a step rejected only for
            // crossing the spike threshold (halved instead).
            if m > 1 && (err > scale || x5 > c.i_spkthr) {
                self.rejects += 1;
                let shrink = if err > scale {
                    step_factor(scale, err)
                } else {
                    0.5
                };
                m = ((m as f64 * shrink) as u64).clamp(1, m - 1);
                continue;
            }
            let fac = step_factor(scale, err);
            self.level = ((m as f64 * fac) as u64).clamp(1, 1 << (LEVELS - 1)) as usize;
            if entry {
                // Probe a slightly longer first step next time unless this one was cut.
                self.dp_entry = if m == start { m + m / 4 + 1 } else { m };
            } else if m == start {
                self.dp_mem[bin] = (m + m / 8 + 1).min(1 << (LEVELS - 1)) as u8;
            } else if m < mmax {
                // Cut by the error test (not by the room): remember the length that passed.
                self.dp_mem[bin] = m as u8;
            }
            self.in_dp = true;
            self.linear_by(c, &e);
            self.t += m;
            self.retire(self.t);
            if x5 > c.i_spkthr {
                self.fire(c, self.t);
                return Some(self.t);
            }
            self.i_mem = x5.max(I_0);
            return None;
        }
    }
}

/// `u(h)` of [`NeuronState::step_exact`]'s separable step (`u = I_mem + I_0`) from `u0`
/// towards `uinf`, `s = B h/τ`: the safeguarded Newton solve in `w` of
/// `(1 + P) w + P ln(u/u0) = s`, with `P = I_th/u∞` and `u = u∞ − (u∞ − u0) e^{−w}`.
/// `None` if it does not converge.
#[inline(always)]
fn newton_u(fm: &Tables, i_th: f64, u0: f64, uinf: f64, s: f64) -> Option<f64> {
    let (p, d0) = (i_th / uinf, uinf - u0);
    let q = 1.0 + p;
    // Start from the tangent at w = 0 unless P is small (then w ≈ s/(1+P)).
    let mut w = if p.abs() < 0.5 {
        s / q
    } else {
        // One Halley step from w = 0 (f(0) = −s, f'(0) = 1 + I_th/u0,
        // f''(0) = −I_th d0/u0²): no exp or ln needed there.
        let fp = 1.0 + i_th / u0;
        let fpp = -i_th * d0 / (u0 * u0);
        2.0 * s * fp / (2.0 * fp * fp + s * fpp)
    };
    let mut w_ok = 0.0;
    let mut u_end = f64::NAN;
    // The last iterate's u and ln(u/u0), and the correction applied since.
    let mut prev: Option<(f64, f64, f64)> = None;
    for _ in 0..30 {
        let near = prev.and_then(|(up, lp, dw)| NeuronState::near(uinf, up, lp, dw));
        let u = near.map_or_else(|| uinf - d0 * fm.exp(-w), |(u, _)| u);
        if u.is_nan() || u <= 0.5 * I_0 {
            // Overshot into the invalid side: back off towards the last valid w.
            w = 0.5 * (w + w_ok);
            prev = None;
            continue;
        }
        w_ok = w;
        let lr = near.map_or_else(|| fm.ln(u / u0), |(_, l)| l);
        let f = q * w + p * lr - s;
        let dw = f * u / (u + i_th);
        w -= dw;
        prev = Some((u, lr, dw));
        if dw.abs() <= 1e-4 * (1.0 + w.abs()) {
            // Newton converges quadratically: after a correction this small the
            // error is O(dw²) ≈ 1e-8 in w; apply it to first order (du/dw = u∞ − u).
            u_end = u - dw * (uinf - u);
            break;
        }
    }
    if u_end.is_nan() { None } else { Some(u_end) }
}

#[cfg(test)]
mod tests {
    use super::{NeuronState, step_factor};

    #[test]
    fn newton_series_step_matches_exp_and_ln() {
        // u(w) = u∞ − d0 e^{−w}: the series step from w to w − dw against the direct formulas,
        // over the range it is taken in (|dw| and |δu/u| below 0.03), and refused outside it.
        let (uinf, d0) = (3e-10, 2.5e-10);
        let u_at = |w: f64| uinf - d0 * (-w).exp();
        let u0 = u_at(0.0);
        let mut taken = 0;
        for i in 0..=400 {
            let w = 0.02 + 4.0 * i as f64 / 400.0;
            for j in -40..=40 {
                let dw = 0.03 * j as f64 / 40.5;
                let (up, lp) = (u_at(w), (u_at(w) / u0).ln());
                let want_u = u_at(w - dw);
                let Some((u, l)) = NeuronState::near(uinf, up, lp, dw) else {
                    assert!(
                        ((want_u - up) / up).abs() >= 0.03 * 0.999,
                        "w {w} dw {dw} refused"
                    );
                    continue;
                };
                taken += 1;
                assert!(((u - want_u) / want_u).abs() < 1e-11, "u at w {w} dw {dw}");
                assert!(
                    (l - (want_u / u0).ln()).abs() < 1.3e-10,
                    "ln at w {w} dw {dw}"
                );
            }
        }
        assert!(taken > 20_000, "{taken}");
        assert!(NeuronState::near(uinf, u0, 0.0, 0.031).is_none());
    }

    #[test]
    fn step_factor_is_the_clamped_fifth_root_rule() {
        assert_eq!(step_factor(1.0, 0.0), 5.0);
        let n = 100_000;
        for k in 0..=n {
            // r from 1e-5 to 1e3, across both clamps.
            let r = 1e-5 * 1e8f64.powf(k as f64 / n as f64);
            let want = (0.9 * r.powf(0.2)).clamp(0.2, 2.0);
            let got = step_factor(r * 1e-13, 1e-13);
            assert!((got / want - 1.0).abs() < 7e-3, "r {r}: {got} vs {want}");
        }
    }
}
