//! Input spikes into one neuron (`docs/reference/rolls-chip.md` §3.2-3.3): the synapse row
//! selects the DPI and the weight current (plastic row: the bistable synapse's state after
//! the learning rule ran at the spike's time; non-plastic row: base + W0 + W1 by its latches;
//! virtual row: its row strength), then a pulse starts on that DPI. A spike that reaches a
//! neuron after its last step went past it (a recurrent spike, or an input a passive step
//! passed) is added with its exact contribution to the synapse and a first-order catch-up of
//! the soma; for a late spike into a plastic synapse the learning rule reads the membrane
//! and calcium at the spike's own time from a record of the step ends (method and errors in
//! `docs/emulator.md`, Numerics).

use snn_rolls::circuit::{I_0, PhysicalParams};

use super::super::mismatch::ChipMismatch;
use super::super::plastic::{PlasticArray, SynParams};
use super::super::{NON_PLASTIC_ROW, VIRTUAL_INH_ROW, VIRTUAL_ROW, stp_bit, synapse};
use super::{DT, NeuronConsts, NeuronState, dpi};

/// Whether a spike on synapse `row` of neuron `n` can only inhibit (a virtual inhibitory row,
/// or a non-plastic synapse with its exc latch clear).
#[inline]
pub(crate) fn inhibitory(stp: &[u8], n: usize, row: u16) -> bool {
    match row {
        0..NON_PLASTIC_ROW => false,
        NON_PLASTIC_ROW..VIRTUAL_ROW => {
            stp[synapse(usize::from(row - NON_PLASTIC_ROW), n)] & stp_bit::EXC == 0
        }
        _ => row >= VIRTUAL_INH_ROW,
    }
}

/// The weight current of a non-plastic synapse with latches `bits` and mismatch factors `f`
/// (base + W0 + W1 branches of its polarity).
#[inline]
pub(crate) fn stp_weight(bits: u8, f: &[f32; 3], params: &PhysicalParams) -> f64 {
    let l = &params.stp;
    let (b, a0, a1) = if bits & stp_bit::EXC != 0 {
        (l.exc_base, l.exc_w0, l.exc_w1)
    } else {
        (l.inh_base, l.inh_w0, l.inh_w1)
    };
    let mut iw = b * f64::from(f[0]);
    if bits & stp_bit::W0 != 0 {
        iw += a0 * f64::from(f[1]);
    }
    if bits & stp_bit::W1 != 0 {
        iw += a1 * f64::from(f[2]);
    }
    iw
}

/// Spikes into synapse `row` of neuron `n` at ticks `t0 + k · period`, k < `count` (a
/// queued train; all at or before the neuron's time), one after the other exactly as single
/// spikes would be delivered; the synapse's weight is looked up once (the learning rule of a
/// plastic row still runs at every spike). Inline, with the plastic rows out of line: it
/// runs for every queued train and every recurrent spike.
#[allow(clippy::too_many_arguments)]
#[inline]
pub(crate) fn deliver(
    st: &mut NeuronState,
    c: &NeuronConsts,
    n: usize,
    row: u16,
    (t0, period, count): (u64, u64, u16),
    stp: &[u8],
    mm: &ChipMismatch,
    params: &PhysicalParams,
    plastic: &mut PlasticArray,
) {
    let (k, iw) = match row {
        0..NON_PLASTIC_ROW => {
            deliver_plastic(st, c, n, row, (t0, period, count), mm, params, plastic);
            return;
        }
        NON_PLASTIC_ROW..VIRTUAL_ROW => {
            let pre = usize::from(row - NON_PLASTIC_ROW);
            let idx = synapse(pre, n);
            let bits = stp[idx];
            let exc = bits & stp_bit::EXC != 0;
            let iw = stp_weight(bits, &mm.stp[idx], params);
            (if exc { dpi::NPDPIE } else { dpi::NPDPII }, iw)
        }
        _ => {
            let r = usize::from(row - VIRTUAL_ROW).min(7);
            (if r < 4 { dpi::VDPIE } else { dpi::VDPII }, c.virt_w[r])
        }
    };
    // A single spike goes straight to `pulse` there.
    st.pulse_train(c, k, iw, (t0, period, count));
}

