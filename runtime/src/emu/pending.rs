//! The queue of one neuron's pending inputs (stimuli and recurrent spikes that lie ahead of
//! it), kept as **regular trains**: a run of inputs into the same synapse row at a constant
//! tick interval, appended one after the other, is one entry `(first tick, row, count,
//! period)`. The closed loop hands the chip each 5 ms slice of a regular stimulus train at
//! once (the learning probe inhibits 35 neurons at 5 kHz, 25 inputs per neuron and slice),
//! so the queue holds one entry where it held 25, and a step that passes them scans one.
//!
//! The trains are expanded lazily, input by input, in exactly the order the individual
//! entries had (time order, equal ticks in push order; the chip's API stays "stimulus events
//! in, output events out"): entries are sorted by their first tick, equal first ticks in push
//! order; an input extends the train at the back only if it is later than every input
//! queued so far, so any input with the same tick as a train's later input was pushed after
//! it, and a train whose first input was taken goes back in front of the entries with the
//! same tick as its next input.

use std::collections::VecDeque;

/// One queued run of inputs into synapse `row`: ticks `tick + k · period`, k < `count`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Train {
    tick: u64,
    /// The tick its next input would have (`u64::MAX` while it has one input).
    next: u64,
    period: u32,
    count: u16,
    row: u16,
}

/// Pending inputs of one neuron, earliest first: the entries of `q`, then `back`.
///
/// The last entry is kept out of the `VecDeque` so that the common push, the next input of
/// the train at the back (the closed loop's regular stimulus trains), touches one small
/// struct: no length test, no wrapped index. Invariant: `back.next > horizon` unless it is
/// `u64::MAX` (a back that can no longer be extended: one input, or the queue empty, or a
/// train whose next tick some other input has passed), so `tick == back.next` already says
/// that `tick` is later than every input queued so far.
#[derive(Clone, Debug)]
pub(crate) struct Pending {
    /// Every entry but the last.
    q: VecDeque<Train>,
    /// The last entry; `count == 0` (and then `q` is empty): no entry.
    back: Train,
    /// The latest tick ever queued (a train is extended only past it).
    horizon: u64,
}

impl Default for Pending {
    fn default() -> Self {
        Pending {
            q: VecDeque::new(),
            back: Train::NONE,
            horizon: 0,
        }
    }
}

impl Pending {
    /// Queue an input into `row` at `tick`. Returns true if it is now the earliest input (the
    /// queue was empty or every queued input is later).
    #[inline]
    pub(crate) fn push(&mut self, tick: u64, row: u16) -> bool {
        // The common case, inline: the next input of the train at the back (later than
        // every queued input, by the invariant on `back.next`).
        let b = &mut self.back;
        if tick == b.next && b.row == row && b.count < u16::MAX {
            debug_assert!(tick > self.horizon);
            self.horizon = tick;
            b.count += 1;
            b.next += u64::from(b.period);
            return false;
        }
        self.push_other(tick, row)
    }

    /// The back train's next input, if [`Self::push`] would take an input into `row` at
    /// tick `tick` + `period` as its common case right now: `(period, room)`, the train's
    /// period and how many more inputs its count can take (≥ 1); `None` if the back train
    /// does not end with an input into `row` at `tick` or cannot be extended.
    #[inline]
    pub(crate) fn back_after(&self, tick: u64, row: u16) -> Option<(u64, u16)> {
        let b = &self.back;
        let period = u64::from(b.period);
        (b.next != u64::MAX && b.row == row && b.count < u16::MAX && b.next - period == tick)
            .then(|| (period, u16::MAX - b.count))
    }

