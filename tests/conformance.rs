//! The language's contract: each construct of docs/language.md, compiled by `snn run` for
//! chips 1, 2 and 3 (each profiled as `snn run --chip K` does) and run on the emulated chip,
//! does what its source says, judged by a measured property of the run's `spikes.csv` (and
//! `trace.csv` for the motor tap). The programs and experiments are in `tests/conformance/`;
//! its README says what each case proves.
mod common;

use std::path::Path;

/// The chip instances every case runs on, unless `SNN_CONFORMANCE_CHIPS` lists others
/// (`4,5,6`: to see how a change fares beyond the three chips CI runs).
const CHIPS: [u64; 3] = [1, 2, 3];

fn chips() -> Vec<u64> {
    match std::env::var("SNN_CONFORMANCE_CHIPS") {
        Ok(list) => list
            .split(',')
            .map(|c| {
                c.trim()
                    .parse()
                    .expect("SNN_CONFORMANCE_CHIPS: chip numbers")
            })
            .collect(),
        Err(_) => CHIPS.to_vec(),
    }
}

/// A neuron "fires" at or above this rate (Hz).
const FIRES: f64 = 20.0;
/// A neuron is "silent" at or below this rate (Hz).
const SILENT: f64 = 2.0;

/// One output spike of `spikes.csv`.
struct Spike {
    t_us: u64,
    neuron: u32,
    pop: String,
    index: String,
}

/// One row of `trace.csv`: the time and the last motor command sent.
struct TraceRow {
    t_us: u64,
    command: i64,
}

/// The outputs of one run of a case on one chip.
struct Run {
    case: &'static str,
    chip: u64,
    spikes: Vec<Spike>,
    trace: Vec<TraceRow>,
}

fn us(field: &str) -> u64 {
    let s: f64 = field.parse().expect("a time in seconds");
    (s * 1e6).round() as u64
}

