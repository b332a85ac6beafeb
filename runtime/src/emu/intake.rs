//! Stimulus intake: stimuli into the per-neuron input queues (one by one, the closed loop's
//! event slices, and regular trains), with the wake-ups of sleeping neurons.

use std::cmp::Reverse;

use crate::interface::StimulusTrains;

use super::schedule::Awake;
use super::{Chip, EmuError, STIMULUS_END, Stimulus, TICK_US, addr_neuron, addr_row};

/// [`Chip::push_trains`] merges the runs of at most this many (train, target) pairs into one
/// neuron (the merge costs O(pairs) per run); beyond it sorts that neuron's inputs.
const MERGE_MAX: usize = 8;

/// [`Chip::push_events`]'s shortcut for one neuron: the µs time and address of the next
/// input of its back train (the one [`Pending::push`] would take in its common case), and
/// how many more inputs the train takes (`room` when armed, `left` still).
#[derive(Clone, Copy, Debug)]
pub(super) struct PushFast {
    next_us: u64,
    period_us: u64,
    key: u32,
    room: u16,
    left: u16,
}

impl PushFast {
    /// Disarmed for neuron `n`: the key is an address of another neuron (`n ^ 1`), which no
    /// input of `n` has.
    pub(super) fn disarmed(n: usize) -> Self {
        PushFast {
            next_us: u64::MAX,
            period_us: 0,
            key: (n as u32) ^ 1,
            room: 0,
            left: 0,
        }
    }
}

impl Chip {
    /// Queue one stimulus. It must not be earlier than the chip's time.
    #[inline]
    pub fn push_stimulus(&mut self, s: Stimulus) -> Result<(), EmuError> {
        if s.addr >= STIMULUS_END {
            return Err(EmuError::BadAddress(s.addr));
        }
        let tick = tick_of(s.t_us);
        if tick < self.now {
            return Err(EmuError::InThePast {
                t_us: s.t_us,
                now_us: self.now_us(),
            });
        }
        self.enqueue(tick, s.addr);
        Ok(())
    }

    /// Queues a checked stimulus (address below `STIMULUS_END`, tick not in the past).
    #[inline]
    fn enqueue(&mut self, tick: u64, addr: u32) {
        let n = addr_neuron(addr);
        let front = self.pending[n].push(tick, addr_row(addr));
        self.wake_for(n, tick, front);
    }

    /// After a push into neuron `n`'s queue at `tick`: if that made the queue's front
    /// (`front`) and the neuron sleeps, a wake-up entry for it. (A sleeping neuron already
    /// has one at or before its queue's front.)
    #[inline]
    fn wake_for(&mut self, n: usize, tick: u64, front: bool) {
        if front && self.awake[n] == Awake::Asleep {
            self.wake.push(Reverse((tick, n as u8)));
        }
    }

    /// Queue stimuli given as `(t_us, addr)` pairs (the closed loop's form), in order, as
    /// [`Self::push_stimulus`] one by one; stops at the first one it rejects (those before it
    /// stay queued).
    ///
    /// The closed loop's regular trains (the learning probe inhibits ≈ 70 neurons at 5 kHz:
    /// 25 inputs per neuron and 5 ms slice, interleaved over the neurons) make most inputs
    /// the next one of their neuron's back train, which [`Pending::push`] takes in its common
    /// case. Here such an input is recognised by its µs time and address alone
    /// ([`PushFast`]: no range test, no tick division) and only counted; the count goes into
    /// the queue in one [`Pending::extend_back`] before anything else touches that neuron's
    /// queue and at the end of the call, so the queues and wake-ups are exactly those of
    /// single pushes.
    pub fn push_events(&mut self, events: &[(u64, u32)]) -> Result<(), EmuError> {
        let r = self.push_events_inner(events);
        for &n in &self.push_armed {
            let n = usize::from(n);
            let f = &mut self.push_fast[n];
            self.pending[n].extend_back(f.room - f.left);
            *f = PushFast::disarmed(n);
        }
        self.push_armed.clear();
        r
    }