    /// `k` inputs pushed in a row as the back train's next ones: exactly what `k` calls of
    /// [`Self::push`] at ticks `next, next + period, …` leave (each takes its common case,
    /// so they only move `horizon`, `count` and `next`). `k` must be at most the room
    /// [`Self::back_after`] gave.
    #[inline]
    pub(crate) fn extend_back(&mut self, k: u16) {
        if k == 0 {
            return;
        }
        let b = &mut self.back;
        debug_assert!(b.next != u64::MAX && b.count <= u16::MAX - k);
        let period = u64::from(b.period);
        self.horizon = b.next + u64::from(k - 1) * period;
        b.count += k;
        b.next += u64::from(k) * period;
    }

    /// Queue `count` (≥ 1) inputs into `row` at ticks `tick + k · period`: exactly what
    /// `count` calls of [`Self::push`] in that order leave, and the first call's answer (the
    /// later ones never make a new front: each is later than the one before). Whole runs of
    /// the back train's next inputs go in by [`Self::extend_back`], so a regular run costs a
    /// few calls, not `count`.
    ///
    /// Inline, the closed loop's cases: one input; a run into an empty queue, later than
    /// every input queued so far; a run that goes on from the back train at its period.
    #[inline]
    pub(crate) fn push_run(&mut self, tick: u64, row: u16, period: u64, count: u32) -> bool {
        if count == 1 {
            return self.push(tick, row);
        }
        let b = &mut self.back;
        if count <= u32::from(u16::MAX) && period > 0 {
            let span = u64::from(count - 1) * period;
            // The single pushes make the first input the back, the second sets the period,
            // the others extend it: that train directly.
            if b.count == 0 && tick > self.horizon && period <= u64::from(u32::MAX) {
                *b = Train {
                    tick,
                    next: tick + span + period,
                    period: period as u32,
                    count: count as u16,
                    row,
                };
                self.horizon = tick + span;
                return true;
            }
            // The first push takes its common case, the others extend the back train by
            // their count ([`Self::back_after`] gives the same period and room for them).
            if tick == b.next
                && b.row == row
                && u64::from(b.period) == period
                && u32::from(b.count) + count <= u32::from(u16::MAX)
            {
                debug_assert!(tick > self.horizon);
                b.count += count as u16;
                b.next = tick + span + period;
                self.horizon = tick + span;
                return false;
            }
        }
        self.push_run_other(tick, row, period, count)
    }

    /// [`Self::push_run`] for every other case (the same single pushes).
    #[inline(never)]
    fn push_run_other(&mut self, tick: u64, row: u16, period: u64, count: u32) -> bool {
        // An empty queue and a run later than every input queued so far, longer than a
        // train holds: its first train directly, the rest by single pushes.
        if self.back.count == 0
            && tick > self.horizon
            && count >= 2
            && period > 0
            && period <= u64::from(u32::MAX)
        {
            let k = count.min(u32::from(u16::MAX));
            self.back = Train {
                tick,
                next: tick + u64::from(k) * period,
                period: period as u32,
                count: k as u16,
                row,
            };
            self.horizon = tick + u64::from(k - 1) * period;
            let t = self.horizon;
            for j in 1..=u64::from(count - k) {
                self.push(t + j * period, row);
            }
            return true;
        }
        let first = self.push(tick, row);
        let (mut t, mut left) = (tick, count.saturating_sub(1));
        while left > 0 {
            match self.back_after(t, row) {
                Some((p, room)) if p == period => {
                    let k = u32::from(room).min(left);
                    self.extend_back(k as u16);
                    t += u64::from(k) * period;
                    left -= k;
                }
                _ => {
                    t += period;
                    self.push(t, row);
                    left -= 1;
                }
            }
        }
        first
    }

