//! The paper's controller (`examples/controller.snn`) block by block, in open loop, on emulated
//! chips 1, 2 and 3: each chip is profiled (the paper's 200 Hz protocol, under the controller's
//! own biases), the controller is compiled with mismatch-aware placement from that chip's own
//! profile, and a fresh chip with the same seed is programmed by replaying the image's AER
//! words. The test then plays the host: it
//! drives the image's routes itself (tonic routes always on, the sensor bin's route, goal and
//! freeze commands) with regular trains, adds extra stimuli to impose a command, and reads each
//! population's spikes through the image's logical -> physical map. Assertions are bounds on
//! rates and times (measured by the surveys of `runtime/examples/survey_blocks.rs`, asserted
//! with 2x margins), never exact
//! spike counts.
//!
//! The design under test (the comments of the file): every active neuron saturates (refractory
//! 8 ms), inhibition is slow (150 ms), Delta and Transformation are built by double inhibition
//! (Transformation's columns are released by `ms_inv`, the inverted copy of Ms), Ms is a
//! tonic-driven winner-take-all that holds a converged command by itself, and the command m
//! drives exactly mr[0..=2m+1].

mod common;

use std::collections::BTreeMap;
use std::sync::OnceLock;

use common::compile_for;
use snn_compiler::PlaceStrategy;
use snn_rolls::program;
use snn_rolls::{ChipImage, RouteSource};
use snn_runtime::emu::{Chip, ChipConfig, OutEvent, Stimulus, regular_train};

/// The chip seeds every block is checked on.
pub(crate) const SEEDS: [u64; 3] = [1, 2, 3];

/// The kick that imposes a command: a train on virtual row 515 of ms[m] (the row of the tonic
/// drive), its rate and duration. 300 ms at 1 kHz imposes any command on every chip, also over
/// an established one; a 100 ms kick does not always displace one (the old winner's inhibition
/// decays with 150 ms: chip 1 falls back from 4 to 3), and a 400 Hz kick loses against chip 1's
/// ms[3] even from rest (measured with a survey of kick rates and lengths, since removed).
const KICK_ROW: u16 = 515;
const KICK_HZ: f64 = 1000.0;
const KICK_MS: u64 = 300;

/// The image of chip `seed` (profiling costs a second or so, so each chip is compiled once).
fn image(seed: u64) -> &'static ChipImage {
    static IMAGES: [OnceLock<ChipImage>; 3] = [const { OnceLock::new() }; 3];
    let k = SEEDS.iter().position(|&s| s == seed).expect("a known seed");
    IMAGES[k].get_or_init(|| compile_for(seed, PlaceStrategy::Mismatch))
}

/// What the host is doing during one segment.
#[derive(Clone, Debug, Default)]
pub(crate) struct Drive {
    /// The sensor bin (feedback neuron) stimulated, if any.
    bin: Option<u32>,
    /// The goal command's value, if set.
    goal: Option<u32>,
    /// The freeze_feedback switch.
    freeze: bool,
    /// Extra stimuli: (population, index, virtual row, rate Hz), e.g. to impose an ms command.
    extra: Vec<(&'static str, usize, u16, f64)>,
}

impl Drive {
    /// Feedback bin `f` and goal `g`, nothing else.
    pub(crate) fn at(f: u32, g: u32) -> Self {
        Drive {
            bin: Some(f),
            goal: Some(g),
            ..Drive::default()
        }
    }

    /// This drive plus the kick that imposes command `m`.
    fn kick(&self, m: usize) -> Self {
        let mut d = self.clone();
        d.extra.push(("ms", m, KICK_ROW, KICK_HZ));
        d
    }
}

/// Spike rates per population over a window, Hz, by logical index.
#[derive(Clone, Debug, Default)]
pub(crate) struct Rates(pub(crate) BTreeMap<String, Vec<f64>>);

impl Rates {
    pub(crate) fn of(&self, pop: &str) -> &[f64] {
        self.0
            .get(pop)
            .map(Vec::as_slice)
            .unwrap_or_else(|| panic!("no population {pop}"))
    }