    /// [`Self::push_events`] up to the final flush of the shortcut counts.
    #[inline]
    fn push_events_inner(&mut self, events: &[(u64, u32)]) -> Result<(), EmuError> {
        // One range test instead of two: `tick_of(t_us) >= now` exactly if `t_us >= lo`
        // (⌈t/10⌉ ≥ now ⟺ t > 10 (now − 1)), and `t_us + 9` does not overflow if also
        // `t_us − lo <= span`; then the tick is `(t_us + 9) / 10` (as in `tick_of`).
        let lo = (self.now * TICK_US).saturating_sub(TICK_US - 1);
        let span = u64::MAX - (TICK_US - 1) - lo;
        // The shortcut is armed only for a train whose next input may come in this call
        // (the closed loop's events are in time order; if they are not, an input only
        // misses the shortcut).
        let last_us = events.last().map_or(0, |e| e.0);
        for &(t_us, addr) in events {
            let n = addr_neuron(addr);
            let f = &mut self.push_fast[n];
            // An armed key is a checked address of neuron `n`, a disarmed one belongs to
            // another neuron, so a match is the armed train's next input: its tick is that
            // train's next, later than every input queued (so not in the past).
            if t_us == f.next_us && addr == f.key {
                f.next_us += f.period_us;
                f.left -= 1;
                if f.left == 0 {
                    f.key = PushFast::disarmed(n).key;
                }
                continue;
            }
            // Anything else: the counted inputs go into the queue first (a disarmed entry
            // has no room).
            if f.room > 0 {
                self.pending[n].extend_back(f.room - f.left);
                *f = PushFast::disarmed(n);
            }
            if addr >= STIMULUS_END || t_us.wrapping_sub(lo) > span {
                // Rejected, or the tick needs `div_ceil`: the checked path.
                self.push_stimulus(Stimulus { t_us, addr })?;
                continue;
            }
            #[allow(clippy::manual_div_ceil)]
            let tick = (t_us + (TICK_US - 1)) / TICK_US;
            self.enqueue(tick, addr);
            // Arm the shortcut if this input is now the last of a train its next input
            // extends: that input is `period` ticks, i.e. exactly `10 period` µs, later
            // (⌈(t + 10 p)/10⌉ = ⌈t/10⌉ + p).
            let row = addr_row(addr);
            if let Some((period, room)) = self.pending[n].back_after(tick, row) {
                // `period < 2^32` and `room < 2^16`: below 2^63 µs `next_us` cannot overflow.
                let period_us = period * TICK_US;
                if t_us < 1 << 63 && t_us + period_us <= last_us {
                    self.push_fast[n] = PushFast {
                        next_us: t_us + period_us,
                        period_us,
                        key: addr,
                        room,
                        left: room,
                    };
                    self.push_armed.push(n as u8);
                }
            }
        }
        Ok(())
    }