fn read(dir: &Path, name: &str) -> String {
    std::fs::read_to_string(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

impl Run {
    /// `snn run tests/conformance/CASE.snn --experiment tests/conformance/CASE.toml --chip K`.
    fn new(case: &'static str, chip: u64) -> Run {
        let dir = tempfile::tempdir().expect("tempdir");
        let out = dir.path().join("out");
        let src = format!("tests/conformance/{case}.snn");
        let exp = format!("tests/conformance/{case}.toml");
        let chip_arg = chip.to_string();
        let (code, _, err) = common::snn(&[
            "run",
            &src,
            "--experiment",
            &exp,
            "--chip",
            &chip_arg,
            "--out",
            common::s(&out),
        ]);
        assert_eq!(code, 0, "{case} on chip {chip}: snn run failed:\n{err}");
        let spikes = read(&out, "spikes.csv")
            .lines()
            .skip(1)
            .map(|l| {
                // The index of a relation neuron is "row,col", quoted.
                let mut f = l.splitn(4, ',');
                let (t, n, p, i) = (f.next(), f.next(), f.next(), f.next());
                let field = |x: Option<&str>| x.expect("a spikes.csv field").to_string();
                Spike {
                    t_us: us(&field(t)),
                    neuron: field(n).parse().expect("a neuron number"),
                    pop: field(p),
                    index: field(i).trim_matches('"').to_string(),
                }
            })
            .collect();
        // Only a closed-loop trace has a motor `command` column.
        let text = read(&out, "trace.csv");
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
        let trace = match header.iter().position(|&c| c == "command") {
            Some(col) => lines
                .map(|l| {
                    let f: Vec<&str> = l.split(',').collect();
                    TraceRow {
                        t_us: us(f[0]),
                        command: f[col].parse().expect("a command"),
                    }
                })
                .collect(),
            None => Vec::new(),
        };
        Run {
            case,
            chip,
            spikes,
            trace,
        }
    }

    /// Spikes of `pop[index]` in `[from, to)` seconds.
    fn count(&self, pop: &str, index: &str, from: f64, to: f64) -> usize {
        let (a, b) = ((from * 1e6).round() as u64, (to * 1e6).round() as u64);
        self.spikes
            .iter()
            .filter(|s| s.pop == pop && s.index == index && (a..b).contains(&s.t_us))
            .count()
    }

    /// The rate (Hz) of `pop[index]` in `[from, to)` seconds.
    fn rate(&self, pop: &str, index: &str, from: f64, to: f64) -> f64 {
        self.count(pop, index, from, to) as f64 / (to - from)
    }

    /// The rates of `pop[0..n]`.
    fn rates(&self, pop: &str, n: usize, from: f64, to: f64) -> Vec<f64> {
        (0..n)
            .map(|k| self.rate(pop, &k.to_string(), from, to))
            .collect()
    }

    fn at(&self) -> String {
        format!("{} on chip {}", self.case, self.chip)
    }

    /// `pop[k]` fires for every `k` in `on` and is silent for every other `k < n`.
    fn fires_exactly(&self, pop: &str, n: usize, on: &[usize], from: f64, to: f64) {
        let r = self.rates(pop, n, from, to);
        for (k, &hz) in r.iter().enumerate() {
            if on.contains(&k) {
                assert!(
                    hz >= FIRES,
                    "{}: {pop}[{k}] fires at {hz:.0} Hz in {from}..{to} s, expected >= {FIRES} (rates {r:.0?})",
                    self.at()
                );
            } else {
                assert!(
                    hz <= SILENT,
                    "{}: {pop}[{k}] fires at {hz:.0} Hz in {from}..{to} s, expected silent (rates {r:.0?})",
                    self.at()
                );
            }
        }
    }

    /// The member of `pop[0..n]` that fires fastest in the window: it fires, and it is the only
    /// one above half its rate. Returns its index.
    fn single_winner(&self, pop: &str, n: usize, from: f64, to: f64) -> usize {
        let r = self.rates(pop, n, from, to);
        let (w, top) = argmax(&r);
        assert!(
            top >= FIRES,
            "{}: no member of {pop} fires in {from}..{to} s (rates {r:.0?})",
            self.at()
        );
        let above = r.iter().filter(|&&hz| hz > top / 2.0).count();
        assert_eq!(
            above,
            1,
            "{}: {above} members of {pop} above half the winner's {top:.0} Hz in {from}..{to} s (rates {r:.0?})",
            self.at()
        );
        w
    }
}

/// The index and value of the largest element.
fn argmax(v: &[f64]) -> (usize, f64) {
    v.iter()
        .copied()
        .enumerate()
        .fold((0, f64::MIN), |b, (k, x)| if x > b.1 { (k, x) } else { b })
}

/// Runs `case` on every chip of [`chips`] (side by side) and applies `check` to each run; a
/// failure on one chip does not hide the others' (each panic message is printed).
fn on_chips(case: &'static str, check: impl Fn(&Run) + Sync) {
    let runs: Vec<Run> = std::thread::scope(|s| {
        let handles: Vec<_> = chips()
            .into_iter()
            .map(|chip| s.spawn(move || Run::new(case, chip)))
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("the run's thread"))
            .collect()
    });
    let failed: Vec<u64> = runs
        .iter()
        .filter(|r| std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| check(r))).is_err())
        .map(|r| r.chip)
        .collect();
    assert!(failed.is_empty(), "{case} fails on chips {failed:?}");
}

#[test]
fn connect_patterns_reach_exactly_their_targets() {
    on_chips("connect", |r| {
        // Phase k: src[k] alone, k..k+1 s (the first 200 ms left for the rates to settle).
        for k in 0..3usize {
            let (a, b) = (k as f64 + 0.2, k as f64 + 1.0);
            r.fires_exactly("src", 3, &[k], a, b);
            r.fires_exactly("o2o", 3, &[k], a, b);
            r.fires_exactly("every", 3, &[0, 1, 2], a, b);
            r.fires_exactly("mapped", 3, &[2 - k], a, b);
            r.fires_exactly("ranged", 3, &(0..=k).collect::<Vec<_>>(), a, b);
            let cond: &[usize] = if k == 1 { &[] } else { &[k] };
            r.fires_exactly("cond", 3, cond, a, b);
            let paired: &[usize] = [&[1][..], &[], &[0, 1]][k];
            r.fires_exactly("paired", 3, paired, a, b);
            let sliced: &[usize] = [&[][..], &[0], &[1]][k];
            r.fires_exactly("sliced", 2, sliced, a, b);
            let others: Vec<usize> = (0..3).filter(|&i| i != k).collect();
            r.fires_exactly("inhibited", 3, &others, a, b);
            let (weak, strong) = (r.rate("weak", "0", a, b), r.rate("strong", "0", a, b));
            assert!(
                weak >= 5.0 && strong > 1.5 * weak,
                "{}: level +4 gives {strong:.0} Hz, level +1 {weak:.0} Hz (phase {k})",
                r.at()
            );
        }
        // Nothing selected: every destination silent, the inhibited tonic population free.
        for (pop, n) in [("o2o", 3), ("every", 3), ("ranged", 3), ("paired", 3)] {
            r.fires_exactly(pop, n, &[], 3.2, 3.5);
        }
        r.fires_exactly("inhibited", 3, &[0, 1, 2], 3.2, 3.5);
    });
}

