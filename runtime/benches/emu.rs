//! Emulator speed: the real-time factor (simulated s per wall s, one core) for the fast and
//! the reference integrator, and the rate error of the fast one against the reference, on
//! * the paper's controller (`examples/controller.snn` compiled for chip N with that chip's
//!   profile, as `snn run --chip N` does) under its closed-loop input: one closed-loop run of
//!   an experiment records the stimulus the interface sends to the chip (and the learning
//!   switches), which is then replayed open loop into both integrators (`controller` module);
//! * a ~96-neuron network resembling the controller (`snn_runtime::emu::testnet`).
//!
//! `cargo bench -p snn-runtime --bench emu` prints both summaries first (RTF and rate errors
//! from timed runs), then the divan measurements (time per simulated second).
#![allow(clippy::print_stdout, missing_docs)]

#[path = "../tests/common/mod.rs"]
mod common;
#[path = "emu/controller.rs"]
mod controller;

use std::time::Instant;

use snn_runtime::emu::{Chip, ChipConfig, FastTol, Integrator, OutEvent, testnet};

const SIM_US: u64 = 2_000_000;

/// A programmed network chip with its stimuli queued for `[0, until_us)`.
fn network(cfg: ChipConfig, until_us: u64) -> Chip {
    network_on(3, cfg, until_us)
}

/// [`network`] on chip `seed`.
fn network_on(seed: u64, cfg: ChipConfig, until_us: u64) -> Chip {
    let mut chip = Chip::new(seed, cfg);
    for w in testnet::words() {
        // The testnet words are valid by construction.
        chip.apply(w).expect("valid testnet word");
    }
    chip.push_stimuli(testnet::stimuli(0, until_us))
        .expect("stimuli in the future");
    chip
}

/// CPU time this thread has run (s), from `/proc/thread-self/schedstat` (Linux; ns
/// resolution). On a loaded box the wall time includes waiting for a core; the CPU time does
/// not, so both are reported.
pub(crate) fn cpu_s() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

/// Like [`run`], also returning the thread's CPU time (s) if the OS reports it.
fn run_timed(cfg: ChipConfig, until_us: u64) -> (Vec<OutEvent>, f64, Option<f64>, u64) {
    run_timed_on(3, cfg, until_us)
}

/// [`run_timed`] on chip `seed`.
fn run_timed_on(
    seed: u64,
    cfg: ChipConfig,
    until_us: u64,
) -> (Vec<OutEvent>, f64, Option<f64>, u64) {
    let mut chip = network_on(seed, cfg, until_us);
    let mut out = Vec::new();
    let c0 = cpu_s();
    let t = Instant::now();
    // Closed-loop style: advance in 5 ms slices.
    let mut now = 0;
    while now < until_us {
        now += 5_000;
        chip.run_until(now, &mut out);
    }
    let el = t.elapsed().as_secs_f64();
    let cpu = c0.zip(cpu_s()).map(|(a, b)| b - a);
    if std::env::var_os("EMU_REJECTS").is_some() {
        println!(
            "  rejected attempts: {} of {}",
            chip.rejected_steps(),
            chip.soma_steps()
        );
    }
    (out, el, cpu, chip.soma_steps())
}

fn rates(out: &[OutEvent], dur_s: f64) -> Vec<f64> {
    let mut r = vec![0.0; snn_rolls::NEURONS];
    for e in out {
        r[usize::from(e.neuron)] += 1.0 / dur_s;
    }
    r
}

/// The fast configuration, with `EMU_WINDOW=ticks` and `EMU_TOL=rtol,atol` overrides (tuning).
pub(crate) fn cfg_from_env() -> ChipConfig {
    let mut cfg = ChipConfig::default();
    if let Some(w) = std::env::var("EMU_WINDOW")
        .ok()
        .and_then(|s| s.parse().ok())
    {
        cfg.window_ticks = w;
    }
    // EMU_TOL=rtol,atol overrides the fast integrator's tolerances (for tuning).
    if let Some((r, a)) = std::env::var("EMU_TOL").ok().and_then(|s| {
        let (r, a) = s.split_once(',')?;
        Some((r.parse().ok()?, a.parse().ok()?))
    }) {
        cfg.integrator = Integrator::Fast(FastTol { rtol: r, atol: a });
    }
    cfg
}