    /// Queue a slice's stimuli given as regular trains: exactly what [`Self::push_events`]
    /// on their expanded form ([`StimulusTrains::expand`]) does (the same queues, wake-ups
    /// and result), without expanding them where no input is rejected.
    ///
    /// Neurons are independent here: a push reads and writes only its neuron's queue, and
    /// adds to the wake-up heap, whose pops depend only on its contents (`(tick, neuron)`
    /// pairs), not on the order they came in. So each neuron gets its own inputs in the
    /// expanded form's order, neuron after neuron. A neuron reached by exactly one (train,
    /// target) pair gets the train as one run (as [`Self::push_segment`] gives it). A neuron reached by
    /// several (two trains, or two targets of one, into it: their interleaving matters) gets
    /// their runs merged in the expanded order ([`Self::push_merged`]). If any input would be
    /// rejected (bad address, in the past) the whole slice goes the expanded way, which
    /// stops at the first one in event order.
    pub fn push_trains(&mut self, s: &StimulusTrains) -> Result<(), EmuError> {
        let lo = (self.now * TICK_US).saturating_sub(TICK_US - 1);
        // Count the (train, target) pairs per neuron, and check that no input is rejected
        // (`first_us >= lo`: no tick in the past; times below 2^62 µs: no overflow below).
        let mut checked = true;
        for (t, targets) in s.iter() {
            let last = u64::from(t.count - 1)
                .checked_mul(t.period_us)
                .and_then(|d| d.checked_add(t.first_us));
            checked &= t.first_us >= lo && last.is_some_and(|l| l < 1 << 62);
            for &a in targets {
                checked &= a < STIMULUS_END;
                self.train_hits[addr_neuron(a)] += 1;
            }
        }
        if !checked {
            for (_, targets) in s.iter() {
                for &a in targets {
                    self.train_hits[addr_neuron(a)] = 0;
                }
            }
            let (mut ev, mut spikes) = (
                std::mem::take(&mut self.train_rest),
                std::mem::take(&mut self.train_spikes),
            );
            ev.clear();
            s.expand_with(&mut ev, &mut spikes);
            let r = self.push_events(&ev);
            (self.train_rest, self.train_spikes) = (ev, spikes);
            return r;
        }
        // A neuron with one pair gets its run now (its count goes back to 0); the pairs of
        // the others are kept, in the expanded form's order at equal times (train, then
        // target), for the merge.
        let mut multi = std::mem::take(&mut self.train_multi);
        for (i, (t, targets)) in s.iter().enumerate() {
            // [`Self::push_segment`] of the whole train, its tests once per train.
            let whole = whole_ticks(t.period_us, t.count);
            let (tick, period) = (tick_of(t.first_us), t.period_us / TICK_US);
            for &a in targets {
                let n = addr_neuron(a);
                if self.train_hits[n] == 1 {
                    self.train_hits[n] = 0;
                    let row = addr_row(a);
                    if whole {
                        let front = self.pending[n].push_run(tick, row, period, t.count);
                        self.wake_for(n, tick, front);
                    } else {
                        self.push_each(n, row, t.first_us, t.period_us, t.count);
                    }
                } else {
                    multi.push((n as u8, i as u32, a));
                }
            }
        }
        if !multi.is_empty() {
            // Stable: each neuron's pairs stay in the expanded form's order.
            multi.sort_by_key(|e| e.0);
            for group in multi.chunk_by(|a, b| a.0 == b.0) {
                let n = usize::from(group[0].0);
                self.train_hits[n] = 0;
                self.push_merged(n, s, group);
            }
            multi.clear();
        }
        self.train_multi = multi;
        Ok(())
    }

    /// `count` checked inputs into neuron `n`'s synapse row `row` at `t_us + k · period_us`,
    /// as [`Self::enqueue`] one by one: one [`Pending::push_run`] if the µs period is whole
    /// ticks (`10 p` µs: the ticks `⌈t/10⌉ + k p` are then regular too; the run's later
    /// inputs never make a new front, so its wake-up is the first one's), else input by input.
    #[inline(always)]
    fn push_segment(&mut self, n: usize, row: u16, t_us: u64, period_us: u64, count: u32) {
        if whole_ticks(period_us, count) {
            let tick = tick_of(t_us);
            let front = self.pending[n].push_run(tick, row, period_us / TICK_US, count);
            self.wake_for(n, tick, front);
        } else {
            self.push_each(n, row, t_us, period_us, count);
        }
    }

    /// [`Self::push_segment`] of a period that is not whole ticks: input by input.
    #[inline(never)]
    fn push_each(&mut self, n: usize, row: u16, t_us: u64, period_us: u64, count: u32) {
        for k in 0..u64::from(count) {
            let tick = tick_of(t_us + k * period_us);
            let front = self.pending[n].push(tick, row);
            self.wake_for(n, tick, front);
        }
    }