#[test]
fn indexed_and_switch_commands_and_rows() {
    on_chips("commands", |r| {
        for g in 0..3usize {
            let (a, b) = (g as f64 * 0.5 + 0.1, g as f64 * 0.5 + 0.5);
            r.fires_exactly("a", 3, &[g], a, b);
            let others: Vec<usize> = (0..3).filter(|&i| i != g).collect();
            r.fires_exactly("b", 3, &others, a, b);
        }
        // `off`: nothing excited, nothing inhibited.
        r.fires_exactly("a", 3, &[], 1.6, 2.0);
        r.fires_exactly("b", 3, &[0, 1, 2], 1.6, 2.0);
        // The switch: off, on from 0.5 s, off from 1.5 s.
        for (a, b, on) in [(0.1, 0.5, false), (0.6, 1.5, true), (1.6, 2.0, false)] {
            let all: &[usize] = if on { &[0, 1] } else { &[] };
            r.fires_exactly("c", 2, all, a, b);
            r.fires_exactly("d", 1, &all[..all.len().min(1)], a, b);
        }
        // One rate on virtual rows 0..3: each higher row gives a higher rate.
        let rows: Vec<f64> = ["r0", "r1", "r2", "r3"]
            .iter()
            .map(|p| r.rate(p, "0", 0.1, 2.0))
            .collect();
        assert!(
            rows[0] >= FIRES && rows.windows(2).all(|w| w[1] > w[0]),
            "{}: rates on rows 0..3 {rows:.0?}, expected rising",
            r.at()
        );
    });
}

#[test]
fn population_settings_tonic_row_and_leak() {
    on_chips("settings", |r| {
        let (a, b) = (0.1, 1.0);
        r.fires_exactly("every", 3, &[0, 1, 2], a, b);
        r.fires_exactly("one", 3, &[1], a, b);
        let hz = |p: &str| r.rate(p, "0", a, b);
        let pairs = [
            ("a higher tonic rate", "slow_drive", "fast_drive", 1.2),
            ("a higher row", "row0", "row3", 1.5),
            ("the slower leak (tau1)", "leak_fast", "leak_slow", 1.25),
        ];
        for (what, lower, higher, factor) in pairs {
            let (l, h) = (hz(lower), hz(higher));
            assert!(
                l >= 5.0 && h > factor * l,
                "{}: {what} should give the higher rate: {higher} {h:.0} Hz, {lower} {l:.0} Hz",
                r.at()
            );
        }
    });
}

#[test]
fn params_refractory_bounds_the_rate() {
    on_chips("params", |r| {
        // 1 / 20 ms = 50 Hz; the drive is hard enough to reach it (320 Hz at the default 2 ms).
        for (k, hz) in r.rates("hard", 2, 0.1, 1.0).into_iter().enumerate() {
            assert!(
                (40.0..=51.0).contains(&hz),
                "{}: hard[{k}] fires at {hz:.0} Hz with refractory = 20 ms (expected 40..=50)",
                r.at()
            );
        }
    });
}

#[test]
fn pins_put_neurons_where_at_says() {
    on_chips("pins", |r| {
        for (pop, n, lo) in [("low", 3u32, 200u32), ("high", 2, 17)] {
            for k in 0..n {
                let index = k.to_string();
                let on: Vec<u32> = r
                    .spikes
                    .iter()
                    .filter(|s| s.pop == pop && s.index == index)
                    .map(|s| s.neuron)
                    .collect();
                assert!(!on.is_empty(), "{}: {pop}[{k}] never fires", r.at());
                assert!(
                    on.iter().all(|&n| n == lo + k),
                    "{}: {pop}[{k}] fires on neurons {:?}, pinned to {}",
                    r.at(),
                    on.iter().collect::<std::collections::BTreeSet<_>>(),
                    lo + k
                );
            }
        }
        let pinned = |n: u32| (200..203).contains(&n) || (17..19).contains(&n);
        assert!(
            r.spikes
                .iter()
                .all(|s| s.pop != "free" || !pinned(s.neuron)),
            "{}: an unpinned neuron sits on a pinned one",
            r.at()
        );
    });
}

