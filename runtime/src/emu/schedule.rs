//! The run loop: windows of ticks, neurons asleep, awake or parked, each awake neuron's soma
//! steps through its queued inputs, and the window's spikes sent through the fan-out.

use std::cmp::Reverse;

use snn_rolls::circuit::I_0;

use super::fanout::in_flag;
use super::neuron::{LEVELS, deliver, inhibitory};
use super::{Chip, FastTol, Integrator, NON_PLASTIC_ROW, OutEvent, TICK_US};

/// What one [`Chip::run_until`] reads once for all its windows and neurons: the run loop
/// writes the neuron state through pointers the compiler cannot prove apart from the chip's
/// configuration, so read there it would be loaded again in every `advance_neuron` call.
#[derive(Clone, Copy, Debug)]
struct RunParams {
    /// The run's end (tick).
    end: u64,
    /// The cap on a recurrent post's step (ticks: a power of two not above the window).
    cap: u64,
    /// The fast integrator's tolerances; `None`: the reference.
    fast: Option<FastTol>,
    /// The reference's substeps per tick.
    substeps: u32,
    /// The input flags whose neurons record their membrane ([`in_flag::LTP`] with the fast
    /// integrator, none with the reference).
    record: u8,
}

/// Where a neuron is in the run loop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Awake {
    /// Stationary until its next input (it has a wake-up entry at or before it).
    Asleep,
    /// In [`Chip::active`]: visited every window.
    Active,
    /// In [`Chip::parked`]: idle until the end of the current `run_until`.
    Parked,
}

impl Chip {
    /// Wake neuron `n` if it sleeps: a sleeping neuron is stationary, so it is brought to
    /// the present and goes into `active`.
    #[inline]
    pub(super) fn wake_now(&mut self, n: u8) {
        let i = usize::from(n);
        if self.awake[i] == Awake::Asleep {
            self.awake[i] = Awake::Active;
            self.state[i].t = self.state[i].t.max(self.now);
            self.active.push(n);
        }
    }

    /// Run until `t_us` (µs), appending output spikes in time order (ties by neuron).
    pub fn run_until(&mut self, t_us: u64, out: &mut Vec<OutEvent>) {
        if self.fan_dirty {
            self.rebuild_fanout();
        }
        let end = t_us / TICK_US;
        let (fast, substeps) = match self.cfg.integrator {
            Integrator::Fast(tol) => (Some(tol), 1),
            Integrator::Reference => (None, 1),
            Integrator::ReferenceSub(k) => (None, k),
        };
        let win = match fast {
            None => 1,
            Some(_) => self.cfg.window_ticks.max(1),
        };
        // The cap on a recurrent post's step (a power of two not above the window).
        let cap_level = (63 - win.leading_zeros() as usize).min(LEVELS - 1);
        let run = RunParams {
            end,
            cap: 1 << cap_level,
            fast,
            substeps,
            record: if fast.is_some() { in_flag::LTP } else { 0 },
        };
        let first = out.len();
        while self.now < end {
            let w_end = (self.now + win).min(end);
            // In the last window every neuron ends past the end: nothing to skip after it.
            let park = w_end < end;
            #[cfg(test)]
            let park = park && !self.no_park;
            while let Some(&Reverse((tick, n))) = self.wake.peek() {
                if tick >= w_end {
                    break;
                }
                self.wake.pop();
                self.wake_now(n);
            }
            self.spikes.clear();
            // The order of the neurons does not matter (it need not be canonical): a
            // neuron's window reads and writes only its own state, queue and plastic
            // synapses, and the window's spikes are sorted by (tick, neuron) before they go
            // out (`deliver_spikes`).
            // The list out of `self` while the loop runs (nothing in it but the loop touches
            // the list): its pointer and length stay in registers instead of being loaded
            // again after every `advance_neuron`.
            let mut active = std::mem::take(&mut self.active);
            let mut k = 0;
            while k < active.len() {
                let n = usize::from(active[k]);
                // A neuron already past this window with nothing due (a robust floor step
                // goes to the end of the run) has nothing to do: skip the call (exactly what
                // `advance_neuron` would do; a recorded neuron still starts its window record).
                let inputs = self.inputs[n];
                let idle = self.idle(n, inputs, w_end);
                if !idle {
                    self.advance_neuron(n, inputs, w_end, &run);
                }
                // Past the window either way (`advance_neuron` returns only there).
                let st = &self.state[n];
                if st.quiescent(&self.consts[n]) {
                    self.awake[n] = Awake::Asleep;
                    if let Some(tick) = self.pending[n].front_tick() {
                        self.wake.push(Reverse((tick, n as u8)));
                    }
                    active.swap_remove(k);
                } else if park && st.t >= end && (idle || self.idle(n, inputs, w_end)) {
                    // Idle in every later window of this run too, and not quiescent in
                    // them: its state, time and queue front stay as they are (a recurrent
                    // spike that reaches it takes it back into `active`, see `recurrent`;
                    // one queued is later than its time), so each would skip it and find
                    // it awake again. Out of the loop until the end of the run (not in the
                    // last window, where nothing is skipped after it).
                    #[cfg(test)]
                    {
                        self.parks += 1;
                    }
                    self.awake[n] = Awake::Parked;
                    self.parked.push(n as u8);
                    active.swap_remove(k);
                } else {
                    k += 1;
                }
            }
            self.active = active;
            self.now = w_end;
            if !self.spikes.is_empty() {
                self.deliver_spikes(out);
            }
        }
        for &n in &self.parked {
            let i = usize::from(n);
            if self.awake[i] == Awake::Parked {
                self.awake[i] = Awake::Active;
                self.active.push(n);
            }
        }
        self.parked.clear();
        // A neuron's last step in a window may end after the window, so its spike can come
        // out one window early; restore the global time order.
        out[first..].sort_unstable();
    }

