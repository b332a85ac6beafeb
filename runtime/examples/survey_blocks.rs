//! Surveys of the paper's controller block by block on emulated chips 1, 2 and 3 (the rig of
//! `runtime/tests/controller_blocks.rs`): they print the rates and times that the tests'
//! bounds and `docs/tuning.md` are based on, and assert nothing.
//!
//! ```sh
//! cargo run --release -p snn-runtime --example survey_blocks -- [points|moves|rates|learning]
//! ```
//!
//! Without an argument every survey runs, in that order.
#![allow(clippy::print_stdout, clippy::print_stderr)]

// The tests' rig, compiled here without its tests.
#[allow(dead_code)]
#[path = "../tests/controller_blocks.rs"]
mod blocks;

const SURVEYS: [(&str, fn()); 4] = [
    ("points", survey),
    ("moves", survey_moves),
    ("rates", survey_rates),
    ("learning", survey_learning),
];

fn main() {
    let asked: Vec<String> = std::env::args().skip(1).collect();
    for a in &asked {
        if !SURVEYS.iter().any(|(n, _)| n == a) {
            eprintln!("survey_blocks: unknown survey `{a}` (points, moves, rates, learning)");
            std::process::exit(2);
        }
    }
    for (name, run) in SURVEYS {
        if asked.is_empty() || asked.iter().any(|a| a == name) {
            run();
        }
    }
}

/// Prints every population's rates for a few operating points.
fn survey() {
    for &seed in &blocks::SEEDS {
        for (f, g) in blocks::POINTS {
            let (_, r) = blocks::upstream(seed, f, g);
            println!("chip {seed} f={f} g={g}");
            for (name, v) in &r.0 {
                println!("  {name:10} {}", blocks::fmt(v));
            }
        }
    }
}

/// Prints the move protocol of test (c) for every start command and error: the commands per
/// 50 ms window, the changes (ms after the goal step, new command) and the steps between them;
/// for the start command 1, also the ms / ms_inv / R / mr / T rates of the first 1.2 s.
fn survey_moves() {
    for &seed in &blocks::SEEDS {
        for (f, g) in [(1, 2), (1, 3), (0, 4), (3, 2), (3, 1), (4, 0)] {
            for m in 0..5 {
                let (ch, text, t) = blocks::moves(seed, f, g, m, 60);
                let mut last = 0;
                let steps: Vec<u64> = ch.iter().map(|&(t, _)| (t - last, last = t).0).collect();
                println!("chip {seed} f={f} g={g} m={m}: {text} changes {ch:?} steps {steps:?}");
                for (k, r) in t.iter().enumerate().take(if m == 1 { 24 } else { 0 }) {
                    println!(
                        "  {:4} ms: ms {} | inv {} | r+ {} | r- {} | mr {} | T {}",
                        50 * k + 50,
                        blocks::fmt(r.of("ms")),
                        blocks::fmt(r.of("ms_inv")),
                        blocks::fmt(r.of("rplus")),
                        blocks::fmt(r.of("rminus")),
                        blocks::fmt(r.of("mr")),
                        blocks::fmt(r.of("transform"))
                    );
                }
            }
        }
    }
}

/// Prints ms and mr for each imposed command (no feedback, no goal), and the mean rate of an
/// active mr neuron (the motor gain is 100 / that rate).
fn survey_rates() {
    for &seed in &blocks::SEEDS {
        let mut all = Vec::new();
        for m in 0..5 {
            let mut rig = blocks::kicked(seed, &blocks::Drive::default(), m);
            let r = rig.run(300, 200, &blocks::Drive::default());
            all.extend_from_slice(&r.of("mr")[..=m]);
            println!(
                "chip {seed} ms[{m}] {} -> mr {} | inv {}",
                blocks::fmt(r.of("ms")),
                blocks::fmt(r.of("mr")),
                blocks::fmt(r.of("ms_inv"))
            );
        }
        let mean = all.iter().sum::<f64>() / all.len() as f64;
        println!(
            "chip {seed} mean active mr rate {mean:.1} Hz, gain 100/rate = {:.2}",
            100.0 / mean
        );
        let mut rig = blocks::Rig::new(seed);
        let t = rig.trace(10, 100, &blocks::Drive::default());
        println!(
            "chip {seed} no kick, no input: commands {} (100 ms windows), ms at 1 s {}",
            blocks::commands_text(&t),
            blocks::fmt(t[9].of("ms"))
        );
    }
}

/// Prints the learning run of test (e) for every goal: learn, mr, the learned rows every
/// 500 ms, then the frozen probe.
fn survey_learning() {
    for &seed in &blocks::SEEDS {
        for g in 0..5usize {
            for from_rest in [false, true] {
                let base = blocks::Drive::at(g as u32, g as u32);
                let mut rig = if from_rest {
                    blocks::kicked(seed, &base, g)
                } else {
                    blocks::converged_with_learning(seed, g)
                };
                let when = ["once converged", "from rest"][usize::from(from_rest)];
                println!("chip {seed} g={g} learning {when}");
                for k in 0..6 {
                    let r = rig.run(500, 500, &base);
                    println!(
                        "  {:4} ms: ms {} | learn {} | mr {} | learned {}",
                        500 * k + 500,
                        blocks::fmt(r.of("ms")),
                        blocks::fmt(r.of("learn")),
                        blocks::fmt(r.of("mr")),
                        blocks::learned_text(&rig)
                    );
                }
                let p = blocks::probe(&mut rig, g);
                println!(
                    "  blocks::probe: ms {} | learn {} | mr {}",
                    blocks::fmt(p.of("ms")),
                    blocks::fmt(p.of("learn")),
                    blocks::fmt(p.of("mr"))
                );
            }
        }
    }
}