    fn at(&self, pop: &str, i: usize) -> f64 {
        self.of(pop)[i]
    }

    /// Indices of the neurons of `pop` firing above `hz`.
    fn active(&self, pop: &str, hz: f64) -> Vec<usize> {
        let v = self.of(pop);
        (0..v.len()).filter(|&i| v[i] > hz).collect()
    }

    /// Highest rate of `pop` outside the indices `except`.
    fn max_except(&self, pop: &str, except: &[usize]) -> f64 {
        let v = self.of(pop);
        (0..v.len())
            .filter(|i| !except.contains(i))
            .map(|i| v[i])
            .fold(0.0, f64::max)
    }

    /// Lowest rate of `pop` at the indices `at`.
    fn min_at(&self, pop: &str, at: &[usize]) -> f64 {
        let v = self.of(pop);
        at.iter().map(|&i| v[i]).fold(f64::MAX, f64::min)
    }
}

/// A programmed chip plus the host side of its image.
pub(crate) struct Rig {
    chip: Chip,
    img: &'static ChipImage,
    n: usize,
}

impl Rig {
    pub(crate) fn new(seed: u64) -> Self {
        let img = image(seed);
        let mut chip = Chip::new(seed, ChipConfig::default());
        for w in program::encode(img).expect("an emitted image is valid") {
            chip.apply(w).expect("the image's own words are valid");
        }
        let n = img
            .meta
            .populations
            .iter()
            .find(|p| p.name == "goal")
            .expect("the controller has a goal population")
            .phys
            .len();
        Rig { chip, img, n }
    }

    fn phys(&self, pop: &str, i: usize) -> u8 {
        let p = self
            .img
            .meta
            .populations
            .iter()
            .find(|p| p.name == pop)
            .unwrap_or_else(|| panic!("no population {pop}"));
        p.phys[i]
    }

    /// The stimuli of `drive` over `[t0, t1)`: every route whose source is on, as a regular
    /// train with a fixed per-route phase (so streams onto one neuron are not in lock-step).
    fn stimuli(&self, d: &Drive, t0: u64, t1: u64) -> Vec<Stimulus> {
        let mut v = Vec::new();
        for (k, r) in self.img.routes.iter().enumerate() {
            let on = match &r.source {
                RouteSource::Tonic => true,
                RouteSource::Sensor { bin, .. } => d.bin == Some(*bin),
                RouteSource::Command { command, value } => match command.as_str() {
                    "goal_cmd" => d.goal.is_some() && (value.is_none() || *value == d.goal),
                    "freeze_feedback" => d.freeze,
                    other => panic!("unexpected command {other}"),
                },
            };
            if on {
                let addr = u32::from(r.row) * 256 + u32::from(r.neuron);
                let phase = (k as f64 * 0.618_034).fract();
                v.extend(regular_train(addr, r.rate_hz, phase, t0, t1));
            }
        }
        for &(pop, i, row, rate) in &d.extra {
            let addr = u32::from(row) * 256 + u32::from(self.phys(pop, i));
            v.extend(regular_train(addr, rate, 0.5, t0, t1));
        }
        v.sort_by_key(|s| s.t_us);
        v
    }

    /// Runs `ms` milliseconds with `drive`; returns the rates over the last `measure_ms`.
    pub(crate) fn run(&mut self, ms: u64, measure_ms: u64, d: &Drive) -> Rates {
        let t0 = self.chip.now_us();
        let t1 = t0 + ms * 1000;
        let stim = self.stimuli(d, t0, t1);
        self.chip.push_stimuli(stim).expect("stimuli in time order");
        let mut out: Vec<OutEvent> = Vec::new();
        self.chip.run_until(t1, &mut out);
        let from = t1 - measure_ms * 1000;
        let mut by_phys = [0u64; 256];
        for e in out.iter().filter(|e| e.t_us >= from) {
            by_phys[usize::from(e.neuron)] += 1;
        }
        let secs = measure_ms as f64 / 1000.0;
        let map = self
            .img
            .meta
            .populations
            .iter()
            .map(|p| {
                let r = p
                    .phys
                    .iter()
                    .map(|&n| by_phys[usize::from(n)] as f64 / secs)
                    .collect();
                (p.name.clone(), r)
            })
            .collect();
        Rates(map)
    }