    /// Whether neuron `n` (its input flags `inputs`) has nothing to do in a window that ends
    /// at `w_end`: already past it (a robust floor step goes to the end of the run), nothing
    /// due, and no membrane record to start (`advance_neuron` would return at once).
    #[inline]
    fn idle(&self, n: usize, inputs: u8, w_end: u64) -> bool {
        let t = self.state[n].t;
        t >= w_end && inputs & in_flag::LTP == 0 && self.pending[n].next_tick() > t
    }

    /// Advance neuron `n` (its input flags `inputs`) to `w_end` (possibly beyond it by less
    /// than one step), delivering its queued stimuli on the way.
    fn advance_neuron(&mut self, n: usize, inputs: u8, w_end: u64, run: &RunParams) {
        let c = &self.consts[n];
        let st = &mut self.state[n];
        if st.t < self.now {
            st.t = self.now;
        }
        // The neuron's flags and the run's parameters read once: the loop below writes the
        // state through a pointer the compiler cannot prove apart from these, so it would
        // load them again in every step.
        let (fan_in, exc_in) = (inputs & in_flag::FAN != 0, inputs & in_flag::EXC != 0);
        let RunParams {
            end,
            cap: cap_ticks,
            fast,
            substeps,
            record,
        } = *run;
        let record = inputs & record != 0;
        if record {
            st.hist_start(self.now);
        }
        // The tick of the queue's earliest input. The queue does not change in a step, so
        // after a step that ends before it nothing is due, and the queue is not asked again
        // (0 at the start: ask).
        let mut next_ev = 0;
        loop {
            if st.t >= next_ev {
                next_ev = loop {
                    match self.pending[n].take_due_or_next(st.t) {
                        Ok((tick, row, period, count)) => deliver(
                            st,
                            c,
                            n,
                            row,
                            (tick, period, count),
                            &self.stp,
                            &self.mm,
                            &self.params,
                            &mut self.plastic,
                        ),
                        Err(next) => break next,
                    }
                };
            }
            if st.t >= w_end {
                return;
            }
            if st.quiescent(c) {
                st.t = next_ev.min(w_end);
                continue;
            }
            let spike = match fast {
                None => st.step_reference_sub(c, substeps).then_some(st.t),
                Some(tol) => {
                    let cap = if fan_in { st.t + cap_ticks } else { u64::MAX };
                    let limit = next_ev.min(cap).min(end.max(st.t + 1));
                    // A soma at the floor may pass inhibitory inputs in one step.
                    let stop = cap.min(end.max(st.t + 1)).min(w_end.max(st.t + 1));
                    // At the floor whatever recurrent spikes come: no window cap, one step
                    // to the end of the run or the next input that is not inhibitory.
                    // (`long`, if asked, also gives the floor step's stop below: the first
                    // such input before `stop <= end.max(st.t + 1)` is `long.min(stop)`.)
                    let mut long_stop = None;
                    if st.i_mem <= I_0 && st.t >= st.free && exc_in && st.t >= st.robust_retry {
                        let long = self.pending[n]
                            .next_stop(end.max(st.t + 1), |row| inhibitory(&self.stp, n, row));
                        // Spikes not yet delivered are at or after the window start, so
                        // each pre adds at most (long − now)/gap + 1 of them.
                        let (unit, gap) = &self.exc_bound[n];
                        let most = ((long - self.now) / gap + 1) as f64;
                        let extra = unit.map(|u| u * most);
                        if long > stop && st.step_robust(c, long, &extra) {
                            if record {
                                st.hist_push(c, None);
                            }
                            continue;
                        }
                        // A failed proof changes nothing but the retry tick.
                        long_stop = Some(long.min(stop));
                    }
                    let pinned = if st.t < st.free {
                        // Refractory: every input only moves the DPIs, and a late recurrent
                        // spike needs no catch-up of the soma, so the period needs no window
                        // cap either: one step to its end (not past this run).
                        st.free.min(end.max(st.t + 1)).max(limit)
                    } else if st.i_mem <= I_0 {
                        let next = match long_stop {
                            Some(next) => next,
                            None => {
                                // Only inhibitory recurrent inputs: no window cap at the floor.
                                let stop = if exc_in { stop } else { end.max(st.t + 1) };
                                self.pending[n].next_stop(stop, |row| inhibitory(&self.stp, n, row))
                            }
                        };
                        next.max(limit)
                    } else {
                        limit
                    };
                    st.step_fast_pinned(c, limit, pinned, &tol)
                }
            };
            if record {
                st.hist_push(c, spike);
            }
            if let Some(t) = spike {
                self.spikes.push((t, n as u8));
            }
        }
    }