/// [`deliver`] for a plastic row: the learning rule runs at every spike, then its pulse.
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn deliver_plastic(
    st: &mut NeuronState,
    c: &NeuronConsts,
    n: usize,
    row: u16,
    (t0, period, count): (u64, u64, u16),
    mm: &ChipMismatch,
    params: &PhysicalParams,
    plastic: &mut PlasticArray,
) {
    let idx = synapse(usize::from(row), n);
    let p = SynParams::new(&params.learn, &mm.ltp[idx]);
    for t in (0..u64::from(count)).map(|k| t0 + k * period) {
        // A late recurrent spike: the rule reads membrane and calcium at its own time.
        let ca = st.ca_before(c, t);
        let (_, iw) = plastic.on_pre(idx, t, st.i_mem_at(t), ca, (c.theta_mem, c.theta_ca), &p);
        st.pulse(c, dpi::PDPIE, iw, t);
    }
}

impl NeuronState {
    /// Start a pulse of weight current `iw` on DPI `k` at tick `t0 <= self.t`. A pulse that
    /// started in the past (a recurrent spike delivered after the post already stepped past it)
    /// is added with its exact contribution to the synaptic current up to `self.t`
    /// ([`Self::pulse_late`], out of line: inline, the pulse that starts now, the most
    /// frequent, needs no call and no saved registers).
    #[inline(always)]
    pub fn pulse(&mut self, c: &NeuronConsts, k: usize, iw: f64, t0: u64) {
        if iw <= 0.0 {
            return;
        }
        if self.live == 0 {
            self.wake(c);
        }
        self.live |= 1 << k;
        if t0 < self.t {
            self.pulse_late(c, k, iw, t0);
            return;
        }
        let end = t0 + c.pulse[k];
        self.dpi[k].start_pulse(end, iw);
        self.next_end = self.next_end.min(end);
    }

    /// [`Self::pulse`] for a pulse that started at `t0 < self.t`.
    #[inline(never)]
    fn pulse_late(&mut self, c: &NeuronConsts, k: usize, iw: f64, t0: u64) {
        let w = c.pulse[k];
        let end = t0 + w;
        let el = self.t - t0;
        let inf = c.gain[k] * iw;
        let a = el.min(w);
        let ea = c.decay_pow(k, a);
        let peak = inf * (1.0 - ea);
        if let Some(sign) = self.catch_up_sign(c, k, t0) {
            // Charge ∫ δI dt the synapse delivered during the lag [t0, t] (pulse phase,
            // then decay phase), for the first-order soma correction.
            let ts = c.tau_lin[k];
            let mut q = inf * (a as f64 * DT - ts * (1.0 - ea));
            if el > a {
                q += peak * ts * (1.0 - c.decay_pow(k, el - a));
            }
            self.soma_catch_up(c, sign, q);
        }
        let d = &mut self.dpi[k];
        if el < w {
            d.i += peak;
        } else {
            d.i += peak * c.decay_pow(k, el - w);
            return;
        }
        self.dpi[k].start_pulse(end, iw);
        self.next_end = self.next_end.min(end);
    }

    /// `count` pulses of weight `iw` on DPI `k` at ticks `t0 + j · period` (all at or before
    /// the neuron's time), exactly as `count` calls of [`Self::pulse`] in a row add them.
    /// If the first needs no soma catch-up none does (the conditions do not depend on the
    /// pulse, except that a lag that lies in the refractory period does so for every later
    /// pulse too), so only the DPI contributions are added and the pulse ends queued, in
    /// three runs with the constants hoisted (a neuron inhibited at 5 kHz gets 6-7 such
    /// pulses per step, late, and 25 after a 5 ms floor step): the pulses that have ended
    /// by the neuron's time (each adds its full rise `peak`, the same for all of them,
    /// decayed since its end: a geometric series, summed in closed form by
    /// [`NeuronConsts::decay_sum`], so `i` agrees with the single pulses' sum to rounding,
    /// ≈ 1e-14 relative), those still on (each adds its rise so far) and then the ends of
    /// those still on or starting now. `drive` gets the same additions in the same order
    /// as from single pulses, bit for bit; the ends of one train increase, so after the
    /// first (queued in order like [`DpiState::start_pulse`]) they go to the back in one
    /// run.
    #[inline]
    pub(crate) fn pulse_train(
        &mut self,
        c: &NeuronConsts,
        k: usize,
        iw: f64,
        (t0, period, count): (u64, u64, u16),
    ) {
        if count == 1 {
            self.pulse(c, k, iw, t0);
        } else {
            self.pulse_run(c, k, iw, (t0, period, count));
        }
    }

