//! One emulated neuron: the DPI adaptive exponential I&F soma (teili `i_model_template` form,
//! Chicca et al. 2014; `docs/reference/rolls-chip.md` §3.1), its five linear DPI integrators
//! (§3.2), the adaptation integrator and the calcium variable of its stop-learning block.
//!
//! Two integrators share this state:
//! * **reference**: forward Euler at the 10 µs tick for soma and synapses, in exactly the order of
//!   `bench/reference/rolls_dpi_calibration.py`;
//! * **fast**: synapses and adaptation integrated exactly (exponential decay with constant drive
//!   between breakpoints), the soma exactly where its equation is separable and by an adaptive
//!   Dormand–Prince 5(4) step around the positive-feedback threshold (`neuron/soma.rs`). All
//!   times stay on the tick grid; a threshold crossing inside a step is located analytically
//!   and the spike is put at the end of the tick that contains it, as the reference does.

use std::collections::VecDeque;

use snn_rolls::circuit::{self, I_0, I_ANORM, PhysicalParams};

use super::mismatch::{ChipMismatch, soma as sf};

mod fastmath;
mod input;
mod soma;

pub(crate) use input::{deliver, inhibitory, stp_weight};
use soma::DP_BINS;
pub use soma::sigmoid;

/// The tick: AER times are quantised to it, the reference integrator steps by it (10 µs).
pub const DT: f64 = 10e-6;
/// Power-of-two decay tables 1 .. 2^(LEVELS-1) ticks; the fast soma step is at most
/// 2^(LEVELS-1) = 128 ticks.
pub const LEVELS: usize = 8;
/// The five DPI classes (rolls-chip.md §3.2): indices of a neuron's DPIs and of the
/// per-class constants.
pub mod dpi {
    /// Non-plastic excitatory (STP rows with the exc latch set).
    pub const NPDPIE: usize = 0;
    /// Non-plastic inhibitory (STP rows with the exc latch clear).
    pub const NPDPII: usize = 1;
    /// Plastic (LTP rows, excitatory, NMDA-gated).
    pub const PDPIE: usize = 2;
    /// Virtual excitatory (rows 512-515).
    pub const VDPIE: usize = 3;
    /// Virtual inhibitory (rows 516-519).
    pub const VDPII: usize = 4;
}

/// Leak select τ2 (every neuron's after a reset): index 0 of the per-leak constants.
pub const LEAK_TAU2: usize = 0;
/// Leak select τ1 (a neuron's after a SetTau1 word): index 1 of the per-leak constants.
pub const LEAK_TAU1: usize = 1;
/// Index of the adaptation integrator in the decay tables (after the 5 DPIs).
const AHP: usize = 5;

/// Per-neuron constants derived from the physical parameters and the neuron's mismatch.
#[derive(Clone, Debug)]
pub struct NeuronConsts {
    /// Leak current on τ2 / τ1.
    pub i_tau: [f64; 2],
    /// Membrane time constant on τ2 / τ1 (s).
    pub tau: [f64; 2],
    /// Soma gain current.
    pub i_th: f64,
    /// I_th / I_τ per leak select (precomputed: the soma step is division-bound).
    pub gain_soma: [f64; 2],
    /// 1 / I_τ per leak select.
    pub inv_i_tau: [f64; 2],
    /// Constant input current.
    pub i_dc: f64,
    /// Refractory period in ticks.
    pub n_ref: u64,
    /// Reset level.
    pub i_reset: f64,
    /// Spike threshold.
    pub i_spkthr: f64,
    /// Positive feedback gain.
    pub i_again: f64,
    /// Positive feedback threshold.
    pub i_ath: f64,
    /// Adaptation jump per spike.
    pub ahp_jump: f64,
    /// NMDA gate threshold.
    pub i_nmda: f64,
    /// DPI gain I_th/I_τ per class.
    pub gain: [f64; 5],
    /// Pulse width per class in ticks.
    pub pulse: [u64; 5],
    /// Time constants of the 5 DPIs and the adaptation (s).
    pub tau_lin: [f64; 6],
    /// exp(-2^k DT / τ) per linear integrator and level.
    pub decay: [[f64; LEVELS]; 6],
    /// DT / τ per linear integrator.
    pub z1: [f64; 6],
    /// τ / DT per linear integrator (the step mean of an exponential excess is
    /// `(1 − e^{−m z1})/(m z1)`).
    pub inv_z1: [f64; 6],
    /// `e^{−m DT/τ}` per step length m = 0..=2^(LEVELS-1) ticks and linear integrator (the
    /// fast integrator's steps are at most that long; built by repeated multiplication of the
    /// one-tick decay, so it costs no `exp` when the biases change).
    pub pow: Vec<[f64; 6]>,
    /// `e^{−128 q DT/τ}` for q = 0..=16 (repeated products of the table's last row): a
    /// longer span `128 q + r` is `pow128[q] · pow[r]`, one multiplication.
    pub pow128: [[f64; 6]; 17],
    /// Virtual row weights (A), rows 512..520, row gain and mismatch included.
    pub virt_w: [f64; 8],
    /// Calcium jump per post spike (A).
    pub ca_jump: f64,
    /// Calcium time constant (s).
    pub tau_ca: f64,
    /// Calcium window θ1, θ2, θ3 (A).
    pub theta_ca: [f64; 3],
    /// Membrane threshold of the learning rule (A).
    pub theta_mem: f64,
    /// Per leak select (τ2, τ1): true if, with no synaptic input, the soma relaxes to the
    /// floor I_0 (so the neuron may sleep). On τ1 the soma gain is ≈20 and the rest sits a
    /// few pA above the floor, so a τ1 neuron never sleeps.
    pub rest_stable: [bool; 2],
    /// The positive-feedback current at the floor, `ia(I_0)` (the floor tests need it often).
    pub ia_floor: f64,
}