fn summary() {
    let dur = SIM_US as f64 * 1e-6;
    let cfg = cfg_from_env();
    // The fast run is repeated (best of EMU_REPEAT, default 3) so a busy box shows less.
    let reps: usize = std::env::var("EMU_REPEAT")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3);
    let mut best: Option<(Vec<OutEvent>, f64, Option<f64>, u64)> = None;
    for _ in 0..reps.max(1) {
        let r = run_timed(cfg, SIM_US);
        if best.as_ref().is_none_or(|b| r.1 < b.1) {
            best = Some(r);
        }
    }
    // At least one repetition ran.
    let (fo, fw, fc, fs) = best.expect("one run");
    let (ro, rw, rc, rs) = run_timed(ChipConfig::reference(), SIM_US);
    let (fr, rr) = (rates(&fo, dur), rates(&ro, dur));
    let active: Vec<usize> = (0..snn_rolls::NEURONS).filter(|&n| rr[n] >= 5.0).collect();
    let mean = |r: &[f64]| active.iter().map(|&n| r[n]).sum::<f64>() / active.len().max(1) as f64;
    let (mf, mr) = (mean(&fr), mean(&rr));
    let worst = active
        .iter()
        .map(|&n| ((fr[n] - rr[n]) / rr[n]).abs())
        .fold(0.0, f64::max);
    println!(
        "emu summary: {} neurons active (>= 5 Hz), {} / {} spikes fast / reference in {dur} s",
        active.len(),
        fo.len(),
        ro.len()
    );
    let per_cpu = |c: Option<f64>| c.map_or("n/a".to_string(), |c| format!("{:.1}x", dur / c));
    println!(
        "  fast:      {:8.1}x real time ({fw:.4} s wall; per CPU s {}; {:.0} soma steps per simulated s)",
        dur / fw,
        per_cpu(fc),
        fs as f64 / dur
    );
    println!(
        "  reference: {:8.1}x real time ({rw:.4} s wall; per CPU s {}; {:.0} soma steps per simulated s)",
        dur / rw,
        per_cpu(rc),
        rs as f64 / dur
    );
    println!(
        "  mean rate of active neurons: fast {mf:.2} Hz, reference {mr:.2} Hz, error {:+.2} %; worst neuron {:.2} %",
        100.0 * (mf / mr - 1.0),
        100.0 * worst
    );
    // The network is competitive (a winner-take-all flip moves single neurons by 10-20 %),
    // so its mean rate error on one chip has a spread of a few 0.1 %: also report chips 1-5.
    if std::env::var_os("EMU_ONE_CHIP").is_none() {
        let mut errs = Vec::new();
        for seed in 1..=5 {
            let (fo, ..) = run_timed_on(seed, cfg, SIM_US);
            let (ro, ..) = run_timed_on(seed, ChipConfig::reference(), SIM_US);
            let (fr, rr) = (rates(&fo, dur), rates(&ro, dur));
            let act: Vec<usize> = (0..snn_rolls::NEURONS).filter(|&n| rr[n] >= 5.0).collect();
            let m = |r: &[f64]| act.iter().map(|&n| r[n]).sum::<f64>();
            errs.push(100.0 * (m(&fr) / m(&rr) - 1.0));
        }
        let mean_abs = errs.iter().map(|e| e.abs()).sum::<f64>() / errs.len() as f64;
        let list: Vec<String> = errs.iter().map(|e| format!("{e:+.2}")).collect();
        println!(
            "  chips 1-5 mean rate error (%): {} (mean |error| {mean_abs:.2} %)",
            list.join(" ")
        );
    }
}

fn main() {
    if std::env::var_os("EMU_PROFILE_FAST").is_some() {
        // For `perf` / `valgrind`: only the fast integrator, EMU_PROFILE_S (default 10)
        // simulated seconds.
        let secs: u64 = std::env::var("EMU_PROFILE_S")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(10);
        let (o, w, c, _) = run_timed(cfg_from_env(), secs * 1_000_000);
        println!(
            "{} spikes, {:.1}x real time, {:.1}x per CPU s",
            o.len(),
            secs as f64 / w,
            c.map_or(f64::NAN, |c| secs as f64 / c)
        );
        return;
    }
    if std::env::var_os("EMU_PROFILE_CTRL").is_some() {
        controller::profile_fast(cfg_from_env());
        return;
    }
    if std::env::var_os("EMU_NO_CTRL").is_none() {
        controller::summary(cfg_from_env());
    }
    if std::env::var_os("EMU_NO_TESTNET").is_none() {
        summary();
    }
    if std::env::var_os("EMU_SUMMARY_ONLY").is_none() {
        divan::main();
    }
}

/// One simulated second of the network, fast integrator.
#[divan::bench(sample_count = 10)]
fn fast_1s(b: divan::Bencher) {
    b.with_inputs(|| network(ChipConfig::default(), 1_000_000))
        .bench_local_values(|mut chip| {
            let mut out = Vec::new();
            chip.run_until(1_000_000, &mut out);
            out.len()
        });
}

/// 100 simulated ms of the network, reference integrator.
#[divan::bench(sample_count = 5)]
fn reference_100ms(b: divan::Bencher) {
    b.with_inputs(|| network(ChipConfig::reference(), 100_000))
        .bench_local_values(|mut chip| {
            let mut out = Vec::new();
            chip.run_until(100_000, &mut out);
            out.len()
        });
}

/// The controller's learning experiment (85 s, recorded closed-loop input of chip 1) replayed
/// open loop, fast integrator.
#[divan::bench(sample_count = 3)]
fn controller_learning_85s(b: divan::Bencher) {
    let w = controller::chip1_workload("learning");
    b.bench_local(|| controller::replay(w, ChipConfig::default(), u64::MAX).soma_steps);
}

/// The controller's sweep experiment (130 s, recorded closed-loop input of chip 1) replayed
/// open loop, fast integrator.
#[divan::bench(sample_count = 3)]
fn controller_sweep_130s(b: divan::Bencher) {
    let w = controller::chip1_workload("sweep");
    b.bench_local(|| controller::replay(w, ChipConfig::default(), u64::MAX).soma_steps);
}