    /// [`Self::pulse_train`] of several pulses (out of line, so that a single pulse, the
    /// most frequent input, goes through `deliver` with few saved registers).
    #[inline(never)]
    fn pulse_run(
        &mut self,
        c: &NeuronConsts,
        k: usize,
        iw: f64,
        (t0, period, count): (u64, u64, u16),
    ) {
        // (A queued train of several inputs has a period ≥ 1.)
        if iw <= 0.0 || period == 0 || (t0 < self.t && self.catch_up_sign(c, k, t0).is_some()) {
            for j in 0..u64::from(count) {
                self.pulse(c, k, iw, t0 + j * period);
            }
            return;
        }
        if self.live == 0 {
            self.wake(c);
        }
        self.live |= 1 << k;
        let (w, t, inf, n) = (c.pulse[k], self.t, c.gain[k] * iw, u64::from(count));
        let d = &mut self.dpi[k];
        // Pulse j has been on for el = t − (t0 + j·period) ticks: it has ended if el ≥ w
        // (and el > 0: a pulse of zero width that starts now is still queued), it is on if
        // 0 < el < w, it starts now if el = 0. `ended` and `started` count the pulses with
        // el ≥ max(w, 1) and with el > 0.
        debug_assert!(t0 <= t, "a train is delivered at or after its first input");
        let span = t - t0;
        let ended = match span.checked_sub(w.max(1)) {
            Some(m) => (m / period + 1).min(n),
            None => 0,
        };
        let started = span.div_ceil(period).min(n);
        if ended > 0 {
            let peak = inf * (1.0 - c.decay_pow(k, w));
            // m = el − w, the time since its end: the last ended pulse's is the smallest.
            let m_last = span - w - (ended - 1) * period;
            d.i += peak * c.decay_sum(k, m_last, period, ended);
            if ended == n {
                return;
            }
        }
        let first = t0 + ended * period;
        let mut s = first;
        for _ in ended..started {
            d.i += inf * (1.0 - c.decay_pow(k, t - s));
            s += period;
        }
        let end = first + w;
        if d.pulses.back().is_none_or(|&(e, _)| e <= end) {
            // One addition per pulse, as `start_pulse` does (not `(n − ended) · iw`: the
            // same sum bit for bit). Room reserved once, then `push_back`s: cheaper than
            // `extend`'s wrap-around copy.
            d.pulses.reserve((n - ended) as usize);
            let mut e = end;
            for _ in ended..n {
                d.drive += iw;
                d.pulses.push_back((e, iw));
                e += period;
            }
        } else {
            for i in 0..n - ended {
                d.start_pulse(end + i * period, iw);
            }
        }
        self.next_end = self.next_end.min(end);
    }

    /// An input reaches a neuron whose DPIs are all idle (`live == 0`, the first test of
    /// [`Self::quiescent`]): if it is at rest, start the step-size ladder afresh, so the
    /// trajectory does not depend on whether the neuron slept or idled awake before this
    /// input. Out of line, behind the `live` test at the call: inlined, the whole
    /// `quiescent` test would be evaluated branch-free at every pulse, and `live` is rarely
    /// 0 there.
    #[inline(never)]
    fn wake(&mut self, c: &NeuronConsts) {
        if self.quiescent(c) {
            self.level = 0;
        }
    }

    /// Whether a spike into DPI `k` that started at tick `t0` and reaches this neuron late
    /// needs a soma catch-up, and its sign: not while refractory (input is ignored then), not
    /// if the whole lag `[t0, t]` lies in the refractory period (an input a refractory step
    /// passed), and not for inhibition (or a closed NMDA gate) at the floor, where the clamp
    /// holds the soma.
    #[inline]
    pub(super) fn catch_up_sign(&self, c: &NeuronConsts, k: usize, t0: u64) -> Option<f64> {
        let lag_refractory = self.t <= self.free && t0 >= self.free.saturating_sub(c.n_ref);
        if self.t < self.free || lag_refractory {
            return None;
        }
        // The whole lag lies in a proven floor interval: the clamp held the soma.
        if self.robust.0 <= t0 && self.t <= self.robust.1 {
            return None;
        }
        let sign = match k {
            1 | 4 => -1.0,
            2 if self.i_mem <= c.i_nmda => 0.0,
            _ => 1.0,
        };
        if sign <= 0.0 && self.i_mem <= I_0 {
            return None;
        }
        Some(sign)
    }