impl NeuronConsts {
    /// Derive the constants of neuron `n`.
    pub fn new(p: &PhysicalParams, mm: &ChipMismatch, n: usize) -> Self {
        Self::build(p, mm, n, None)
    }

    /// Re-derive the constants of neuron `n` after a bias change, reusing `old`'s decay-power
    /// table when the linear time constants did not change (most bias words do not touch
    /// them, and the table is the costly part).
    pub fn rebuild(p: &PhysicalParams, mm: &ChipMismatch, n: usize, old: &mut Self) -> Self {
        Self::build(p, mm, n, Some(old))
    }

    fn build(p: &PhysicalParams, mm: &ChipMismatch, n: usize, old: Option<&mut Self>) -> Self {
        let s = &p.soma;
        let f = &mm.soma[n].f;
        let c_mem = circuit::C_MEM * mm.soma[n].c_mem;
        let i_tau = [s.i_tau2 * f[sf::TAU2], s.i_tau1 * f[sf::TAU1]].map(|i| i.max(I_0));
        let tau = i_tau.map(|i| circuit::tau_for(c_mem, i));
        let mut gain = [0.0; 5];
        let mut pulse = [0u64; 5];
        let mut tau_lin = [0.0; 6];
        for k in 0..5 {
            let (fi, ft, fc) = mm.dpi[n][k];
            let it = (p.dpi[k].i_tau * fi).max(I_0);
            gain[k] = p.dpi[k].i_th * ft / it;
            tau_lin[k] = circuit::tau_for(circuit::C_SYN[k] * fc, it);
            pulse[k] = ticks_ceil(p.dpi[k].t_pulse);
        }
        let it_ahp = (s.i_tau_ahp * f[sf::TAU_AHP]).max(I_0);
        tau_lin[AHP] = circuit::tau_for(circuit::C_AHP, it_ahp);
        let mut decay = [[0.0; LEVELS]; 6];
        for (row, tl) in decay.iter_mut().zip(tau_lin) {
            for (k, d) in row.iter_mut().enumerate() {
                *d = (-((1u64 << k) as f64) * DT / tl).exp();
            }
        }
        let (pow, pow128) = match old {
            Some(o) if o.tau_lin == tau_lin => (std::mem::take(&mut o.pow), o.pow128),
            _ => {
                let mut pow = vec![[1.0; 6]; (1 << (LEVELS - 1)) + 1];
                for m in 1..pow.len() {
                    for j in 0..6 {
                        pow[m][j] = pow[m - 1][j] * decay[j][0];
                    }
                }
                let mut pow128 = [[1.0; 6]; 17];
                for q in 1..pow128.len() {
                    for j in 0..6 {
                        pow128[q][j] = pow128[q - 1][j] * pow[pow.len() - 1][j];
                    }
                }
                (pow, pow128)
            }
        };
        let mut virt_w = [0.0; 8];
        for (r, w) in virt_w.iter_mut().enumerate() {
            let base = if r < 4 { p.virt.exc } else { p.virt.inh };
            *w = base * circuit::VIRTUAL_ROW_GAIN[r % 4] * mm.virt[n][r];
        }
        let t_ref = s.t_ref / f[sf::RFR];
        let l = &p.learn;
        let slf = &mm.sl[n];
        let i_th = s.i_th * f[sf::TH];
        let i_dc = s.i_dc * f[sf::DC];
        let mut c = NeuronConsts {
            i_tau,
            tau,
            i_th,
            gain_soma: i_tau.map(|it| i_th / it),
            inv_i_tau: i_tau.map(|it| 1.0 / it),
            i_dc,
            n_ref: ticks_ceil(t_ref),
            i_reset: (s.i_reset * f[sf::RESET]).max(I_0),
            i_spkthr: circuit::I_SPKTHR * f[sf::SPKTHR],
            i_again: circuit::I_AGAIN * f[sf::AGAIN],
            i_ath: circuit::I_ATH * f[sf::ATH],
            ahp_jump: s.i_th_ahp * f[sf::TH_AHP] / it_ahp * s.i_ahp_w * f[sf::AHP_W],
            i_nmda: s.i_nmda * f[sf::NMDA],
            gain,
            pulse,
            tau_lin,
            decay,
            z1: tau_lin.map(|t| DT / t),
            inv_z1: tau_lin.map(|t| t / DT),
            pow,
            pow128,
            virt_w,
            ca_jump: l.ca_jump * slf[0],
            tau_ca: l.tau_ca / slf[1],
            theta_ca: [l.theta1 * slf[2], l.theta2 * slf[3], l.theta3 * slf[4]],
            theta_mem: l.theta_mem * slf[5],
            rest_stable: [true; 2],
            ia_floor: 0.0,
        };
        c.ia_floor = c.ia(I_0);
        let iin = (I_0 + i_dc).max(I_0);
        c.rest_stable = [LEAK_TAU2, LEAK_TAU1].map(|leak| {
            let (a, b, _) = c.coeffs(leak, I_0, iin, 0.0);
            a - b * I_0 <= 0.0
        });
        c
    }

