//! The paper's controller (`examples/controller.snn`) block by block, in open loop, on emulated
//! chips 1, 2 and 3: each chip is profiled (the paper's 200 Hz protocol), the controller is
//! compiled with mismatch-aware placement from that chip's own profile, and a fresh chip with the
//! same seed is programmed by replaying the image's AER words. The test then plays the host: it
//! drives the image's routes itself (tonic routes always on, the sensor bin's route, goal and
//! freeze commands) with regular trains and reads each population's spikes through the image's
//! logical -> physical map. Assertions are bounds on rates (docs/tuning.md has the measured
//! numbers), never exact spike counts.

use std::collections::BTreeMap;
use std::sync::OnceLock;

use snn_compiler::ir::PlaceStrategy;
use snn_compiler::place::PlaceConfig;
use snn_rolls::emit::{EmitMeta, emit};
use snn_rolls::image::{ChipImage, RouteSource};
use snn_rolls::program;
use snn_rolls::spec::Rolls;
use snn_runtime::emu::{Chip, ChipConfig, OutEvent, Stimulus, regular_train};
use snn_runtime::profile::{ProfileProtocol, profile_chip};

/// The chip seeds every block is checked on.
const SEEDS: [u64; 3] = [1, 2, 3];

fn source() -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/controller.snn");
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// Compiles the controller for chip `seed` with the placement from that chip's profile.
fn compile_for(seed: u64, strategy: PlaceStrategy) -> ChipImage {
    let src = source();
    let file = snn_lang::parse(&src).unwrap_or_else(|e| panic!("parse: {e:?}"));
    let prof = profile_chip(seed, ChipConfig::default(), &ProfileProtocol::default())
        .expect("default protocol is valid")
        .to_mismatch_profile();
    let cfg = PlaceConfig { seed: 0, strategy };
    let c = snn_compiler::compile(&file, &Rolls::new(), &prof, &cfg)
        .unwrap_or_else(|e| panic!("compile: {e:?}"));
    let meta = EmitMeta {
        source: src.clone(),
        profile_chip_id: prof.chip.clone(),
    };
    emit(&c.network, &c.info, &c.placement, &c.quantized, &meta)
        .unwrap_or_else(|e| panic!("emit: {e:?}"))
}

/// The image of chip `seed` (profiling costs a few seconds, so each chip is compiled once).
fn image(seed: u64) -> &'static ChipImage {
    static IMAGES: [OnceLock<ChipImage>; 3] = [const { OnceLock::new() }; 3];
    let k = SEEDS.iter().position(|&s| s == seed).expect("a known seed");
    IMAGES[k].get_or_init(|| compile_for(seed, PlaceStrategy::Mismatch))
}