    /// First-order correction of the soma for synaptic charge `q` (A·s, sign `sign`) that it
    /// missed because the spike reached this neuron after its current step had started: near
    /// the current state, `δx ≈ (I_th/I_τ) q / τ_eff` (the soma's response to a short input is
    /// its gain times the input charge over its effective time constant).
    fn soma_catch_up(&mut self, c: &NeuronConsts, sign: f64, q: f64) {
        if q <= 0.0 {
            return;
        }
        let leak = self.leak;
        let te = c.tau[leak] * (1.0 + c.i_th / (self.i_mem + I_0));
        self.i_mem = (self.i_mem + sign * c.i_th / c.i_tau[leak] * q / te).max(I_0);
    }

    /// Start the membrane record of a window that starts at tick `now`: keep the last sample
    /// at or before `now` and everything after it.
    pub(crate) fn hist_start(&mut self, now: u64) {
        if let Some(k) = self.hist.iter().rposition(|&(t, _)| t <= now) {
            self.hist.drain(..k);
        }
        if self.hist.is_empty() {
            self.hist.push((self.t, self.i_mem));
        }
    }

    /// Record the membrane after a step (`spike`: the step ended in a spike at that tick).
    pub(crate) fn hist_push(&mut self, c: &NeuronConsts, spike: Option<u64>) {
        if let Some(ts) = spike {
            self.hist.push((ts, c.i_spkthr));
        }
        self.hist.push((self.t, self.i_mem));
    }

    /// The membrane at tick `t0` (at most the neuron's time): interpolated linearly between
    /// the recorded step ends if `t0` lies in the past of a recorded neuron, else `x`.
    pub(crate) fn i_mem_at(&self, t0: u64) -> f64 {
        if t0 >= self.t || self.hist.is_empty() {
            return self.i_mem;
        }
        if t0 < self.hist[0].0 {
            return self.hist[0].1;
        }
        for w in self.hist.windows(2) {
            let ((ta, xa), (tb, xb)) = (w[0], w[1]);
            if ta <= t0 && t0 < tb {
                return xa + (xb - xa) * (t0 - ta) as f64 / (tb - ta) as f64;
            }
        }
        self.i_mem
    }

    /// Calcium at a pre spike's tick `t0` (≤ the neuron's time): like [`Self::ca_at`], but if
    /// a recorded neuron's last spike came after `t0`, without that spike's jump.
    pub(crate) fn ca_before(&self, c: &NeuronConsts, t0: u64) -> f64 {
        if t0 < self.t_ca && !self.hist.is_empty() {
            let (ca, t) = self.ca_prev;
            let dt = t0.saturating_sub(t) as f64 * DT;
            return ca * (-dt / c.tau_ca).exp();
        }
        self.ca_at(c, t0.max(self.t_ca))
    }
}

#[cfg(test)]
mod tests {
    use super::super::super::mismatch::MismatchSpec;
    use super::*;

    fn consts() -> NeuronConsts {
        let mm = ChipMismatch::draw(1, MismatchSpec::none());
        NeuronConsts::new(&PhysicalParams::default(), &mm, 0)
    }