    /// `e^{−m DT/τ_j}` of linear integrator `j` over `m` ticks (table up to 128 ticks).
    #[inline]
    pub fn decay_pow(&self, j: usize, m: u64) -> f64 {
        match self.pow.get(m as usize) {
            Some(row) => row[j],
            None => self.decay_pow_long(j, m),
        }
    }

    /// [`Self::decay_pow`] beyond the table: `(e^{−128 DT/τ})^q · e^{−r DT/τ}` for
    /// `m = 128 q + r` from the two tables for the spans the passive steps take (a
    /// refractory period of 8 ms is 800 ticks, a robust floor step up to a 5 ms run),
    /// `powi` for longer ones.
    fn decay_pow_long(&self, j: usize, m: u64) -> f64 {
        // The table has 2^(LEVELS−1) + 1 rows: a shift and a mask, not a division.
        let (q, r) = (m >> (LEVELS - 1), m & ((1 << (LEVELS - 1)) - 1));
        if let (Some(hi), Some(lo)) = (self.pow128.get(q as usize), self.pow.get(r as usize)) {
            hi[j] * lo[j]
        } else {
            self.decay[j][0].powi(m.min(i32::MAX as u64) as i32)
        }
    }

    /// `1 − e^{−m DT/τ_j}` without the cancellation of `1 − decay_pow`: below `m DT/τ_j` =
    /// 1/32 from the series of `−expm1` to the seventh order (truncation error below 1e-15,
    /// relative), above it from `exp_m1` (the tables' error, up to ≈ 1e-13 relative on the
    /// longest spans, would be amplified by `e^{−y}/(1 − e^{−y})`, up to 31 times).
    #[inline]
    pub fn one_minus_decay(&self, j: usize, m: u64) -> f64 {
        const SMALL: f64 = 1.0 / 32.0;
        let y = m as f64 * self.z1[j];
        if y < SMALL {
            let s = 1.0 / 120.0 - y * (1.0 / 720.0 - y * (1.0 / 5040.0));
            y * (1.0 - y * (0.5 - y * (1.0 / 6.0 - y * (1.0 / 24.0 - y * s))))
        } else {
            -(-y).exp_m1()
        }
    }

    /// `Σ_{i<n} e^{−(m + i p) DT/τ_j}`, the decays of `n` events `p ≥ 1` ticks apart, the
    /// latest `m` ticks back, in closed form: `e^{−m z} (1 − e^{−n p z}) / (1 − e^{−p z})`
    /// (relative error below ≈ 1e-13 against the sum of the terms, test in `neuron/input.rs`).
    #[inline]
    pub fn decay_sum(&self, j: usize, m: u64, p: u64, n: u64) -> f64 {
        if n <= 1 {
            return if n == 1 { self.decay_pow(j, m) } else { 0.0 };
        }
        let g = self.one_minus_decay(j, p.saturating_mul(n)) / self.one_minus_decay(j, p);
        self.decay_pow(j, m) * g
    }

    /// Positive-feedback current at membrane current `x` (0 / saturated far from I_ath).
    #[inline]
    pub fn ia(&self, x: f64) -> f64 {
        let u = (x - self.i_ath) / I_ANORM;
        if u < -30.0 {
            0.0
        } else if u > 30.0 {
            self.i_again
        } else {
            self.i_again / (1.0 + (-u).exp())
        }
    }

    /// `(A, B, τ_eff)` of `τ_eff dI/dt = A − B I` at membrane current `i_mem`, input `iin`,
    /// adaptation `ahp`, on leak select `leak` ([`LEAK_TAU2`] or [`LEAK_TAU1`]).
    #[inline]
    pub fn coeffs(&self, leak: usize, i_mem: f64, iin: f64, ahp: f64) -> (f64, f64, f64) {
        let ia = self.ia(i_mem);
        let (g, inv_it) = (self.gain_soma[leak], self.inv_i_tau[leak]);
        let a = g * (iin + I_0 + ia - ahp) - self.i_th;
        let b = 1.0 + (ahp - ia) * inv_it;
        let te = self.tau[leak] * (1.0 + self.i_th / (i_mem + I_0));
        (a, b, te)
    }
}