    /// [`Self::push`] for every case but extending the back train by its next input.
    #[inline(never)]
    fn push_other(&mut self, tick: u64, row: u16) -> bool {
        let later = tick > self.horizon;
        self.horizon = self.horizon.max(tick);
        let b = &mut self.back;
        if b.count == 0 {
            *b = Train::single(tick, row);
            return true;
        }
        // The back train's next input was [`Self::push`]'s case; here a single input at the
        // back becomes a train of two (the two set its period).
        if later && b.row == row && b.count == 1 && tick - b.tick <= u64::from(u32::MAX) {
            b.period = (tick - b.tick) as u32;
            b.count = 2;
            b.next = 2 * tick - b.tick;
            return false;
        }
        if b.tick <= tick {
            self.push_back(Train::single(tick, row));
            return false;
        }
        let pos = self.after_last(|e| e.tick <= tick);
        self.insert(pos, Train::single(tick, row));
        pos == 0
    }

    /// The entries, earliest first.
    #[cfg(test)]
    fn iter(&self) -> impl Iterator<Item = &Train> {
        self.q
            .iter()
            .chain((self.back.count > 0).then_some(&self.back))
    }

    /// The position after the last entry that satisfies `pred` (0 if none does).
    fn after_last(&self, pred: impl Fn(&Train) -> bool) -> usize {
        if self.back.count > 0 && pred(&self.back) {
            return self.q.len() + 1;
        }
        self.q.iter().rposition(pred).map_or(0, |p| p + 1)
    }

    /// Number of entries.
    fn entries(&self) -> usize {
        self.q.len() + usize::from(self.back.count > 0)
    }

    /// The front entry.
    #[cfg(test)]
    fn front(&self) -> Option<&Train> {
        match self.q.front() {
            Some(e) => Some(e),
            None => (self.back.count > 0).then_some(&self.back),
        }
    }

    /// Removes the front entry.
    #[inline]
    fn pop_front(&mut self) -> Option<Train> {
        match self.q.pop_front() {
            Some(e) => Some(e),
            None if self.back.count > 0 => Some(std::mem::replace(&mut self.back, Train::NONE)),
            None => None,
        }
    }

    /// Appends `e` as the new last entry (its `next` must keep the invariant).
    fn push_back(&mut self, e: Train) {
        let old = std::mem::replace(&mut self.back, e);
        if old.count > 0 {
            self.q.push_back(old);
        }
    }

    /// Inserts `e` as entry `pos` (≤ [`Self::entries`]); as the last entry it may be
    /// extended only if its next tick is later than every queued input.
    fn insert(&mut self, pos: usize, mut e: Train) {
        if pos == self.entries() {
            if e.next <= self.horizon {
                e.next = u64::MAX;
            }
            self.push_back(e);
        } else {
            self.q.insert(pos, e);
        }
    }

    /// The tick of the earliest input.
    #[inline]
    pub(crate) fn front_tick(&self) -> Option<u64> {
        let t = self.next_tick();
        (t != u64::MAX).then_some(t)
    }

    /// The tick of the earliest input, `u64::MAX` if there is none (queued ticks are below
    /// it; an empty back has that tick).
    #[inline]
    pub(crate) fn next_tick(&self) -> u64 {
        self.q.front().map_or(self.back.tick, |e| e.tick)
    }

    /// The first tick of the second entry, `u64::MAX` if there is none.
    #[inline]
    fn second_tick(&self) -> u64 {
        match self.q.len() {
            0 => u64::MAX,
            1 => self.back.tick,
            _ => self.q[1].tick,
        }
    }

    /// Takes the earliest inputs if they are due at or before `t`: `(tick, row, period,
    /// count)`, the next `count ≥ 1` inputs of the front train (ticks `tick + k · period`),
    /// as many as are due and come before every other entry, so taking them in a row keeps
    /// the order of single entries.
    #[cfg(test)]
    fn take_due(&mut self, t: u64) -> Option<(u64, u16, u64, u16)> {
        self.take_due_or_next(t).ok()
    }