    proptest::proptest! {
        /// A train of pulses (late, some ended, some still on, some starting now; into a DPI
        /// with earlier pulses queued, some ending after the train's) leaves the state that
        /// its pulses one call each leave: the same queue, drive and soma bit for bit, the
        /// synaptic current to 1e-12 of what the train added (the ended pulses are summed in
        /// closed form).
        #[test]
        fn a_pulse_train_adds_what_its_pulses_add(
            k in 0usize..5,
            lag in 0u64..900,
            period in 1u64..60,
            count in 2u16..40,
            prior in proptest::collection::vec((0u64..400, 1e-10f64..5e-9), 0..6),
            iw in 1e-10f64..1e-8,
            refractory in proptest::bool::ANY,
        ) {
            let c = consts();
            let t0 = 1000;
            let mut a = NeuronState::rest(0);
            a.t = t0 + u64::from(count - 1) * period + lag;
            if refractory {
                a.free = a.t + 10;
            }
            for &(back, w) in &prior {
                let t = a.t.saturating_sub(back);
                a.pulse(&c, k, w, t);
            }
            let mut b = a.clone();
            let before = a.dpi[k].i;
            a.pulse_train(&c, k, iw, (t0, period, count));
            for j in 0..u64::from(count) {
                b.pulse(&c, k, iw, t0 + j * period);
            }
            for j in 0..5 {
                let (x, y) = (&a.dpi[j], &b.dpi[j]);
                let tol = 1e-12 * (y.i - before).abs() + 4.0 * f64::EPSILON * y.i.abs();
                proptest::prop_assert!((x.i - y.i).abs() <= tol, "dpi {} i {} {}", j, x.i, y.i);
                proptest::prop_assert_eq!(x.drive.to_bits(), y.drive.to_bits(), "dpi {} drive", j);
                proptest::prop_assert_eq!(&x.pulses, &y.pulses);
            }
            proptest::prop_assert_eq!(a.i_mem.to_bits(), b.i_mem.to_bits());
            proptest::prop_assert_eq!((a.next_end, a.live, a.level), (b.next_end, b.live, b.level));
        }
    }

    proptest::proptest! {
        /// The closed-form sum of a regular train's decays matches the sum of its terms
        /// (each from the decay tables) to 1e-12, for the default time constants and for
        /// synaptic ones up to 30 times longer (the controller's inhibitory 150 ms, where
        /// `1 − e^{−p DT/τ}` is ≈ 1e-3 at 5 kHz).
        #[test]
        fn a_train_decay_sum_matches_the_sum_of_its_terms(
            slow in 1.0f64..30.0,
            j in 0usize..6,
            m in 0u64..3000,
            p in 1u64..300,
            n in 0u64..80,
        ) {
            let mm = ChipMismatch::draw(1, MismatchSpec::none());
            let mut params = PhysicalParams::default();
            for d in &mut params.dpi {
                d.i_tau /= slow;
            }
            params.soma.i_tau_ahp /= slow;
            let c = NeuronConsts::new(&params, &mm, 0);
            let want: f64 = (0..n).map(|i| c.decay_pow(j, m + i * p)).sum();
            let got = c.decay_sum(j, m, p, n);
            proptest::prop_assert!((got - want).abs() <= 1e-12 * want, "{} {}", got, want);
        }
    }

    #[test]
    fn a_late_spike_reads_the_recorded_membrane_at_its_own_time() {
        let mut s = NeuronState::rest(0);
        // Step ends at ticks 10 and 30, then a spike at tick 40 (threshold, then reset).
        s.hist = vec![
            (0, 1e-12),
            (10, 1e-10),
            (30, 3e-10),
            (40, 5e-10),
            (40, 2e-12),
        ];
        s.t = 40;
        s.i_mem = 2e-12;
        assert_eq!(s.i_mem_at(40), 2e-12);
        assert!((s.i_mem_at(20) - 2e-10).abs() < 1e-22);
        assert!((s.i_mem_at(35) - 4e-10).abs() < 1e-22);
        assert_eq!(s.i_mem_at(0), 1e-12);
        // A new window from tick 30 keeps the last sample at or before it.
        s.hist_start(30);
        assert_eq!(s.hist[0], (30, 3e-10));
        assert_eq!(s.hist.len(), 3);
        // Not recorded: the present membrane.
        let r = NeuronState::rest(0);
        assert_eq!(r.i_mem_at(0), r.i_mem);
    }

    #[test]
    fn a_pre_spike_before_a_later_post_spike_sees_no_calcium_jump() {
        let c = consts();
        let mut s = NeuronState::rest(0);
        s.hist_push(&c, None);
        s.on_spike(&c, 100);
        s.t = 100;
        // Before the post spike there was no calcium; after it, the jump.
        assert_eq!(s.ca_before(&c, 50), 0.0);
        assert!((s.ca_before(&c, 100) - c.ca_jump).abs() < 1e-18);
        // A second spike: the calcium before it is the first jump, decayed exactly.
        s.on_spike(&c, 200);
        s.t = 200;
        let want = c.ca_jump * (-(50.0 * DT) / c.tau_ca).exp();
        assert!((s.ca_before(&c, 150) - want).abs() < 1e-15 * want);
    }
}