/// Ticks of a duration, rounded up (as the reference's countdown timers do).
pub fn ticks_ceil(t: f64) -> u64 {
    if t.is_finite() && t > 0.0 {
        (t / DT - 1e-9).ceil().max(0.0) as u64
    } else if t > 0.0 {
        u64::MAX / 4
    } else {
        0
    }
}

/// One DPI integrator: current (floored at I_0), drive of the active pulses, pulse ends.
#[derive(Clone, Debug, Default)]
pub struct DpiState {
    /// Output current (A).
    pub(crate) i: f64,
    /// Sum of the weight currents of the active pulses (A).
    pub(crate) drive: f64,
    /// (end tick, weight current) of the active pulses, in end order.
    pub(crate) pulses: VecDeque<(u64, f64)>,
}

impl DpiState {
    /// Output current (A).
    pub fn current(&self) -> f64 {
        self.i
    }

    /// Sum of the weight currents of the active pulses (A).
    pub fn drive(&self) -> f64 {
        self.drive
    }

    /// (end tick, weight current) of the active pulses, in end order.
    pub fn pulses(&self) -> &VecDeque<(u64, f64)> {
        &self.pulses
    }

    fn idle(&self) -> bool {
        self.i <= I_0 && self.pulses.is_empty()
    }

    /// Starts a pulse of weight current `iw` that ends at tick `end`. Pulses of one class
    /// have equal widths, so ends arrive in start order; a retroactive pulse may end before
    /// queued ones, so it is inserted in order.
    #[inline]
    pub(crate) fn start_pulse(&mut self, end: u64, iw: f64) {
        self.drive += iw;
        if self.pulses.back().is_none_or(|&(e, _)| e <= end) {
            self.pulses.push_back((end, iw));
        } else {
            self.insert_pulse(end, iw);
        }
    }

    /// The rare branch of [`Self::start_pulse`], out of line: a pulse that ends before
    /// queued ones.
    #[inline(never)]
    fn insert_pulse(&mut self, end: u64, iw: f64) {
        let pos = self
            .pulses
            .iter()
            .rposition(|&(e, _)| e <= end)
            .map_or(0, |p| p + 1);
        self.pulses.insert(pos, (end, iw));
    }

    /// Exact integration of DPI `j` from tick `t` to tick `to`, through its own pulse ends
    /// on the way (ending them): between its ends the drive is constant, so each piece is
    /// an exact exponential, with the floor I_0 applied at each end as the reference's clamp
    /// does. (The other DPIs' ends need no stop: a piece that is not cut gives the same
    /// value.)
    fn through(&mut self, c: &NeuronConsts, j: usize, t: u64, to: u64) {
        let g = c.gain[j];
        let mut s = t;
        while let Some(&(e, iw)) = self.pulses.front() {
            if e > to {
                break;
            }
            if e > s {
                let inf = g * self.drive;
                self.i = (inf + (self.i - inf) * c.decay_pow(j, e - s)).max(I_0);
                s = e;
            }
            self.drive -= iw;
            self.pulses.pop_front();
        }
        if self.pulses.is_empty() {
            self.drive = 0.0;
        }
        let inf = g * self.drive;
        self.i = (inf + (self.i - inf) * c.decay_pow(j, to - s)).max(I_0);
    }
}

/// Dynamic state of one neuron.
#[derive(Clone, Debug)]
pub struct NeuronState {
    /// Local time in ticks (the state below is the state at this time).
    pub(crate) t: u64,
    /// Membrane current I_mem (A).
    pub(crate) i_mem: f64,
    /// Adaptation current (A).
    pub(crate) ahp: f64,
    /// First tick after the refractory period.
    pub(crate) free: u64,
    /// The five DPIs.
    pub(crate) dpi: [DpiState; 5],
    /// Calcium (A) at tick `t_ca`.
    pub(crate) ca: f64,
    /// Time of `ca`.
    pub(crate) t_ca: u64,
    /// Leak select, the index of its leak bias: [`LEAK_TAU2`] or [`LEAK_TAU1`].
    pub(crate) leak: usize,
    /// Fast integrator: the next step length (ticks) of the transition-region solver.
    pub(crate) level: usize,
    /// Soma step attempts so far (accepted and rejected; statistics only).
    pub(crate) steps: u64,
    /// Rejected fast-integrator attempts (statistics only).
    pub(crate) rejects: u64,
    /// Earliest pulse end of all DPIs (`u64::MAX` if none).
    next_end: u64,
    /// The transition solver's first accepted step (ticks) of its last passage: the start
    /// of the next passage (firing is nearly periodic, so it rarely needs a rejection).
    dp_entry: u64,
    /// The transition solver's step lengths (ticks, 0 = none yet) by where in the band a
    /// step starts (bins of I_anorm from `I_ath − 12 I_anorm`): the first attempt of a step
    /// inside a passage ([`Self::step_dp`]).
    dp_mem: [u8; DP_BINS],
    /// Whether the last soma step was a transition-solver step.
    in_dp: bool,
    /// Bit j set if DPI j may be non-idle (above the floor or with active pulses); a clear
    /// bit guarantees an idle DPI, so the loops over the DPIs visit only the live ones.
    live: u8,
    /// Fast integrator, neurons with recurrent plastic inputs only: the membrane `(tick,
    /// I_mem)` at the step ends since the start of the current window (a spike adds the
    /// threshold just before its reset), so the learning rule reads I_mem at a late pre
    /// spike's own time ([`Self::i_mem_at`]) rather than at the post's time.
    hist: Vec<(u64, f64)>,
    /// Calcium and its time before the last post spike (for a pre spike that arrives after a
    /// post spike that happened later than it).
    ca_prev: (f64, u64),
    /// Ticks `[from, to]` over which the soma is proven to stay at the floor whatever
    /// recurrent spikes arrive ([`Self::step_robust`]): a late spike whose lag lies inside
    /// needs no soma catch-up. Empty (`from > to`) if none.
    robust: (u64, u64),
    /// The next tick at which [`Self::step_robust`] is tried again after a failed proof.
    pub(crate) robust_retry: u64,
}