    /// Neuron `n`'s inputs from the pairs `group` (neuron, train index, address; in the
    /// expanded form's order at equal times: by train, then target) of slice `s`, in the
    /// expanded order.
    ///
    /// Where every pair's times strictly increase (a period > 0, or one spike) the pairs'
    /// runs are merged: each maximal stretch of one pair's inputs before every other pair's
    /// next one is one [`Self::push_segment`]. Otherwise (a train of several spikes at one
    /// time, whose targets interleave spike by spike), or beyond [`MERGE_MAX`] pairs (a train
    /// split into many short ones), the neuron's part of the expansion is built and pushed
    /// input by input.
    fn push_merged(&mut self, n: usize, s: &StimulusTrains, group: &[(u8, u32, u32)]) {
        let m = group.len();
        let rising = group.iter().all(|&(_, i, _)| {
            let (t, _) = s.train(i as usize);
            t.count == 1 || t.period_us > 0
        });
        if m > MERGE_MAX || !rising {
            self.push_expanded(n, s, group);
            return;
        }
        // Per pair its next input's time and how many are left.
        let mut next = [0u64; MERGE_MAX];
        let mut left = [0u32; MERGE_MAX];
        for (p, &(_, i, _)) in group.iter().enumerate() {
            let (t, _) = s.train(i as usize);
            (next[p], left[p]) = (t.first_us, t.count);
        }
        loop {
            // The pair with the earliest next input (equal times: the first pair, i.e. the
            // earlier train, or the earlier target of the same train).
            let mut p = usize::MAX;
            for q in 0..m {
                if left[q] > 0 && (p == usize::MAX || next[q] < next[p]) {
                    p = q;
                }
            }
            if p == usize::MAX {
                return;
            }
            // Its inputs go first while they are before every other pair's next input (at
            // the same time as an earlier pair's: none, that one would be first; as a later
            // pair's: they come first).
            let mut bound = u64::MAX;
            for q in 0..m {
                if q != p && left[q] > 0 {
                    bound = bound.min(next[q] + u64::from(q > p));
                }
            }
            let (t, _) = s.train(group[p].1 as usize);
            let k = match t.period_us {
                // One spike (its period is 0).
                0 => 1,
                d => left[p].min((bound - next[p]).div_ceil(d).min(u64::from(u32::MAX)) as u32),
            };
            let row = addr_row(group[p].2);
            self.push_segment(n, row, next[p], t.period_us, k);
            next[p] += u64::from(k) * t.period_us;
            left[p] -= k;
        }
    }

    /// [`Self::push_merged`]'s general case: neuron `n`'s part of the expanded form
    /// ([`StimulusTrains::expand_with`] restricted to the pairs `group`), pushed input by
    /// input.
    #[cold]
    fn push_expanded(&mut self, n: usize, s: &StimulusTrains, group: &[(u8, u32, u32)]) {
        // (time, first pair of the spike's train): the trains' spikes sorted by (time,
        // train), as the expansion sorts them (the first pairs are in train order).
        let mut spikes = std::mem::take(&mut self.train_spikes);
        spikes.clear();
        for (p, &(_, i, _)) in group.iter().enumerate() {
            if p > 0 && group[p - 1].1 == i {
                continue;
            }
            let (t, _) = s.train(i as usize);
            spikes.extend((0..u64::from(t.count)).map(|k| (t.first_us + k * t.period_us, p)));
        }
        spikes.sort_unstable();
        for &(t_us, first) in &spikes {
            let tick = tick_of(t_us);
            let i = group[first].1;
            for &(_, _, a) in group[first..].iter().take_while(|e| e.1 == i) {
                let front = self.pending[n].push(tick, addr_row(a));
                self.wake_for(n, tick, front);
            }
        }
        self.train_spikes = spikes;
    }

    /// Queue many stimuli (any order).
    pub fn push_stimuli(&mut self, s: impl IntoIterator<Item = Stimulus>) -> Result<(), EmuError> {
        for x in s {
            self.push_stimulus(x)?;
        }
        Ok(())
    }
}

/// Whether `count` inputs `period_us` apart fall on ticks `period_us / 10` apart (one input,
/// or a period of whole ticks: `⌈(t + 10 p k)/10⌉ = ⌈t/10⌉ + p k`).
#[inline]
fn whole_ticks(period_us: u64, count: u32) -> bool {
    count == 1 || (period_us > 0 && period_us.is_multiple_of(TICK_US))
}