    /// [`Self::take_due`], and if nothing is due, the tick of the earliest input instead
    /// (`u64::MAX` if there is none; [`Self::next_tick`]): the run loop asks for both in a
    /// row, and this reads the front once.
    #[inline]
    pub(crate) fn take_due_or_next(&mut self, t: u64) -> Result<(u64, u16, u64, u16), u64> {
        // The front is `back` if `q` is empty (an empty back's tick `u64::MAX` is never due).
        let f = self.q.front().unwrap_or(&self.back);
        if f.tick > t {
            return Err(f.tick);
        }
        if f.count == 1 {
            let f = self.pop_front().ok_or(u64::MAX)?;
            return Ok((f.tick, f.row, 0, 1));
        }
        let f = *f;
        // Inputs of the train at a tick equal to the next entry's come first (see the
        // module header), so the bound is inclusive.
        let bound = t.min(self.second_tick());
        let period = u64::from(f.period);
        let k = if bound < f.tick {
            1
        } else {
            ((bound - f.tick) / period + 1).min(u64::from(f.count)) as u16
        };
        if k == f.count {
            self.pop_front();
        } else {
            self.take_rest(k);
        }
        Ok((f.tick, f.row, period, k))
    }

    /// Drops the first `k` (< count) inputs of the front train and moves the rest behind
    /// the entries that are now earlier, in front of those at the same tick as its next
    /// input (pushed after it, see the module header).
    fn take_rest(&mut self, k: u16) {
        // The front is `back` if `q` is empty (and then there is nothing to reorder).
        let f = self.q.front_mut().unwrap_or(&mut self.back);
        f.count -= k;
        f.tick += u64::from(k) * u64::from(f.period);
        let next = f.tick;
        // With one entry (the back) the second tick is `u64::MAX`: nothing to reorder.
        if self.second_tick() < next
            && let Some(rest) = self.q.pop_front()
        {
            let pos = self.after_last(|e| e.tick < next);
            self.insert(pos, rest);
        }
    }

    /// Takes the earliest input if it is due at or before `t`: `(tick, row)`.
    #[cfg(test)]
    fn pop_due(&mut self, t: u64) -> Option<(u64, u16)> {
        let f = *self.front()?;
        if f.tick > t {
            return None;
        }
        if f.count == 1 {
            self.pop_front();
        } else {
            self.take_rest(1);
        }
        Some((f.tick, f.row))
    }

    /// The earliest input before `stop` whose row fails `passable` (e.g. one that is not
    /// inhibitory), or `stop` if there is none.
    pub(crate) fn next_stop(&self, stop: u64, passable: impl Fn(u16) -> bool) -> u64 {
        for e in &self.q {
            if e.tick >= stop {
                return stop;
            }
            if !passable(e.row) {
                return e.tick;
            }
        }
        // An empty back has tick `u64::MAX`, never before `stop`.
        let b = &self.back;
        if b.tick < stop && !passable(b.row) {
            return b.tick;
        }
        stop
    }

    /// Number of queued inputs (every input of every train).
    #[cfg(test)]
    fn len(&self) -> usize {
        self.iter().map(|e| usize::from(e.count)).sum()
    }
}

impl Train {
    /// No entry (the empty back slot; its `next` never matches a tick, and its `tick` is
    /// never due: queued ticks are below `u64::MAX`).
    const NONE: Train = Train {
        tick: u64::MAX,
        next: u64::MAX,
        period: 0,
        count: 0,
        row: 0,
    };