impl NeuronState {
    /// A neuron at rest at tick `t`.
    pub fn rest(t: u64) -> Self {
        NeuronState {
            t,
            i_mem: I_0,
            ahp: 0.0,
            free: 0,
            dpi: std::array::from_fn(|_| DpiState {
                i: I_0,
                ..Default::default()
            }),
            ca: 0.0,
            t_ca: t,
            leak: LEAK_TAU2,
            level: 0,
            steps: 0,
            rejects: 0,
            next_end: u64::MAX,
            dp_entry: 1,
            dp_mem: [0; DP_BINS],
            in_dp: false,
            live: 0,
            hist: Vec::new(),
            ca_prev: (0.0, t),
            robust: (u64::MAX, 0),
            robust_retry: 0,
        }
    }

    /// Local time in ticks (the state is the state at this time).
    pub fn tick(&self) -> u64 {
        self.t
    }

    /// Membrane current I_mem (A).
    pub fn i_mem(&self) -> f64 {
        self.i_mem
    }

    /// Adaptation current (A).
    pub fn i_ahp(&self) -> f64 {
        self.ahp
    }

    /// First tick after the refractory period.
    pub fn free_tick(&self) -> u64 {
        self.free
    }

    /// The five DPIs, by class ([`dpi`]).
    pub fn dpis(&self) -> &[DpiState; 5] {
        &self.dpi
    }

    /// Calcium (A) at its last update (a post spike; [`Self::ca_at`] gives it at any tick).
    pub fn ca(&self) -> f64 {
        self.ca
    }

    /// Soma step attempts so far (accepted and rejected; statistics only).
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Rejected fast-integrator attempts so far (statistics only).
    pub fn rejects(&self) -> u64 {
        self.rejects
    }

    /// True if nothing changes until the next input: soma at the floor, synapses idle,
    /// no adaptation, not refractory and the rest is stable.
    pub fn quiescent(&self, c: &NeuronConsts) -> bool {
        // Cheapest and most often false first (it is asked for every input).
        self.live == 0
            && self.i_mem <= I_0
            && self.ahp <= 0.0
            && self.t >= self.free
            && c.rest_stable[self.leak]
    }

    /// Total soma input from the DPIs, gated and floored (§3.1).
    #[inline]
    fn iin(&self, c: &NeuronConsts, ex: &[f64; 5]) -> f64 {
        let gate = if self.i_mem > c.i_nmda { 1.0 } else { 0.0 };
        use dpi::*;
        let s = gate * (ex[PDPIE] - I_0) + (ex[NPDPIE] - I_0) - (ex[NPDPII] - I_0)
            + (ex[VDPIE] - I_0)
            - (ex[VDPII] - I_0);
        (I_0 + s + c.i_dc).max(I_0)
    }

    /// The post neuron fired at tick `t`: calcium jump and adaptation jump.
    fn on_spike(&mut self, c: &NeuronConsts, t: u64) {
        self.ca_prev = (self.ca, self.t_ca);
        self.ca = self.ca_at(c, t) + c.ca_jump;
        self.t_ca = t;
        self.ahp += c.ahp_jump;
        self.i_mem = c.i_reset;
        self.free = t + c.n_ref;
    }

    /// Calcium at tick `t >= t_ca`.
    pub fn ca_at(&self, c: &NeuronConsts, t: u64) -> f64 {
        let dt = t.saturating_sub(self.t_ca) as f64 * DT;
        self.ca * (-dt / c.tau_ca).exp()
    }