/// The tick a stimulus at `t_us` is delivered at: the first at or after it, `⌈t_us / 10⌉`.
/// The same value as `t_us.div_ceil(TICK_US)`, in fewer instructions (one add instead of
/// the remainder test) where `t_us + 9` does not overflow.
#[inline]
fn tick_of(t_us: u64) -> u64 {
    match t_us.checked_add(TICK_US - 1) {
        #[allow(clippy::manual_div_ceil)]
        Some(u) => u / TICK_US,
        None => t_us.div_ceil(TICK_US),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::emu::{ChipConfig, address};

    /// Interleaved regular trains (µs periods that are and are not whole ticks), single
    /// inputs, bad addresses and inputs in the past, in the closed loop's form.
    fn events(
        trains: &[(u32, u64, u64, u16)],
        singles: &[(u64, u32)],
        offset: u64,
    ) -> Vec<(u64, u32)> {
        let mut v: Vec<(u64, u32)> = singles.iter().map(|&(t, a)| (t + offset, a)).collect();
        for &(addr, t0, p, n) in trains {
            v.extend((0..u64::from(n)).map(|k| (offset + t0 + k * p, addr)));
        }
        v.sort_by_key(|e| e.0);
        v
    }

    /// One train of a test slice: targets as (neuron, row), first µs, period µs, count.
    type TrainSpec = (Vec<(u32, u32)>, u64, u64, u32);

    /// A test slice in train form, offset by `offset` µs.
    fn trains_of(spec: &[TrainSpec], offset: u64) -> StimulusTrains {
        let mut s = StimulusTrains::new();
        for (targets, t0, p, c) in spec {
            let a: Vec<u32> = targets.iter().map(|&(n, row)| address(row, n)).collect();
            s.push(offset + t0, *p, *c, &a);
        }
        s
    }

    /// Two chips after pushing the same inputs two ways: the same result, the same queues
    /// and the same wake-up entries.
    fn same_pushes(
        a: &Chip,
        b: &Chip,
        ra: &Result<(), EmuError>,
        rb: &Result<(), EmuError>,
    ) -> Result<(), proptest::test_runner::TestCaseError> {
        proptest::prop_assert_eq!(format!("{ra:?}"), format!("{rb:?}"));
        proptest::prop_assert_eq!(format!("{:?}", a.pending), format!("{:?}", b.pending));
        proptest::prop_assert_eq!(
            a.wake.clone().into_sorted_vec(),
            b.wake.clone().into_sorted_vec()
        );
        Ok(())
    }

    /// Chips `a` (trains) and `b` (expanded events) after the same slices: the same
    /// results, queues, wake-ups, output spikes and neuron states.
    fn trains_vs_events(
        spec: &[TrainSpec],
        batches: u64,
        late: bool,
        cfg: ChipConfig,
    ) -> Result<usize, proptest::test_runner::TestCaseError> {
        let mut a = Chip::new(1, cfg);
        let mut b = a.clone();
        let (mut oa, mut ob) = (Vec::new(), Vec::new());
        for k in 0..batches {
            let mut s = trains_of(spec, k * 5000);
            if late && k > 0 {
                // An input in the past: rejected, the slice goes the expanded way.
                s.push(3, 0, 1, &[address(512, 1)]);
            }
            let mut ev = Vec::new();
            s.expand(&mut ev);
            let ra = a.push_trains(&s);
            let rb = b.push_events(&ev);
            same_pushes(&a, &b, &ra, &rb)?;
            proptest::prop_assert!(a.train_multi.is_empty());
            proptest::prop_assert!(a.train_hits.iter().all(|&h| h == 0));
            a.run_until(k * 5000 + 4000, &mut oa);
            b.run_until(k * 5000 + 4000, &mut ob);
            proptest::prop_assert_eq!(&oa, &ob);
            proptest::prop_assert_eq!(format!("{:?}", a.state), format!("{:?}", b.state));
        }
        a.run_until(batches * 5000 + 20_000, &mut oa);
        b.run_until(batches * 5000 + 20_000, &mut ob);
        proptest::prop_assert_eq!(&oa, &ob);
        proptest::prop_assert_eq!(format!("{:?}", a.state), format!("{:?}", b.state));
        Ok(oa.len())
    }

    #[test]
    fn trains_drive_spikes_as_their_events_do() {
        // Excitatory 5 kHz into two neurons (one also with an overlapping 3 kHz train of
        // a period that is not whole ticks), inhibition into a third.
        let spec = vec![
            (vec![(0, 512), (1, 512)], 0, 200, 25),
            (vec![(1, 513)], 7, 333, 15),
            (vec![(2, 516), (0, 300)], 100, 200, 24),
        ];
        for cfg in [ChipConfig::default(), ChipConfig::reference()] {
            let spikes = trains_vs_events(&spec, 4, false, cfg).expect("identical");
            assert!(spikes > 0, "the case drives spikes");
        }
    }

    proptest::proptest! {
        /// `push_trains` gives what `push_events` on the expanded form gives: random trains
        /// into a few neurons (several targets, the same neuron twice, overlapping trains,
        /// µs periods that are and are not whole ticks, bad addresses, an input in the
        /// past), over several slices with runs in between.
        #[test]
        fn push_trains_is_push_events_of_the_expansion(
            spec in proptest::collection::vec(
                (
                    proptest::collection::vec(
                        (0u32..5, proptest::sample::select(vec![300u32, 301, 512, 513, 516, 519, 2])),
                        1..4,
                    ),
                    0u64..400,
                    proptest::sample::select(vec![10u64, 20, 200, 15, 7, 1000, 0, 333]),
                    1u32..40,
                ),
                0..7,
            ),
            bad in proptest::bool::weighted(0.1),
            batches in 1u64..4,
            late in proptest::bool::weighted(0.2),
        ) {
            let mut spec = spec;
            if bad && !spec.is_empty() {
                spec[0].0.push((1, 520));
            }
            trains_vs_events(&spec, batches, late, ChipConfig::default())?;
        }
    }

    proptest::proptest! {
        /// The merge of many pairs into few neurons (split trains as the interface's rounded
        /// periods give them, single spikes, the same neuron twice in one train, periods of
        /// 0 µs, more pairs into a neuron than the merge takes) gives the expanded order too.
        #[test]
        fn push_trains_merges_pairs_in_the_expanded_order(
            spec in proptest::collection::vec(
                (
                    proptest::collection::vec(
                        (0u32..2, proptest::sample::select(vec![300u32, 512, 516, 2])),
                        1..3,
                    ),
                    0u64..2000,
                    proptest::sample::select(vec![10u64, 200, 1250, 333, 7, 0]),
                    1u32..6,
                ),
                1..20,
            ),
            batches in 1u64..3,
        ) {
            trains_vs_events(&spec, batches, false, ChipConfig::default())?;
        }
    }

    proptest::proptest! {
        /// `push_events` (with its shortcut for the next input of a back train) leaves the
        /// queues, the wake-ups and the result of pushing the same inputs one by one.
        #[test]
        fn push_events_queues_what_single_pushes_queue(
            trains in proptest::collection::vec(
                (
                    (0u32..4, proptest::sample::select(vec![300u32, 301, 516, 519, 2, 520])),
                    0u64..400,
                    proptest::sample::select(vec![10u64, 20, 200, 15, 7, 1000]),
                    1u16..40,
                ),
                0..6,
            ),
            singles in proptest::collection::vec((0u64..3000, 0u32..44), 0..12),
            batches in 1u64..3,
            late in proptest::bool::ANY,
        ) {
            let trains: Vec<(u32, u64, u64, u16)> = trains
                .iter()
                .map(|&((n, row), t0, p, c)| (address(row, n), t0, p, c))
                .collect();
            let singles: Vec<(u64, u32)> = singles
                .iter()
                .map(|&(t, a)| (t, address(a / 4 + 510, a % 4)))
                .collect();
            let mut a = Chip::new(1, ChipConfig::default());
            let mut b = a.clone();
            let mut out = Vec::new();
            for k in 0..batches {
                let mut ev = events(&trains, &singles, k * 5000);
                if late && k > 0 {
                    // An input in the past is rejected, the ones before it stay queued.
                    ev.insert(ev.len() / 2, (0, 5));
                }
                let ra = a.push_events(&ev);
                let mut rb = Ok(());
                for &(t_us, addr) in &ev {
                    rb = b.push_stimulus(Stimulus { t_us, addr });
                    if rb.is_err() {
                        break;
                    }
                }
                same_pushes(&a, &b, &ra, &rb)?;
                proptest::prop_assert!(a.push_armed.is_empty());
                // Run a little of the first batch, so the next one finds queues partly taken.
                a.run_until(k * 5000 + 1000, &mut out);
                b.run_until(k * 5000 + 1000, &mut out);
            }
        }
    }
}