    /// Emit this window's spikes and send them through the connect latches.
    fn deliver_spikes(&mut self, out: &mut Vec<OutEvent>) {
        let mut spikes = std::mem::take(&mut self.spikes);
        spikes.sort_unstable();
        for &(t, pre) in &spikes {
            out.push(OutEvent {
                t_us: t * TICK_US,
                neuron: pre,
            });
            let p = usize::from(pre);
            for j in 0..self.fan_stp[p].len() {
                let post = self.fan_stp[p][j];
                self.recurrent(post, NON_PLASTIC_ROW + u16::from(pre), t);
            }
            for j in 0..self.fan_ltp[p].len() {
                let post = self.fan_ltp[p][j];
                self.recurrent(post, u16::from(pre), t);
            }
        }
        self.spikes = spikes;
    }

    fn recurrent(&mut self, post: u8, row: u16, t: u64) {
        let n = usize::from(post);
        match self.awake[n] {
            Awake::Asleep => self.wake_now(post),
            Awake::Parked => {
                // Its state changes now: back to the per-window tests.
                self.awake[n] = Awake::Active;
                self.active.push(post);
            }
            Awake::Active => {}
        }
        if self.state[n].t < t {
            // The spike lies ahead of the post (the pre's last step ended past the window):
            // queue it like a stimulus of the same synapse row, delivered on time.
            self.pending[n].push(t, row);
            return;
        }
        let st = &mut self.state[n];
        deliver(
            st,
            &self.consts[n],
            n,
            row,
            (t, 0, 1),
            &self.stp,
            &self.mm,
            &self.params,
            &mut self.plastic,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::emu::{ChipConfig, address, regular_train, testnet};

    #[test]
    fn parked_neurons_run_as_in_the_plain_loop() {
        // The test network, a 5 kHz inhibitory train into neurons 10-29 from 100 ms on (floor
        // steps to the end of a run), and runs of 1-9 windows: parking on and off give the
        // same spikes and the same neuron states, bit for bit.
        let mut a = Chip::new(2, ChipConfig::default());
        for w in testnet::words() {
            a.apply(w).expect("valid testnet word");
        }
        let mut b = a.clone();
        b.no_park = true;
        let (mut oa, mut ob) = (Vec::new(), Vec::new());
        let (mut t, mut k) = (0u64, 0u64);
        while t < 400_000 {
            let next = t + 1_280 * (1 + k % 9) + 7 * (k % 3);
            let mut s = testnet::stimuli(t, next);
            for n in 10..30u32 {
                s.extend(regular_train(
                    address(519, n),
                    5000.0,
                    0.0,
                    t.max(100_000),
                    next,
                ));
            }
            s.sort_by_key(|x| x.t_us);
            a.push_stimuli(s.iter().copied()).expect("valid stimuli");
            b.push_stimuli(s.iter().copied()).expect("valid stimuli");
            a.run_until(next, &mut oa);
            b.run_until(next, &mut ob);
            assert_eq!(oa, ob, "run to {next} µs");
            assert_eq!(format!("{:?}", a.state), format!("{:?}", b.state));
            assert_eq!(a.awake, b.awake);
            (t, k) = (next, k + 1);
        }
        assert!(oa.len() > 1000, "the network fires ({} spikes)", oa.len());
        assert!(a.parks > 1000, "neurons were parked ({})", a.parks);
        assert_eq!(b.parks, 0);
    }
}