    /// End pulses whose end tick is `<= t`. The test inline, the work out of line
    /// ([`Self::retire_ends`]): a soma step asks after every step, most often with no end
    /// due, so the test is inlined at the soma solvers' call sites too.
    #[inline(always)]
    fn retire(&mut self, t: u64) {
        if t >= self.next_end {
            self.retire_ends(t);
        }
    }

    /// [`Self::retire`] with at least one end due.
    #[inline(never)]
    fn retire_ends(&mut self, t: u64) {
        let mut next = u64::MAX;
        for d in self.dpi.iter_mut() {
            while let Some(&(e, iw)) = d.pulses.front() {
                if e > t {
                    break;
                }
                d.drive -= iw;
                d.pulses.pop_front();
            }
            match d.pulses.front() {
                Some(&(e, _)) => next = next.min(e),
                None => d.drive = 0.0,
            }
        }
        for (j, d) in self.dpi.iter().enumerate() {
            if d.idle() {
                self.live &= !(1 << j);
            }
        }
        self.next_end = next;
    }

    /// Next pulse end after `self.t`, if any.
    fn next_pulse_end(&self) -> u64 {
        self.next_end
    }

    /// Reference: one forward-Euler tick from `t` to `t + 1`. Returns true on a spike (at
    /// tick `t + 1`).
    pub fn step_reference(&mut self, c: &NeuronConsts) -> bool {
        self.step_reference_sub(c, 1)
    }

    /// Sub-stepped reference: one tick from `t` to `t + 1` as `k` forward-Euler substeps of
    /// `DT/k` (a convergence study of the reference's own error; `k = 1` is
    /// [`Self::step_reference`], the same operations bit for bit). Inputs, pulse starts and
    /// ends and the refractory count stay on the tick grid (the drive is constant over the
    /// tick). The threshold is checked after every substep; at the first crossing the soma
    /// is reset and held at the reset level for the rest of the tick (refractory), and the
    /// spike is reported at the tick's end, `t + 1`, where its jumps (adaptation, calcium)
    /// and the refractory period start as for `k = 1`. Counts `k` soma steps. Returns true
    /// on a spike.
    pub fn step_reference_sub(&mut self, c: &NeuronConsts, k: u32) -> bool {
        let k = k.max(1);
        let h = DT / f64::from(k);
        self.steps += u64::from(k);
        let t = self.t;
        let refractory = t < self.free;
        let mut spiked = false;
        for _ in 0..k {
            let mut ex = [0.0; 5];
            for (j, d) in self.dpi.iter_mut().enumerate() {
                d.i = (d.i + h * (-d.i + c.gain[j] * d.drive) / c.tau_lin[j]).max(I_0);
                ex[j] = d.i;
            }
            self.ahp -= h * self.ahp / c.tau_lin[AHP];
            if refractory || spiked {
                self.i_mem = c.i_reset;
            } else {
                let iin = self.iin(c, &ex);
                let (a, b, te) = c.coeffs(self.leak, self.i_mem, iin, self.ahp);
                self.i_mem = (self.i_mem + h * (a - b * self.i_mem) / te).max(I_0);
                if self.i_mem > c.i_spkthr {
                    spiked = true;
                }
            }
        }
        for (j, d) in self.dpi.iter().enumerate() {
            if d.idle() {
                self.live &= !(1 << j);
            } else {
                self.live |= 1 << j;
            }
        }
        self.t = t + 1;
        self.retire(self.t);
        if spiked {
            self.on_spike(c, self.t);
        }
        spiked
    }

    /// Fast: advance by one adaptive step, not beyond tick `limit` (> `self.t`). Returns the
    /// spike tick if the soma crossed threshold.
    pub fn step_fast(&mut self, c: &NeuronConsts, limit: u64, tol: &FastTol) -> Option<u64> {
        self.step_fast_pinned(c, limit, limit, tol)
    }

    /// [`Self::step_fast`], where `pinned_limit` (≥ `limit`) is the next input that is not
    /// inhibitory (or the window cap): a soma at the floor that provably stays there up to
    /// `pinned_limit` (see `pinned_bound`) goes there in one step, through its pulse
    /// ends; the inhibitory inputs it passes are then delivered late, exactly (the DPIs are
    /// linear, and the soma is clamped at the floor, so it misses nothing).
    pub fn step_fast_pinned(
        &mut self,
        c: &NeuronConsts,
        limit: u64,
        pinned_limit: u64,
        tol: &FastTol,
    ) -> Option<u64> {
        let t = self.t;
        if pinned_limit > limit.min(self.next_end).max(t + 1)
            && self.i_mem <= I_0
            && t >= self.free
            && self.step_pinned(c, pinned_limit)
        {
            return None;
        }
        let lim = limit.min(self.next_pulse_end()).max(t + 1);
        if t < self.free {
            // Refractory: the soma is held, only the linear integrators move, through the
            // inputs up to `pinned_limit` (their lag lies in the refractory period, so the
            // late delivery needs no soma catch-up).
            let to = lim.max(pinned_limit).min(self.free);
            self.linear_through(c, to, c.i_reset);
            return None;
        }
        self.step_solve(c, lim - t, tol)
    }