#[test]
fn difference_array_with_release_reads_out_every_pair() {
    const N: usize = 7;
    on_chips("difference", |r| {
        for i in 0..N {
            for j in 0..N {
                let p = (i * N + j) as f64;
                let (a, b) = (p * 0.3 + 0.1, p * 0.3 + 0.3);
                let (want_pop, want) = if j >= i {
                    ("dplus", j - i)
                } else {
                    ("dminus", i - j - 1)
                };
                let target = r.rate(want_pop, &want.to_string(), a, b);
                let mut others: Vec<(String, f64)> = Vec::new();
                for (pop, n) in [("dplus", N), ("dminus", N - 1)] {
                    for (k, hz) in r.rates(pop, n, a, b).into_iter().enumerate() {
                        if (pop, k) != (want_pop, want) {
                            others.push((format!("{pop}[{k}]"), hz));
                        }
                    }
                }
                let (worst, top) = others.iter().fold(("-".to_string(), 0.0), |m, (n, hz)| {
                    if *hz > m.1 { (n.clone(), *hz) } else { m }
                });
                assert!(
                    target >= FIRES && top < target / 2.0,
                    "{}: rows {i}, released column {j}: {want_pop}[{want}] at {target:.0} Hz, \
                     {worst} at {top:.0} Hz",
                    r.at()
                );
            }
        }
        // `inhibit delta`: the relation's name selects all of its neurons.
        let (a, b) = (14.8, 15.3);
        for n in 0..N * N {
            let hz = r.rate("delta", &format!("{},{}", n / N, n % N), a, b);
            assert!(
                hz <= SILENT,
                "{}: delta[{n}] at {hz:.0} Hz while quiet",
                r.at()
            );
        }
        r.fires_exactly("dplus", N, &[], a, b);
        r.fires_exactly("dminus", N - 1, &[], a, b);
    });
}

#[test]
fn coincidence_array_fires_where_row_and_column_meet() {
    const N: usize = 3;
    on_chips("coincidence", |r| {
        for i in 0..N {
            for j in 0..N {
                let p = (i * N + j) as f64;
                let (a, b) = (p * 0.3 + 0.1, p * 0.3 + 0.3);
                let array: Vec<f64> = (0..N * N)
                    .map(|n| r.rate("co", &format!("{},{}", n / N, n % N), a, b))
                    .collect();
                let (w, top) = argmax(&array);
                assert!(
                    w == i * N + j && top >= FIRES,
                    "{}: rows {i} and column {j} on: co[{},{}] fires fastest ({top:.0} Hz; \
                     array {array:.0?})",
                    r.at(),
                    w / N,
                    w % N
                );
                let mut outs = vec![("sum", (i + j).min(N - 1)), ("dist", j.saturating_sub(i))];
                if j >= i {
                    outs.push(("upper", j - i));
                }
                for (pop, want) in outs {
                    let rates = r.rates(pop, N, a, b);
                    let (k, hz) = argmax(&rates);
                    assert!(
                        k == want && hz >= FIRES,
                        "{}: pair ({i}, {j}): {pop}[{k}] fires fastest, expected {pop}[{want}] \
                         (rates {rates:.0?})",
                        r.at()
                    );
                }
            }
        }
    });
}

#[test]
fn wta_groups_keep_exactly_one_winner() {
    on_chips("wta", |r| {
        for g in ["wp", "wl", "wn"] {
            // Three streams: one winner. Stream 0 alone: member 0 wins. No stream: silence.
            r.single_winner(g, 3, 0.2, 1.0);
            let w = r.single_winner(g, 3, 1.1, 1.5);
            assert_eq!(w, 0, "{}: {g}: stream 0 alone, member {w} wins", r.at());
            r.fires_exactly(g, 3, &[], 1.6, 2.0);
        }
        // The named pool is an ordinary population: both its neurons fire, and drive `listener`.
        r.fires_exactly("wn_pool", 2, &[0, 1], 0.2, 1.0);
        r.fires_exactly("listener", 1, &[0], 0.2, 1.0);
        r.fires_exactly("listener", 1, &[], 1.6, 2.0);
        // `self`: the self-excited member fires faster than the same member without it.
        let (with, without) = (r.rate("ws", "0", 0.2, 1.5), r.rate("wo", "0", 0.2, 1.5));
        assert!(
            without >= 5.0 && with > 1.3 * without,
            "{}: self +4 gives {with:.0} Hz, none {without:.0} Hz",
            r.at()
        );
    });
}