    fn single(tick: u64, row: u16) -> Self {
        Train {
            tick,
            next: u64::MAX,
            period: 0,
            count: 1,
            row,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The queue before trains: one entry per input, appended in time order or inserted
    /// after the entries at or before its tick.
    #[derive(Default)]
    struct Singles(VecDeque<(u64, u16)>);

    impl Singles {
        fn push(&mut self, tick: u64, row: u16) -> bool {
            let q = &mut self.0;
            if q.back().is_none_or(|&(t, _)| t <= tick) {
                q.push_back((tick, row));
                return q.len() == 1;
            }
            let pos = q.iter().rposition(|&(t, _)| t <= tick).map_or(0, |p| p + 1);
            q.insert(pos, (tick, row));
            pos == 0
        }

        fn pop_due(&mut self, t: u64) -> Option<(u64, u16)> {
            if self.0.front()?.0 > t {
                return None;
            }
            self.0.pop_front()
        }
    }

    proptest! {
        /// Regular runs on a few rows, interleaved with single inputs (some behind the
        /// queue's back, like a recurrent spike) and partial drains: the trains give the
        /// same inputs in the same order, the same "new front" answers and the same
        /// pass-through stops.
        #[test]
        fn trains_behave_like_single_entries(
            ops in prop::collection::vec((0u8..6, 0u64..40, 0u16..3), 1..200)
        ) {
            let (mut p, mut s) = (Pending::default(), Singles::default());
            let (mut clock, mut now) = (0u64, 0u64);
            for (op, dt, r) in ops {
                let row = 514 + r;
                match op {
                    // A regular run of 1-12 inputs every 2-4 ticks on one row.
                    0 | 1 => {
                        for k in 0..=(dt % 12) {
                            let t = clock + k * (2 + u64::from(r));
                            prop_assert_eq!(p.push(t, row), s.push(t, row));
                        }
                        clock += dt;
                    }
                    // A single input anywhere from now on.
                    2 | 3 => {
                        let t = now + dt;
                        prop_assert_eq!(p.push(t, row), s.push(t, row));
                        clock = clock.max(t);
                    }
                    // Take what is due in runs (as the chip does).
                    4 => {
                        now += dt;
                        while let Some((t0, row, p, k)) = p.take_due(now) {
                            for i in 0..u64::from(k) {
                                prop_assert_eq!(s.pop_due(now), Some((t0 + i * p, row)));
                            }
                        }
                        prop_assert!(s.pop_due(now).is_none());
                        // Nothing due: the earliest input's tick instead.
                        prop_assert_eq!(p.take_due_or_next(now),
                            Err(s.0.front().map_or(u64::MAX, |e| e.0)));
                    }
                    // Take what is due a little later, one by one.
                    _ => {
                        now += dt;
                        prop_assert_eq!(p.next_stop(now + 5, |x| x != 515),
                            s.0.iter().take_while(|e| e.0 < now + 5).find(|e| e.1 == 515)
                                .map_or(now + 5, |e| e.0));
                        loop {
                            let (a, b) = (p.pop_due(now), s.pop_due(now));
                            prop_assert_eq!(a, b);
                            if a.is_none() { break; }
                        }
                    }
                }
                prop_assert_eq!(p.front_tick(), s.0.front().map(|e| e.0));
                prop_assert_eq!(p.len(), s.0.len());
                // The invariant the inline push relies on.
                prop_assert!(p.back.next == u64::MAX || p.back.next > p.horizon);
                prop_assert!(p.back.count > 0 || p.q.is_empty());
            }
            loop {
                let (a, b) = (p.pop_due(u64::MAX), s.pop_due(u64::MAX));
                prop_assert_eq!(a, b);
                if a.is_none() { break; }
            }
        }
    }

    proptest! {
        /// `push_run` leaves the queue and answer of its single pushes, on queues with
        /// trains, singles and partly taken entries (runs that extend the back train, go on
        /// from it at its next tick, start behind it, overlap it, on the same row or another;
        /// periods 1-4 ticks).
        #[test]
        fn a_run_is_its_single_pushes(
            ops in prop::collection::vec(
                (0u8..6, 0u64..60, 1u64..5, 1u32..70, 0u16..2), 1..60)
        ) {
            let (mut p, mut s) = (Pending::default(), Pending::default());
            let mut now = 0u64;
            for (op, dt, period, count, r) in ops {
                let row = 516 + r;
                match op {
                    0..=3 => {
                        // Op 3: at the back train's next tick if it has one (a run that may go
                        // on from it: the same row and period or not).
                        let tick = match s.back.next {
                            n if op == 3 && n != u64::MAX => n,
                            _ => now + dt,
                        };
                        let want = (0..u64::from(count))
                            .map(|k| s.push(tick + k * period, row))
                            .collect::<Vec<_>>();
                        prop_assert!(want[1..].iter().all(|&w| !w));
                        prop_assert_eq!(p.push_run(tick, row, period, count), want[0]);
                    }
                    _ => {
                        now += dt;
                        while let Some(a) = p.take_due(now) {
                            prop_assert_eq!(Some(a), s.take_due(now));
                        }
                        prop_assert!(s.take_due(now).is_none());
                    }
                }
                prop_assert_eq!(format!("{p:?}"), format!("{s:?}"));
            }
        }
    }

    #[test]
    fn a_run_longer_than_a_train_holds_is_its_single_pushes() {
        let (mut p, mut s) = (Pending::default(), Pending::default());
        assert!(p.push_run(5, 516, 2, 70_000));
        assert!(s.push(5, 516));
        for k in 1..70_000u64 {
            assert!(!s.push(5 + 2 * k, 516));
        }
        assert_eq!(format!("{p:?}"), format!("{s:?}"));
        assert_eq!(p.len(), 70_000);
    }

    #[test]
    fn a_run_that_fills_the_back_train_is_its_single_pushes() {
        // A run that goes on from a back train its count can take only in part.
        for more in [5u32, 6, 7, 100] {
            let (mut p, mut s) = (Pending::default(), Pending::default());
            assert!(p.push_run(5, 516, 2, 65_530));
            assert!(s.push(5, 516));
            for k in 1..65_530u64 {
                assert!(!s.push(5 + 2 * k, 516));
            }
            let next = 5 + 2 * 65_530;
            assert!(!p.push_run(next, 516, 2, more));
            for k in 0..u64::from(more) {
                assert!(!s.push(next + 2 * k, 516));
            }
            assert_eq!(format!("{p:?}"), format!("{s:?}"));
        }
    }

    fn drain(p: &mut Pending) -> Vec<(u64, u16)> {
        std::iter::from_fn(|| p.pop_due(u64::MAX)).collect()
    }

    #[test]
    fn a_regular_run_is_one_entry_and_comes_out_input_by_input() {
        let mut p = Pending::default();
        assert!(p.push(100, 516));
        for k in 1..25 {
            assert!(!p.push(100 + 20 * k, 516));
        }
        assert_eq!((p.entries(), p.len()), (1, 25));
        assert_eq!(p.next_stop(1000, |r| r >= 516), 1000);
        assert_eq!(p.next_stop(1000, |r| r < 516), 100);
        assert_eq!(p.pop_due(99), None);
        assert_eq!(p.pop_due(100), Some((100, 516)));
        assert_eq!(p.front_tick(), Some(120));
        let rest = drain(&mut p);
        assert_eq!(rest.len(), 24);
        assert!(
            rest.iter()
                .zip(1..)
                .all(|(&(t, r), k)| t == 100 + 20 * k && r == 516)
        );
    }

    #[test]
    fn interleaved_inputs_come_out_in_the_order_of_single_entries() {
        // The same inputs queued one entry each (a stable sort by tick) and as trains.
        let mut inputs: Vec<(u64, u16)> = Vec::new();
        inputs.extend((0..10).map(|k| (50 + 20 * k, 516)));
        inputs.push((95, 300));
        inputs.push((110, 300));
        inputs.push((110, 516));
        inputs.extend((0..4).map(|k| (200 + 7 * k, 515)));
        inputs.push((60, 2));
        let mut p = Pending::default();
        for &(t, r) in &inputs {
            p.push(t, r);
        }
        let mut want = inputs.clone();
        want.sort_by_key(|&(t, _)| t);
        assert_eq!(drain(&mut p), want);
    }
}