/// What the host is doing during one segment.
#[derive(Clone, Debug, Default)]
struct Drive {
    /// The sensor bin (feedback neuron) stimulated, if any.
    bin: Option<u32>,
    /// The goal command's value, if set.
    goal: Option<u32>,
    /// The freeze_feedback switch.
    freeze: bool,
    /// Extra stimuli: (population, index, virtual row, rate Hz), e.g. to force an ms command.
    extra: Vec<(&'static str, usize, u16, f64)>,
}

/// Spike rates per population over a window, Hz, by logical index.
#[derive(Clone, Debug, Default)]
struct Rates(BTreeMap<String, Vec<f64>>);

impl Rates {
    fn of(&self, pop: &str) -> &[f64] {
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
}

/// A programmed chip plus the host side of its image.
struct Rig {
    chip: Chip,
    img: &'static ChipImage,
    n: usize,
}

impl Rig {
    fn new(seed: u64) -> Self {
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
    fn run(&mut self, ms: u64, measure_ms: u64, d: &Drive) -> Rates {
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

    /// The learned state of learn[g] -> mr[j] (the emulator's debug read-out).
    fn learned(&self, g: usize) -> Vec<bool> {
        (0..self.n)
            .map(|j| {
                self.chip
                    .plastic_state(self.phys("learn", g), self.phys("mr", j))
            })
            .collect()
    }
}

fn fmt(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:.0}"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Prints every population's rates for a few operating points (run with `--ignored
/// --nocapture`; the numbers in docs/tuning.md come from here).
#[test]
#[ignore = "survey for docs/tuning.md"]
#[allow(clippy::print_stdout)]
fn survey() {
    for &seed in &SEEDS {
        for (f, g) in [(0, 0), (1, 3), (3, 1), (2, 2), (4, 0)] {
            let mut rig = Rig::new(seed);
            let d = Drive {
                bin: Some(f),
                goal: Some(g),
                ..Drive::default()
            };
            let r = rig.run(400, 200, &d);
            println!("chip {seed} f={f} g={g}");
            for (name, v) in &r.0 {
                println!("  {name:10} {}", fmt(v));
            }
        }
    }
}

/// Prints the ms / rplus / rminus / transform activity, 50 ms bins, after forcing ms[m].
#[test]
#[ignore = "survey for docs/tuning.md"]
#[allow(clippy::print_stdout)]
fn survey_inner_loop() {
    for &seed in &SEEDS {
        for (f, g, m) in [
            (2, 2, 0),
            (2, 2, 1),
            (2, 2, 2),
            (2, 2, 3),
            (2, 2, 4),
            (1, 3, 1),
            (3, 1, 3),
            (0, 1, 0),
            (4, 3, 4),
        ] {
            let mut rig = Rig::new(seed);
            let base = Drive {
                bin: Some(f),
                goal: Some(g),
                ..Drive::default()
            };
            let mut kick = base.clone();
            kick.extra.push(("ms", m, 515, 400.0));
            let r = rig.run(100, 50, &kick);
            println!("chip {seed} f={f} g={g} m={m}: kick ms {}", fmt(r.of("ms")));
            for k in 0..8 {
                let r = rig.run(50, 50, &base);
                println!(
                    "  {:3} ms: ms {} | r+ {} | r- {} | d+ {} | d- {} | mr {} | L {} | pool {} | T {}",
                    150 + 50 * k,
                    fmt(r.of("ms")),
                    fmt(r.of("rplus")),
                    fmt(r.of("rminus")),
                    fmt(r.of("dplus")),
                    fmt(r.of("dminus")),
                    fmt(r.of("mr")),
                    fmt(r.of("learn")),
                    fmt(r.of("ms_pool")),
                    fmt(r.of("transform"))
                );
            }
        }
    }
}

/// Operating points (feedback bin, goal) covering converged, above, below and the corners.
const POINTS: [(u32, u32); 6] = [(0, 0), (2, 2), (1, 3), (3, 1), (0, 4), (4, 0)];

/// Runs the upstream operating point (f, g) on chip `seed`: 300 ms, rates of the last 200 ms.
fn upstream(seed: u64, f: u32, g: u32) -> (Rig, Rates) {
    let mut rig = Rig::new(seed);
    let d = Drive {
        bin: Some(f),
        goal: Some(g),
        ..Drive::default()
    };
    let r = rig.run(300, 200, &d);
    (rig, r)
}

/// (a) goal: every goal neuron fires except goal[g], which the goal command silences.
/// (b) delta: only delta[f, g] fires. (c) only dplus[g - f] or dminus[f - g - 1] fires.
/// (d) learn[g] fires only when f == g.
#[test]
fn goal_delta_difference_and_learning_command_select_one_neuron() {
    for &seed in &SEEDS {
        for (f, g) in POINTS {
            let (rig, r) = upstream(seed, f, g);
            let (fu, gu) = (f as usize, g as usize);
            let ctx = format!("chip {seed} f={f} g={g}: {:?}", r.0);
            // (a)
            assert!(r.at("goal", gu) < 2.0, "goal[g] silent; {ctx}");
            for k in (0..rig.n).filter(|&k| k != gu) {
                assert!(r.at("goal", k) > 80.0, "goal[{k}] active; {ctx}");
            }
            assert_eq!(r.active("feedback", 20.0), vec![fu], "{ctx}");
            // (b)
            let cell = fu * rig.n + gu;
            assert!(r.at("delta", cell) > 60.0, "delta[f,g] active; {ctx}");
            assert!(r.max_except("delta", &[cell]) < 5.0, "other deltas; {ctx}");
            // (c)
            let (pop, k) = if g >= f {
                ("dplus", gu - fu)
            } else {
                ("dminus", fu - gu - 1)
            };
            assert!(r.at(pop, k) > 30.0, "{pop}[{k}] active; {ctx}");
            assert!(r.max_except(pop, &[k]) < 5.0, "other {pop}; {ctx}");
            let other = if pop == "dplus" { "dminus" } else { "dplus" };
            assert!(r.max_except(other, &[]) < 5.0, "no {other}; {ctx}");
            // (d)
            if f == g {
                assert!(r.at("learn", gu) > 20.0, "learn[g] on converged; {ctx}");
                assert!(r.max_except("learn", &[gu]) < 2.0, "{ctx}");
            } else {
                assert!(r.max_except("learn", &[]) < 2.0, "learn gated off; {ctx}");
            }
        }
    }
}

/// A survey step: label, optional (ms index, stimulus rate), duration in ms.
type Step = (&'static str, Option<(usize, f64)>, u64);

/// Prints the WTA alone (no feedback, no goal): kick ms[2], let it hold, push ms[4].
#[test]
#[ignore = "survey for docs/tuning.md"]
#[allow(clippy::print_stdout)]
fn survey_wta() {
    for &seed in &SEEDS {
        let mut rig = Rig::new(seed);
        let steps: [Step; 6] = [
            ("start", None, 100),
            ("kick 2", Some((2, 800.0)), 50),
            ("free", None, 150),
            ("push 4", Some((4, 300.0)), 100),
            ("free", None, 150),
            ("free", None, 100),
        ];
        println!("chip {seed}");
        for (what, kick, ms) in steps {
            let mut d = Drive::default();
            if let Some((m, rate)) = kick {
                d.extra.push(("ms", m, 515, rate));
            }
            for _ in 0..ms / 50 {
                let r = rig.run(50, 50, &d);
                println!(
                    "  {what:7} ms {} | pool {} | T {} | r+ {} | mr {}",
                    fmt(r.of("ms")),
                    fmt(r.of("ms_pool")),
                    fmt(r.of("transform")),
                    fmt(r.of("rplus")),
                    fmt(r.of("mr"))
                );
            }
        }
    }
}

/// Prints each population's mean profiled rate (Hz) on each chip: which rate class the
/// mismatch-aware placement gave it.
#[test]
#[ignore = "survey for docs/tuning.md"]
#[allow(clippy::print_stdout)]
fn survey_placement() {
    for &seed in &SEEDS {
        let prof = profile_chip(seed, ChipConfig::default(), &ProfileProtocol::default())
            .expect("default protocol is valid");
        let img = image(seed);
        let line: Vec<String> = img
            .meta
            .populations
            .iter()
            .map(|p| {
                let m = p
                    .phys
                    .iter()
                    .map(|&n| prof.rates_hz[usize::from(n)])
                    .sum::<f64>()
                    / p.phys.len() as f64;
                format!("{} {m:.1}", p.name)
            })
            .collect();
        println!("chip {seed}: {}", line.join(", "));
    }
}

/// Prints transform row 0 and rplus with ms[m] held by a sustained stimulus and D+[0] on.
#[test]
#[ignore = "survey for docs/tuning.md"]
#[allow(clippy::print_stdout)]
fn survey_transform_row() {
    for &seed in &SEEDS {
        for m in 0..5 {
            for rate in [200.0, 400.0] {
                let mut rig = Rig::new(seed);
                let mut d = Drive {
                    bin: Some(2),
                    goal: Some(2),
                    ..Drive::default()
                };
                d.extra.push(("ms", m, 515, rate));
                let r = rig.run(300, 200, &d);
                println!(
                    "chip {seed} ms[{m}] forced {rate}: ms {} | pool {} | T row0 {} | r+ {}",
                    fmt(r.of("ms")),
                    fmt(r.of("ms_pool")),
                    fmt(&r.of("transform")[..5]),
                    fmt(r.of("rplus"))
                );
            }
        }
    }
}

/// Holds command `m` with a 100 ms stimulus on ms[m] (row 515, 400 Hz) while (f, g) is set,
/// then runs `free_ms` without it; returns the rates of the last 100 ms and the rig.
fn held(seed: u64, f: u32, g: u32, m: usize, free_ms: u64) -> (Rig, Rates) {
    let mut rig = Rig::new(seed);
    let base = Drive {
        bin: Some(f),
        goal: Some(g),
        ..Drive::default()
    };
    let mut kick = base.clone();
    kick.extra.push(("ms", m, 515, 400.0));
    rig.run(100, 100, &kick);
    let r = rig.run(free_ms, 100, &base);
    (rig, r)
}

/// The one active ms neuron (> 40 Hz) with every other one below 20 Hz and a tenth of it (a
/// stray spike of a losing member does not make two commands), if there is one.
fn command(r: &Rates) -> Option<usize> {
    let on = r.active("ms", 40.0);
    let rest = r.max_except("ms", &on);
    (on.len() == 1 && rest < 20.0 && rest < r.at("ms", on[0]) / 10.0).then(|| on[0])
}

/// (e), (f): with D+[0] alone (converged) the inner loop holds the command; exactly one ms
/// neuron is active. Only commands 0, 1 and 2 hold on all three chips so far: 3 and 4 drift to
/// 1 on chip 1 or 2 (docs/tuning.md, "What does not work yet").
#[test]
fn converged_inner_loop_holds_the_command() {
    for &seed in &SEEDS {
        for m in [0, 1, 2] {
            let (_, r) = held(seed, 2, 2, m, 400);
            assert_eq!(command(&r), Some(m), "chip {seed} m={m}: {:?}", r.of("ms"));
            assert!(r.max_except("dplus", &[0]) < 5.0 && r.max_except("dminus", &[]) < 5.0);
        }
    }
}

/// (e), (f): a non-zero difference moves the command: D+[d] towards ms[min(m + d, N - 1)] and,
/// held open loop, on up to N - 1; D-[d - 1] towards ms[max(m - d, 0)] and down to 0. One ms
/// neuron at a time at the end.
#[test]
fn a_difference_moves_the_command_up_or_down() {
    for &seed in &SEEDS {
        // (f, g, m, first new command, final command)
        // Moves by one (e.g. D-[0] from 4) stall half-way on chip 3 (docs/tuning.md).
        for (f, g, m, first, last) in [(1, 3, 1, 3, 4), (3, 1, 3, 1, 0)] {
            let mut rig = Rig::new(seed);
            let base = Drive {
                bin: Some(f),
                goal: Some(g),
                ..Drive::default()
            };
            let mut kick = base.clone();
            kick.extra.push(("ms", m, 515, 400.0));
            rig.run(100, 100, &kick);
            // Which other command is the first to fire 4 spikes after the kick (10 ms steps;
            // a stray spike of the ms[0] start drive does not count as a move)?
            let mut spikes = vec![0.0; rig.n];
            let mut seen = None;
            for _ in 0..30 {
                let r = rig.run(10, 10, &base);
                for (k, x) in r.of("ms").iter().enumerate() {
                    spikes[k] += x / 100.0;
                }
                if let Some(k) = (0..rig.n).find(|&k| k != m && spikes[k] >= 3.5) {
                    seen = Some(k);
                    break;
                }
            }
            // The first move goes the right way and no further than the clamp; on chip 1 a
            // down-move can jump straight to 0 (docs/tuning.md, the clamp read-out cells).
            let k = seen.unwrap_or_else(|| panic!("chip {seed} f={f} g={g} m={m}: no move"));
            let ok = if first > m {
                (first..=last).contains(&k)
            } else {
                (last..=first).contains(&k)
            };
            assert!(
                ok,
                "chip {seed} f={f} g={g} m={m}: first move to {k}, expected {first}"
            );
            let r = rig.run(400, 100, &base);
            assert_eq!(
                command(&r),
                Some(last),
                "chip {seed} f={f} g={g}: {:?}",
                r.of("ms")
            );
        }
    }
}

/// (g): ms[m] active -> exactly mr[0..=m] fire, at similar rates (the motor count grows as
/// (m + 1) x rate). The command is imposed by a stimulus on ms[m] with no feedback and no
/// goal (no difference, so the inner loop stays out of it).
#[test]
fn the_command_drives_m_plus_one_rate_neurons() {
    for &seed in &SEEDS {
        for m in 0..5 {
            let mut rig = Rig::new(seed);
            let mut d = Drive::default();
            d.extra.push(("ms", m, 515, 400.0));
            let r = rig.run(300, 200, &d);
            assert_eq!(command(&r), Some(m), "chip {seed} m={m}: {:?}", r.of("ms"));
            let mr = r.of("mr");
            let on: Vec<usize> = (0..=m).collect();
            assert_eq!(r.active("mr", 30.0), on, "chip {seed} m={m}: {mr:?}");
            assert!(r.max_except("mr", &on) < 5.0, "chip {seed} m={m}: {mr:?}");
            let (lo, hi) = on.iter().fold((f64::MAX, 0.0f64), |(a, b), &j| {
                (a.min(mr[j]), b.max(mr[j]))
            });
            assert!(hi / lo < 2.5, "chip {seed} m={m}: similar rates {mr:?}");
        }
    }
}

/// (h): freeze_feedback silences the feedback controller (delta, D, transform, R, ms) and so
/// the gate: with goal g set, learn[g] is the only learning command that fires, whatever the
/// feedback says.
#[test]
fn freeze_silences_the_feedback_controller_and_frees_the_learning_command() {
    for &seed in &SEEDS {
        for (f, g) in [(2, 2), (0, 3), (4, 1)] {
            let mut rig = Rig::new(seed);
            let d = Drive {
                bin: Some(f),
                goal: Some(g),
                freeze: true,
                ..Drive::default()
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
            ] {
                assert!(
                    r.max_except(pop, &[]) < 2.0,
                    "chip {seed} {pop}: {:?}",
                    r.of(pop)
                );
            }
            assert!(
                r.at("learn", g as usize) > 20.0,
                "chip {seed}: {:?}",
                r.of("learn")
            );
            assert!(r.max_except("learn", &[g as usize]) < 2.0);
        }
    }
}

/// Prints the ms / rminus trace in 10 ms steps after a kick (for the first-move analysis).
#[test]
#[ignore = "survey for docs/tuning.md"]
#[allow(clippy::print_stdout)]
fn survey_first_move() {
    for &seed in &SEEDS {
        for (f, g, m) in [(3, 1, 3), (1, 3, 1), (2, 2, 0)] {
            let mut rig = Rig::new(seed);
            let base = Drive {
                bin: Some(f),
                goal: Some(g),
                ..Drive::default()
            };
            let mut kick = base.clone();
            kick.extra.push(("ms", m, 515, 400.0));
            rig.run(100, 100, &kick);
            println!("chip {seed} f={f} g={g} m={m}");
            for k in 0..12 {
                let r = rig.run(10, 10, &base);
                println!(
                    "  {:3} ms: ms {} | r+ {} | r- {} | pool {} | T row0 {}",
                    10 * k + 10,
                    fmt(r.of("ms")),
                    fmt(r.of("rplus")),
                    fmt(r.of("rminus")),
                    fmt(r.of("ms_pool")),
                    fmt(&r.of("transform")[..5])
                );
            }
        }
    }
}

/// (i): while the loop has converged on goal g (feedback in bin g, command g held), learn[g]
/// and mr[0..=g] fire together and exactly the synapses learn[g] -> mr[0..=g] potentiate;
/// then, with the feedback controller frozen, learn[g] alone drives mr[0..=g].
#[test]
fn converged_learning_stores_the_command_and_recalls_it_frozen() {
    for &seed in &SEEDS {
        for g in [1usize, 2] {
            let (mut rig, r) = held(seed, g as u32, g as u32, g, 600);
            let ctx = format!("chip {seed} g={g}");
            assert_eq!(command(&r), Some(g), "{ctx}: {:?}", r.of("ms"));
            let want: Vec<bool> = (0..rig.n).map(|j| j <= g).collect();
            assert_eq!(
                rig.learned(g),
                want,
                "{ctx}: learned learn[g] -> mr; mr {:?} learn {:?}",
                r.of("mr"),
                r.of("learn")
            );
            for other in (0..rig.n).filter(|&k| k != g) {
                assert!(
                    rig.learned(other).iter().all(|&w| !w),
                    "{ctx}: learn[{other}]"
                );
            }
            // Probe: learning frozen, feedback controller frozen, goal g set.
            rig.chip.set_learning(false);
            let probe = Drive {
                bin: Some(0),
                goal: Some(g as u32),
                freeze: true,
                ..Drive::default()
            };
            let p = rig.run(400, 200, &probe);
            assert!(
                p.max_except("ms", &[]) < 2.0,
                "{ctx}: ms frozen {:?}",
                p.of("ms")
            );
            let on: Vec<usize> = (0..=g).collect();
            assert_eq!(p.active("mr", 30.0), on, "{ctx}: recalled {:?}", p.of("mr"));
            assert!(p.max_except("mr", &on) < 5.0, "{ctx}: {:?}", p.of("mr"));
        }
    }
}

/// Prints the mr rates for each imposed command and the upstream rates at (f, g) = (2, 2)
/// and (1, 3), the numbers of docs/tuning.md.
#[test]
#[ignore = "survey for docs/tuning.md"]
#[allow(clippy::print_stdout)]
fn survey_rates() {
    for &seed in &SEEDS {
        let mut all = Vec::new();
        for m in 0..5 {
            let mut rig = Rig::new(seed);
            let mut d = Drive::default();
            d.extra.push(("ms", m, 515, 400.0));
            let r = rig.run(300, 200, &d);
            all.extend_from_slice(&r.of("mr")[..=m]);
            println!(
                "chip {seed} ms[{m}] {} -> mr {}",
                fmt(r.of("ms")),
                fmt(r.of("mr"))
            );
        }
        let mean = all.iter().sum::<f64>() / all.len() as f64;
        println!(
            "chip {seed} mean active mr rate {mean:.1} Hz, gain 100/rate = {:.2}",
            100.0 / mean
        );
        for (f, g) in [(2, 2), (1, 3)] {
            let (_, r) = upstream(seed, f, g);
            let act = |p: &str| {
                let v = r.of(p);
                let on: Vec<String> = (0..v.len())
                    .filter(|&i| v[i] > 5.0)
                    .map(|i| format!("[{i}] {:.0}", v[i]))
                    .collect();
                format!("{p} {}", on.join(" "))
            };
            println!(
                "chip {seed} f={f} g={g}: {} | {} | {} | {} | {} | {}",
                act("goal"),
                act("feedback"),
                act("delta"),
                act("dplus"),
                act("dminus"),
                act("learn")
            );
        }
    }
}

/// Prints every non-plastic synapse and route onto a few transform and ms neurons of chip 1.
#[test]
#[ignore = "survey for docs/tuning.md"]
#[allow(clippy::print_stdout)]
fn survey_wiring() {
    let rig = Rig::new(1);
    let img = rig.img;
    let rev = img.reverse_map();
    for (pop, i) in [
        ("transform", 0),
        ("transform", 1),
        ("transform", 2),
        ("ms", 1),
        ("ms", 2),
    ] {
        let post = rig.phys(pop, i);
        let mut ins: Vec<String> = (0..=255u8)
            .filter(|&pre| img.stp_level(post, pre) != 0)
            .map(|pre| {
                let name = img
                    .logical_name(&rev, pre)
                    .unwrap_or_else(|| format!("#{pre}"));
                format!("{name} {}", img.stp_level(post, pre))
            })
            .collect();
        for r in img.routes.iter().filter(|r| r.neuron == post) {
            ins.push(format!(
                "route {:?} row {} {} Hz",
                r.source, r.row, r.rate_hz
            ));
        }
        println!("{pop}[{i}] (phys {post}): {}", ins.join(", "));
    }
}