/// The rate of `out` with the cue alone before and after a learning phase: the plastic
/// synapse cue -> out potentiated iff the cue alone drives `out` afterwards.
fn learned(r: &Run, probe: (f64, f64)) -> f64 {
    r.rate("out", "0", probe.0, probe.1)
}

/// The cue fires in every probe window, so a silent `out` there means "not learned".
fn assert_probe_fires_cue(r: &Run, probes: &[(f64, f64)]) {
    for &(a, b) in probes {
        let cue = r.rate("cue", "0", a, b);
        assert!(
            cue >= FIRES,
            "{}: the cue at {cue:.0} Hz in the probe {a}..{b} s",
            r.at()
        );
    }
}

#[test]
fn plastic_gate_always_learns_and_init_sets_the_state() {
    on_chips("gate_always", |r| {
        let before = learned(r, (0.1, 0.5));
        let high = r.rate("out_high", "0", 0.1, 0.5);
        assert!(
            before <= SILENT && high >= FIRES,
            "{}: before learning, the cue alone drives `out` (init low) at {before:.0} Hz and \
             `out_high` (init high) at {high:.0} Hz",
            r.at()
        );
        assert_probe_fires_cue(r, &[(0.1, 0.5), (2.6, 3.5)]);
        let after = learned(r, (2.6, 3.5));
        assert!(
            after >= FIRES,
            "{}: after learning with `gate always`, the cue alone drives `out` at {after:.0} Hz",
            r.at()
        );
    });
}

#[test]
fn plastic_gate_silent_learns_only_while_the_listed_population_is_silent() {
    on_chips("gate_silent", gate_silent_closes_and_opens);
}

/// A `gate silent` the chip cannot honour is a located warning (W1042), and the warning is
/// true: on every chip the source, driven at 400 Hz on row 3, learns while `block` fires.
#[test]
fn plastic_gate_silent_too_weak_for_its_source_warns_and_learns_anyway() {
    let (code, _, err) = common::snn(&["check", "tests/conformance/gate_silent_strong.snn"]);
    assert_eq!(code, 0, "{err}");
    common::assert_contains_all(&err, &["W1042", "gate_silent_strong.snn:16:33", "`cue`"]);
    let (code, _, err) = common::snn(&["check", "tests/conformance/gate_silent.snn"]);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("W1042"), "{err}");
    on_chips("gate_silent_strong", |r| {
        let closed = learned(r, (2.1, 2.5));
        assert!(
            closed >= FIRES,
            "{}: the cue alone drives `out` at {closed:.0} Hz after learning while `block` \
             fired: the gate held, so W1042 is no longer true",
            r.at()
        );
    });
}

/// No learning while `block` fires, learning while it is silent (`gate_silent*.toml`).
fn gate_silent_closes_and_opens(r: &Run) {
    let block = r.rate("block", "0", 0.1, 2.0);
    assert!(block >= FIRES, "{}: `block` at {block:.0} Hz", r.at());
    let (closed, open) = ((2.1, 2.5), (4.6, 5.5));
    assert_probe_fires_cue(r, &[closed, open]);
    let (closed, open) = (learned(r, closed), learned(r, open));
    assert!(
        closed <= SILENT && open >= FIRES,
        "{}: the cue alone drives `out` at {closed:.0} Hz after learning while `block` \
         fired (expected silent) and at {open:.0} Hz after learning while it was silent",
        r.at()
    );
}

#[test]
fn plastic_gate_active_learns_only_while_the_listed_population_fires() {
    on_chips("gate_active", |r| {
        let teacher = r.rate("teacher", "0", 2.6, 4.5);
        assert!(teacher >= FIRES, "{}: `teacher` at {teacher:.0} Hz", r.at());
        let silent = r.rate("teacher", "0", 0.1, 2.0);
        assert!(silent <= SILENT, "{}: `teacher` at {silent:.0} Hz", r.at());
        let (closed, open) = ((2.1, 2.5), (4.6, 5.5));
        assert_probe_fires_cue(r, &[closed, open]);
        let (closed, open) = (learned(r, closed), learned(r, open));
        assert!(
            closed <= SILENT && open >= FIRES,
            "{}: the cue alone drives `out` at {closed:.0} Hz after learning while `teacher` \
             was silent (expected silent) and at {open:.0} Hz after learning while it fired",
            r.at()
        );
    });
}