    /// Runs `windows` consecutive windows of `win_ms` with `drive`; the rates of each.
    pub(crate) fn trace(&mut self, windows: usize, win_ms: u64, d: &Drive) -> Vec<Rates> {
        (0..windows).map(|_| self.run(win_ms, win_ms, d)).collect()
    }

    /// The learned state of learn[g] -> mr[j] for every mr neuron (N + 1 of them; the
    /// emulator's debug read-out).
    fn learned(&self, g: usize) -> Vec<bool> {
        (0..mr_size(self.n))
            .map(|j| {
                self.chip
                    .plastic_state(self.phys("learn", g), self.phys("mr", j))
            })
            .collect()
    }
}

/// The size of Mr at resolution `n`: two rate neurons per command level and two more for the
/// open top bin.
fn mr_size(n: usize) -> usize {
    2 * n + 2
}

/// The Mr neurons command `m` of `n` drives: mr[0..=2m+1] (two per level), and the two extra
/// top neurons mr[2n], mr[2n+1] for the top command.
fn driven(m: usize, n: usize) -> Vec<usize> {
    let mut on: Vec<usize> = (0..=2 * m + 1).collect();
    if m + 1 == n {
        on.extend([2 * n, 2 * n + 1]);
    }
    on
}

/// A fresh rig of chip `seed` with command `m` imposed by the kick while `base` is on.
pub(crate) fn kicked(seed: u64, base: &Drive, m: usize) -> Rig {
    let mut rig = Rig::new(seed);
    rig.run(KICK_MS, KICK_MS, &base.kick(m));
    rig
}

pub(crate) fn fmt(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:.0}"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// The one active ms neuron (> 40 Hz) with every other one below 20 Hz and a tenth of it (a
/// stray spike of a losing member does not make two commands), if there is one.
fn command(r: &Rates) -> Option<usize> {
    let on = r.active("ms", 40.0);
    let rest = r.max_except("ms", &on);
    (on.len() == 1 && rest < 20.0 && rest < r.at("ms", on[0]) / 10.0).then(|| on[0])
}

/// The command of each window of a trace ('-' when there is no single one), as text.
pub(crate) fn commands_text(t: &[Rates]) -> String {
    t.iter()
        .map(|r| command(r).map_or("-".to_string(), |m| m.to_string()))
        .collect::<Vec<_>>()
        .join("")
}

/// The command changes of a trace of `win_ms` windows that starts with command `start`: (end
/// of the first window of the new command in ms from the start of the trace, new command).
/// Windows with no single command (the hand-over) do not count; with `start` None the first
/// single command is the starting one, not a change.
fn changes(t: &[Rates], win_ms: u64, start: Option<usize>) -> Vec<(u64, usize)> {
    let mut cur = start;
    let mut v = Vec::new();
    for (k, r) in (1u64..).zip(t) {
        let Some(m) = command(r) else { continue };
        if cur.is_some_and(|c| c != m) {
            v.push((k * win_ms, m));
        }
        cur = Some(m);
    }
    v
}

/// Operating points (feedback bin, goal) covering converged, above, below and the corners.
pub(crate) const POINTS: [(u32, u32); 7] = [(0, 0), (2, 2), (4, 4), (1, 3), (3, 1), (0, 4), (4, 0)];

/// Runs the upstream operating point (f, g) on chip `seed`: 700 ms, rates of the last 500 ms
/// (the first 200 ms hold the start-up transient: every neuron starts at rest, so delta cells
/// fire a few spikes before the goal inhibition of their column has built up).
pub(crate) fn upstream(seed: u64, f: u32, g: u32) -> (Rig, Rates) {
    let mut rig = Rig::new(seed);
    let r = rig.run(700, 500, &Drive::at(f, g));
    (rig, r)
}

/// The difference read-out that (f, g) selects: dplus[g - f] or dminus[f - g - 1].
fn difference(f: usize, g: usize) -> (&'static str, usize) {
    if g >= f {
        ("dplus", g - f)
    } else {
        ("dminus", f - g - 1)
    }
}

/// One spike in the 500 ms window of [`upstream`].
const STRAY_HZ: f64 = 2.0;

/// (a) goal: every goal neuron fires except goal[g], which the goal command silences;
/// feedback: only feedback[f]; delta: only delta[f, g]; D: only dplus[g - f] or
/// dminus[f - g - 1]; learn[g] fires only when f == g (every non-zero D gates it off).
/// "Only" allows one stray spike in 500 ms ([`STRAY_HZ`]); measured: none, except one spike
/// of learn[1] on chip 3 at f = 3, g = 1.
#[test]
fn goal_delta_difference_and_learning_command_select_one_neuron() {
    for &seed in &SEEDS {
        for (f, g) in POINTS {
            let (rig, r) = upstream(seed, f, g);
            let (fu, gu) = (f as usize, g as usize);
            let ctx = format!("chip {seed} f={f} g={g}: {:?}", r.0);
            assert!(r.at("goal", gu) < 2.0, "goal[g] silent; {ctx}");
            let others: Vec<usize> = (0..rig.n).filter(|&k| k != gu).collect();
            assert!(r.min_at("goal", &others) > 35.0, "other goals; {ctx}");
            assert!(r.at("feedback", fu) > 25.0, "feedback[f]; {ctx}");
            assert!(r.max_except("feedback", &[fu]) < 2.0, "{ctx}");
            let cell = fu * rig.n + gu;
            assert!(r.at("delta", cell) > 30.0, "delta[f,g] active; {ctx}");
            assert!(r.max_except("delta", &[cell]) < 2.0, "other deltas; {ctx}");
            let (pop, k) = difference(fu, gu);
            assert!(r.at(pop, k) > 15.0, "{pop}[{k}] active; {ctx}");
            assert!(r.max_except(pop, &[k]) < 2.0, "other {pop}; {ctx}");
            let other = if pop == "dplus" { "dminus" } else { "dplus" };
            assert!(r.max_except(other, &[]) < 2.0, "no {other}; {ctx}");
            if f == g {
                assert!(r.at("learn", gu) > 25.0, "learn[g] on converged; {ctx}");
                assert!(r.max_except("learn", &[gu]) < 2.0, "{ctx}");
            } else {
                assert!(
                    r.max_except("learn", &[]) <= STRAY_HZ,
                    "learn gated off; {ctx}"
                );
            }
        }
    }
}

/// (b) With D+[0] alone (converged, f == g) the command imposed on ms[m] is held alone, by the
/// winner-take-all itself, for 0.6 s after the kick ends, for every m and for three converged
/// bins: every 100 ms window has exactly that one command. The kick lands 300 ms into the run,
/// over whatever command the winner-take-all has picked by then.
#[test]
fn a_converged_command_is_held_alone() {
    for &seed in &SEEDS {
        for f in [0, 2, 4] {
            for m in 0..5 {
                let base = Drive::at(f, f);
                let mut rig = Rig::new(seed);
                rig.run(300, 100, &base);
                rig.run(KICK_MS, KICK_MS, &base.kick(m));
                let t = rig.trace(6, 100, &base);
                let ctx = format!("chip {seed} f=g={f} m={m}: commands {}", commands_text(&t));
                for r in &t {
                    assert_eq!(command(r), Some(m), "{ctx}: ms {}", fmt(r.of("ms")));
                }
            }
        }
    }
}

/// How long the imposed command is held converged (f == g) before the goal steps, ms.
const SETTLE_MS: u64 = 200;

/// The move protocol of test (c): command `m` is imposed and held while the loop is converged
/// (feedback and goal in bin `f`), then the goal steps to `g` and the error is held in open
/// loop for `windows` x 50 ms. Returns the command changes (ms after the goal step, new
/// command), the commands as text and the trace; the command must still be `m` when the goal
/// steps.
pub(crate) fn moves(seed: u64, f: u32, g: u32, m: usize, windows: usize) -> Moves {
    let conv = Drive::at(f, f);
    let mut rig = kicked(seed, &conv, m);
    let r = rig.run(SETTLE_MS, 100, &conv);
    let t = rig.trace(windows, 50, &Drive::at(f, g));
    let ch = changes(&t, 50, Some(m));
    let text = commands_text(&t);
    assert_eq!(
        command(&r),
        Some(m),
        "chip {seed} f={f} g={g}: the imposed command {m} before the step: {text}"
    );
    (ch, text, t)
}

/// What [`moves`] returns.
pub(crate) type Moves = (Vec<(u64, usize)>, String, Vec<Rates>);

/// The commands a persistent error visits from `m`, in order: steps of `d = |g - f|` up
/// (g > f) or down, clamped to 0..=N-1, until the clamp.
fn expected_moves(f: u32, g: u32, m: usize, n: usize) -> Vec<usize> {
    let d = g.abs_diff(f) as usize;
    let mut want = Vec::new();
    let mut c = m;
    while d > 0 && if g > f { c < n - 1 } else { c > 0 } {
        c = if g > f {
            (c + d).min(n - 1)
        } else {
            c.saturating_sub(d)
        };
        want.push(c);
    }
    want
}

/// The move cases of test (c), (f, g, m): d = 1, 2, 4 up, d = 1, 2, 4 down, and an error
/// towards the clamp that the command already holds.
const MOVES: [(u32, u32, usize); 8] = [
    (1, 2, 0),
    (1, 3, 1),
    (0, 4, 2),
    (3, 2, 4),
    (3, 1, 3),
    (4, 0, 2),
    (1, 3, 4),
    (3, 1, 0),
];

/// (c) A persistent error of size d moves the command from m to min(m + d, N - 1) (goal above
/// the feedback) or max(m - d, 0) (below), step by step until the clamp, where it stays; and
/// the steps are slow: 0.15-1.5 s from the goal step to the first change and between changes
/// (measured 0.3-0.8 s, 50 ms resolution). The slow inner loop is what keeps the closed loop
/// stable (the robot answers in ~0.25 s).
#[test]
fn a_persistent_error_moves_the_command_slowly() {
    for &seed in &SEEDS {
        for (f, g, m) in MOVES {
            let (ch, text, _) = moves(seed, f, g, m, 60);
            let ctx = format!("chip {seed} f={f} g={g} m={m}: {text} changes {ch:?}");
            let got: Vec<usize> = ch.iter().map(|&(_, k)| k).collect();
            assert_eq!(got, expected_moves(f, g, m, 5), "{ctx}");
            let mut last = 0;
            for &(t, _) in &ch {
                let dt = t - last;
                assert!((150..1500).contains(&dt), "step after {dt} ms; {ctx}");
                last = t;
            }
        }
    }
}

/// (d) The command m drives exactly mr[0..=2m+1] (and mr[10], mr[11] for the top command), each
/// saturated (measured 70-95 Hz) at a similar
/// rate (within 25 % of their mean), the others silent. The command is imposed by the kick
/// with no feedback and no goal (no difference, so the inner loop stays out of it).
#[test]
fn the_command_drives_two_saturated_rate_neurons_per_level() {
    for &seed in &SEEDS {
        for m in 0..5 {
            let mut rig = kicked(seed, &Drive::default(), m);
            let r = rig.run(300, 200, &Drive::default());
            let ctx = format!(
                "chip {seed} m={m}: ms {} mr {}",
                fmt(r.of("ms")),
                fmt(r.of("mr"))
            );
            assert_eq!(command(&r), Some(m), "{ctx}");
            let on = driven(m, 5);
            assert!(r.min_at("mr", &on) > 40.0, "{ctx}");
            assert!(r.max_except("mr", &on) < 2.0, "{ctx}");
            let mean = on.iter().map(|&j| r.at("mr", j)).sum::<f64>() / on.len() as f64;
            for &j in &on {
                let x = r.at("mr", j);
                assert!(
                    (x / mean - 1.0).abs() < 0.25,
                    "mr[{j}] {x} vs mean {mean}; {ctx}"
                );
            }
        }
    }
}

/// How long the converged loop learns in the learning tests, ms (every synapse the tests
/// expect high is high after 1 s; learn[1] -> mr[1] on chip 3 needs ~3 s, see below).
const LEARN_MS: u64 = 4000;

/// Converges the loop on goal g (feedback in bin g, goal g, command g imposed by the kick) with
/// learning frozen, then turns learning on: the learning window opens on a converged loop, as
/// in the experiments (learning from the start would also learn the start transient, where the
/// losing ms members fire for a few tens of ms, and a potentiated synapse sustains itself: see
/// `survey_learning`).
pub(crate) fn converged_with_learning(seed: u64, g: usize) -> Rig {
    let base = Drive::at(g as u32, g as u32);
    let mut rig = Rig::new(seed);
    rig.chip.set_learning(false);
    rig.run(KICK_MS, KICK_MS, &base.kick(g));
    rig.run(SETTLE_MS, 100, &base);
    rig.chip.set_learning(true);
    rig
}

/// [`converged_with_learning`], then [`LEARN_MS`] of learning; returns the rig and the rates of
/// the last 100 ms.
fn learn_at(seed: u64, g: usize) -> (Rig, Rates) {
    let base = Drive::at(g as u32, g as u32);
    let mut rig = converged_with_learning(seed, g);
    rig.run(LEARN_MS - 100, 100, &base);
    let r = rig.run(100, 100, &base);
    (rig, r)
}

/// The frozen recall probe: learning frozen, feedback controller frozen, goal g set (feedback
/// bin 0, which the freeze makes irrelevant); rates of the last 200 of 400 ms.
pub(crate) fn probe(rig: &mut Rig, g: usize) -> Rates {
    rig.chip.set_learning(false);
    let d = Drive {
        freeze: true,
        ..Drive::at(0, g as u32)
    };
    rig.run(400, 200, &d)
}

/// The learned rows as text, one 0/1 string per learn neuron (mr[0] first).
pub(crate) fn learned_text(rig: &Rig) -> String {
    (0..rig.n)
        .map(|l| {
            rig.learned(l)
                .iter()
                .map(|&w| if w { '1' } else { '0' })
                .collect::<String>()
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// Checks the full learning claim at goal g: exactly learn[g] -> mr[0..=2g+1] potentiated, and
/// the frozen probe drives exactly those with ms silent.
fn check_learning(seed: u64, g: usize) {
    let (mut rig, r) = learn_at(seed, g);
    let ctx = format!("chip {seed} g={g}: learned {}", learned_text(&rig));
    assert_eq!(command(&r), Some(g), "{ctx}: ms {}", fmt(r.of("ms")));
    for l in 0..rig.n {
        let on = driven(g, rig.n);
        let want: Vec<bool> = (0..mr_size(rig.n))
            .map(|j| l == g && on.contains(&j))
            .collect();
        assert_eq!(
            rig.learned(l),
            want,
            "{ctx}: learn[{l}]; mr {} learn {}",
            fmt(r.of("mr")),
            fmt(r.of("learn"))
        );
    }
    let p = probe(&mut rig, g);
    assert!(
        p.max_except("ms", &[]) < 2.0,
        "{ctx}: ms {}",
        fmt(p.of("ms"))
    );
    let on = driven(g, rig.n);
    assert!(
        p.min_at("mr", &on) > 35.0,
        "{ctx}: recalled {}",
        fmt(p.of("mr"))
    );
    assert!(p.max_except("mr", &on) < 2.0, "{ctx}: {}", fmt(p.of("mr")));
}

/// (e) While the loop has converged on goal g (feedback in bin g, command g held), learn[g]
/// and mr[0..=2g+1] fire together and exactly the synapses learn[g] -> mr[0..=2g+1] potentiate;
/// then with learning frozen, the feedback controller frozen and goal g set, ms is silent and
/// learn[g] alone drives exactly those (measured 70-90 Hz), plus mr[10], mr[11] for the top goal.
/// Every goal on every chip. (With the rule's default calcium thresholds, chip 3's slowest Mr
/// neuron, ~65 Hz, sat at the lower edge of the potentiation window and inside the depression
/// window and never potentiated; the controller's `SL_THMIN_N` / `SL_THDN_P` fix that.)
#[test]
fn converged_learning_stores_the_command_and_recalls_it_frozen() {
    for &seed in &SEEDS {
        for g in 0..5 {
            check_learning(seed, g);
        }
    }
}

/// (e), the part that holds for every goal on every chip: learning touches only the row of
/// the goal and only the neurons its command drives (no learn[l] -> mr[j] with l != g or
/// j > g potentiates), it misses at most one of them, and the probe drives the learned neurons
/// and no mr neuron outside the command's set, with ms silent.
#[test]
fn learning_is_confined_to_the_goal_row_and_the_commanded_neurons() {
    for &seed in &SEEDS {
        for g in 1..5 {
            let (mut rig, _) = learn_at(seed, g);
            let ctx = format!("chip {seed} g={g}: learned {}", learned_text(&rig));
            for l in 0..rig.n {
                let row = rig.learned(l);
                for (j, &w) in row.iter().enumerate() {
                    let on = driven(g, rig.n);
                    assert!(
                        !w || (l == g && on.contains(&j)),
                        "{ctx}: learn[{l}] -> mr[{j}]"
                    );
                }
            }
            let row = rig.learned(g);
            let high: Vec<usize> = (0..mr_size(rig.n)).filter(|&j| row[j]).collect();
            assert!(high.len() + 1 >= driven(g, rig.n).len(), "{ctx}");
            let p = probe(&mut rig, g);
            let ctx = format!("{ctx}: probe ms {} mr {}", fmt(p.of("ms")), fmt(p.of("mr")));
            assert!(p.max_except("ms", &[]) < 2.0, "{ctx}");
            let on = driven(g, rig.n);
            assert!(p.max_except("mr", &on) < 2.0, "{ctx}");
            assert!(p.min_at("mr", &high) > 35.0, "{ctx}");
        }
    }
}

/// (f) freeze_feedback silences the feedback controller (delta, D, transform, R, ms) and so
/// the gate: with goal g set, learn[g] is the only learning command that fires, whatever the
/// feedback says; with nothing learned yet, Mr is silent.
#[test]
fn freeze_silences_the_feedback_controller_and_frees_the_learning_command() {
    for &seed in &SEEDS {
        for (f, g) in [(2, 2), (0, 3), (4, 1)] {
            let mut rig = Rig::new(seed);
            let d = Drive {
                freeze: true,
                ..Drive::at(f, g)
            };
            let r = rig.run(300, 200, &d);
            for pop in [
                "delta",
                "dplus",
                "dminus",
                "transform",
                "rplus",
                "rminus",
                "ms",
                "mr",
            ] {
                assert!(
                    r.max_except(pop, &[]) < 2.0,
                    "chip {seed} f={f} g={g} {pop}: {}",
                    fmt(r.of(pop))
                );
            }
            let g = g as usize;
            let ctx = format!("chip {seed} f={f}: learn {}", fmt(r.of("learn")));
            assert!(r.at("learn", g) > 25.0, "{ctx}");
            assert!(r.max_except("learn", &[g]) < 2.0, "{ctx}");
        }
    }
}