    /// The pinned floor step of [`Self::step_fast_pinned`] to `pinned_limit` if the floor
    /// proof holds (else false, nothing changed). Out of line, as [`Self::step_solve`], so
    /// that the dispatch saves few registers: the held and pinned steps (≈ 40 % of the
    /// calls) do not pay the solvers' prologue.
    #[inline(never)]
    fn step_pinned(&mut self, c: &NeuronConsts, pinned_limit: u64) -> bool {
        if !self.pinned_now(c, pinned_limit - self.t, true) {
            return false;
        }
        self.steps += 1;
        self.linear_through(c, pinned_limit, I_0);
        self.in_dp = false;
        true
    }

    /// One soma step of at most `room` ticks: the exact solver, else the transition solver.
    #[inline(never)]
    fn step_solve(&mut self, c: &NeuronConsts, room: u64, tol: &FastTol) -> Option<u64> {
        if let Some(r) = self.step_exact(c, room) {
            return r;
        }
        self.step_dp(c, room, tol)
    }

    /// A soma at the floor that provably stays there up to tick `to` (> `self.t`) whatever
    /// recurrent spikes arrive on the way: `extra[k]` bounds the current that every pulse not
    /// yet delivered may add to DPI `k` at any moment (see `Chip::exc_bound`), and the
    /// floor test of [`Self::pinned_bound`] holds with it. Then one step to `to`, through the
    /// window boundaries: a late spike whose lag lies in `[start, to]` changes nothing at the
    /// floor but its DPI, which gets it exactly (no catch-up, see `catch_up_sign`). Returns
    /// false, with nothing changed but the retry tick, if the proof fails.
    pub(crate) fn step_robust(&mut self, c: &NeuronConsts, to: u64, extra: &[f64; 5]) -> bool {
        /// After a failed proof, ticks until the next attempt (the normal steps go on).
        const RETRY: u64 = 512;
        let t = self.t;
        if to <= t
            || self.i_mem > I_0
            || t < self.free
            || !self.pinned_bound(c, to - t, true, extra)
        {
            self.robust_retry = t + RETRY;
            return false;
        }
        // Contiguous intervals join: each proof bounds every pulse not delivered at its start.
        self.robust = if self.robust.0 <= self.robust.1 && self.robust.1 == t {
            (self.robust.0, to)
        } else {
            (t, to)
        };
        self.steps += 1;
        self.linear_through(c, to, I_0);
        self.in_dp = false;
        true
    }

    /// Exact linear integrators from `self.t` to tick `to`, through the pulse ends on the way;
    /// the soma is held at `x` (the floor, or the reset level while refractory). Sets
    /// `self.t = to`.
    ///
    /// Each DPI is linear and sees only its own pulses, so each goes through its own pulse
    /// ends independently ([`DpiState::through`], piece by piece between its own ends),
    /// instead of all five stopping at every pulse end of any of them
    /// (a neuron inhibited at 5 kHz through 1 ms pulses has a pulse end every 20 ticks).
    pub(super) fn linear_through(&mut self, c: &NeuronConsts, to: u64, x: f64) {
        if self.next_end > to {
            self.linear_to(c, to - self.t);
        } else {
            let (t, mut bits, mut next) = (self.t, self.live, u64::MAX);
            while bits != 0 {
                let j = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                let d = &mut self.dpi[j];
                d.through(c, j, t, to);
                if let Some(&(e, _)) = d.pulses.front() {
                    next = next.min(e);
                } else if d.i <= I_0 {
                    self.live &= !(1 << j);
                }
            }
            self.next_end = next;
            if self.ahp > 0.0 {
                self.ahp *= c.decay_pow(AHP, to - t);
                if self.ahp < 1e-18 {
                    self.ahp = 0.0;
                }
            }
        }
        self.t = to;
        self.i_mem = x;
    }

    /// [`Self::linear_through`] step by step: all DPIs together, stopping at
    /// every pulse end of any of them (the exactness test's reference).
    #[cfg(test)]
    fn linear_through_stepwise(&mut self, c: &NeuronConsts, to: u64, x: f64) {
        while self.next_end <= to {
            let e = self.next_end;
            self.linear_to(c, e - self.t);
            self.t = e;
            self.retire(e);
        }
        self.linear_to(c, to - self.t);
        self.t = to;
        self.retire(to);
        self.i_mem = x;
    }

    /// Exact linear integrators over `m` ticks (constant drive: no pulse ends inside).
    // Always inlined: it runs after every floor, spike and refractory step, and is short
    // enough that a call is a large part of its cost.
    #[inline(always)]
    pub(super) fn linear_to(&mut self, c: &NeuronConsts, m: u64) {
        if m == 0 {
            return;
        }
        let mut bits = self.live;
        while bits != 0 {
            let j = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            let d = &mut self.dpi[j];
            let inf = c.gain[j] * d.drive;
            d.i = (inf + (d.i - inf) * c.decay_pow(j, m)).max(I_0);
            if d.idle() {
                self.live &= !(1 << j);
            }
        }
        if self.ahp > 0.0 {
            self.ahp *= c.decay_pow(AHP, m);
            if self.ahp < 1e-18 {
                self.ahp = 0.0;
            }
        }
    }
}