#[test]
fn sensor_bins_the_gyro_and_the_motor_counts_spikes() {
    on_chips("sensor_motor", |r| {
        // At rest gyro bin 0, turning bin 1, at rest again.
        r.fires_exactly("sense", 2, &[0], 0.1, 1.0);
        r.fires_exactly("sense", 2, &[1], 1.6, 3.0);
        r.fires_exactly("sense", 2, &[0], 3.6, 4.0);
        // Each command is round(2 * spikes of `speed` in the window that just closed + 3),
        // clamped to 0 ..= 30; a trace row shows the last command sent.
        let window = 100_000u64;
        let mut seen = std::collections::BTreeSet::new();
        for row in r
            .trace
            .iter()
            .filter(|t| t.t_us >= window && t.t_us % window != 0)
        {
            let end = row.t_us / window * window;
            let spikes = r
                .spikes
                .iter()
                .filter(|s| s.pop == "speed" && (end - window..end).contains(&s.t_us))
                .count() as f64;
            let want = (2.0 * spikes + 3.0).round().clamp(0.0, 30.0) as i64;
            assert_eq!(
                row.command,
                want,
                "{}: at {} us the command is {}, {spikes} spikes in the window before give {want}",
                r.at(),
                row.t_us,
                row.command
            );
            seen.insert(row.command);
        }
        assert!(
            seen.contains(&3) && seen.contains(&30),
            "{}: commands {seen:?}: the offset (3) and the clamp (30) were not both exercised",
            r.at()
        );
    });
}

#[test]
fn a_network_too_big_for_the_chip_is_a_clear_error() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("out");
    let img = dir.path().join("big.rolls");
    let src = "tests/conformance/too_big.snn";
    let runs = [
        vec!["check", src],
        vec!["compile", src, "-o", common::s(&img)],
        vec![
            "run",
            src,
            "--experiment",
            "tests/conformance/too_big.toml",
            "--chip",
            "1",
            "--out",
            common::s(&out),
        ],
    ];
    for args in runs {
        let (code, _, err) = common::snn(&args);
        assert_eq!(code, 1, "snn {args:?}: exit {code}\n{err}");
        common::assert_contains_all(
            &err,
            &[
                "E1001",
                "the network needs 300 neurons but ROLLS has 256",
                "too_big.snn:4:5",
            ],
        );
    }
    assert!(!out.exists() && !img.exists(), "nothing is written");
}

#[test]
fn every_case_and_test_is_linked_from_the_language_doc() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let doc = read(&root.join("docs"), "language.md");
    let start = doc
        .find("## 15. Conformance")
        .expect("docs/language.md §15");
    let section = &doc[start..];
    for entry in std::fs::read_dir(root.join("tests/conformance")).expect("tests/conformance") {
        let name = entry
            .expect("entry")
            .file_name()
            .to_string_lossy()
            .into_owned();
        if name.ends_with(".snn") {
            assert!(
                section.contains(&name),
                "{name} is not in docs/language.md §15"
            );
            let toml = name.replace(".snn", ".toml");
            assert!(
                root.join("tests/conformance").join(&toml).exists(),
                "{name} has no {toml}"
            );
        }
    }
    // Every test of this file (but this one) is named in the table.
    let me = include_str!("conformance.rs");
    let lines: Vec<&str> = me.lines().collect();
    for (k, line) in lines.iter().enumerate() {
        let is_test = lines[..k]
            .iter()
            .rev()
            .take_while(|l| l.starts_with("#["))
            .any(|l| *l == "#[test]");
        if let Some(rest) = line.strip_prefix("fn ").filter(|_| is_test) {
            let name = rest.split('(').next().unwrap_or(rest);
            if name != "every_case_and_test_is_linked_from_the_language_doc" {
                assert!(
                    section.contains(&format!("`{name}`")),
                    "test {name} is not in docs/language.md §15"
                );
            }
        }
    }
}