/// Tolerances of the fast integrator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FastTol {
    /// Relative tolerance on I_mem per step.
    pub rtol: f64,
    /// Absolute tolerance on I_mem per step (A).
    pub atol: f64,
}

impl Default for FastTol {
    fn default() -> Self {
        FastTol {
            rtol: 1e-4,
            atol: 0.01e-12,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::mismatch::MismatchSpec;
    use super::*;

    fn consts() -> NeuronConsts {
        let mm = ChipMismatch::draw(3, MismatchSpec::default());
        NeuronConsts::new(&PhysicalParams::default(), &mm, 7)
    }

    /// A neuron at the floor with `trains` of pulses `(dpi, first start, period, count)`
    /// (weights ≈ 1 nA, every start at or before `t`) delivered at tick `t`.
    fn loaded(c: &NeuronConsts, t: u64, trains: &[(usize, u64, u64, u64)]) -> NeuronState {
        let mut s = NeuronState::rest(0);
        s.t = t;
        for &(k, t0, p, n) in trains {
            for i in 0..n {
                s.pulse(c, k, 1e-9 * (1.0 + 0.1 * i as f64), t0 + i * p);
            }
        }
        s
    }

    #[test]
    fn a_robust_floor_step_holds_against_the_bounded_excitation() {
        let c = consts();
        // Inhibited at 5 kHz through 1 ms pulses (≈ 1-4 nA each) up to tick 600, at the floor.
        let base = loaded(&c, 600, &[(4, 0, 20, 31)]);
        // One late excitatory spike of 0.2 µA on NPDPIE (one-tick pulse) at tick 700: its
        // rise is the bound a single pre may add.
        let iw = 2e-7;
        let rise = c.gain[0] * (1.0 - c.decay_pow(0, c.pulse[0]));
        let extra = [rise * iw, 0.0, 0.0, 0.0, 0.0];
        let mut a = base.clone();
        assert!(a.step_robust(&c, 1100, &extra));
        assert_eq!((a.t, a.i_mem), (1100, I_0));
        // The late spike gets no catch-up inside the proven interval, so the soma stays put.
        assert!(a.catch_up_sign(&c, 0, 700).is_none());
        a.pulse(&c, 0, iw, 700);
        assert_eq!(a.i_mem, I_0);
        // The reference, tick by tick with the same spike on time, never leaves the floor.
        let mut r = base.clone();
        while r.t < 1100 {
            if r.t == 700 {
                r.pulse(&c, 0, iw, 700);
            }
            assert!(!r.step_reference(&c));
            assert_eq!(r.i_mem, I_0, "tick {}", r.t);
        }
        assert!((r.dpi[0].i - a.dpi[0].i).abs() <= 0.02 * (a.dpi[0].i - I_0));
        // A bound the inhibition cannot hold: no step, only the retry tick moves.
        let mut b = base.clone();
        assert!(!b.step_robust(&c, 1100, &[1e-6, 0.0, 0.0, 0.0, 0.0]));
        assert_eq!((b.t, b.steps), (base.t, base.steps));
        assert!(b.robust_retry > b.t);
    }

    #[test]
    fn each_dpi_through_its_own_pulse_ends_matches_the_stepwise_path() {
        let c = consts();
        // Inhibition at 5 kHz (20 ticks) through 1 ms pulses, an excitatory train near its
        // floor, a single late plastic pulse, one pulse on an idle DPI (at its floor: the
        // piecewise branch); steps across many ends and beyond 128 ticks.
        let cases: [&[(usize, u64, u64, u64)]; 4] = [
            &[(4, 0, 20, 30)],
            &[(4, 500, 20, 26), (0, 540, 20, 3), (2, 600, 1, 1)],
            &[(1, 400, 1, 200)],
            &[(3, 600, 50, 1)],
        ];
        for trains in cases {
            for to in [601, 640, 700, 728, 900, 2000] {
                let mut a = loaded(&c, 600, trains);
                let mut b = a.clone();
                a.linear_through(&c, to, I_0);
                b.linear_through_stepwise(&c, to, I_0);
                assert_eq!(a.t, b.t);
                assert_eq!(a.live, b.live, "{trains:?} to {to}");
                assert_eq!(a.next_end, b.next_end);
                for j in 0..5 {
                    let (x, y) = (a.dpi[j].i, b.dpi[j].i);
                    assert!(
                        (x - y).abs() <= 1e-12 * y,
                        "{trains:?} to {to} dpi {j}: {x} vs {y}"
                    );
                    assert_eq!(a.dpi[j].pulses, b.dpi[j].pulses);
                    assert!((a.dpi[j].drive - b.dpi[j].drive).abs() <= 1e-21);
                }
            }
        }
    }
}
