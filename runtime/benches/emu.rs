//! Emulator speed: the real-time factor (simulated s per wall s, one core) on a ~96-neuron
//! network resembling the paper's controller (`snn_runtime::emu::testnet`), for the fast and
//! the reference integrator, and the rate error of the fast one against the reference.
//!
//! `cargo bench -p snn-runtime --bench emu` prints a summary first (RTF and rate error from
//! one timed run of each integrator), then the divan measurements (time per simulated second).
#![allow(clippy::print_stdout, missing_docs)]

use std::time::Instant;

use snn_runtime::emu::{Chip, ChipConfig, FastTol, Integrator, OutEvent, testnet};

const SIM_US: u64 = 2_000_000;

/// A programmed network chip with its stimuli queued for `[0, until_us)`.
fn network(cfg: ChipConfig, until_us: u64) -> Chip {
    let mut chip = Chip::new(3, cfg);
    for w in testnet::words() {
        // The testnet words are valid by construction.
        chip.apply(w).expect("valid testnet word");
    }
    chip.push_stimuli(testnet::stimuli(0, until_us))
        .expect("stimuli in the future");
    chip
}

fn run(cfg: ChipConfig, until_us: u64) -> (Vec<OutEvent>, f64, u64) {
    let mut chip = network(cfg, until_us);
    let mut out = Vec::new();
    let t = Instant::now();
    // Closed-loop style: advance in 5 ms slices.
    let mut now = 0;
    while now < until_us {
        now += 5_000;
        chip.run_until(now, &mut out);
    }
    let el = t.elapsed().as_secs_f64();
    if std::env::var_os("EMU_REJECTS").is_some() {
        println!(
            "  rejected attempts: {} of {}",
            chip.rejected_steps(),
            chip.soma_steps()
        );
    }
    (out, el, chip.soma_steps())
}

fn rates(out: &[OutEvent], dur_s: f64) -> Vec<f64> {
    let mut r = vec![0.0; 256];
    for e in out {
        r[usize::from(e.neuron)] += 1.0 / dur_s;
    }
    r
}

fn summary() {
    let dur = SIM_US as f64 * 1e-6;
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
    let (fo, fw, fs) = run(cfg, SIM_US);
    let (ro, rw, rs) = run(ChipConfig::reference(), SIM_US);
    let (fr, rr) = (rates(&fo, dur), rates(&ro, dur));
    let active: Vec<usize> = (0..256).filter(|&n| rr[n] >= 5.0).collect();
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
    println!(
        "  fast:      {:8.1}x real time ({fw:.4} s wall, {:.0} soma steps per simulated s)",
        dur / fw,
        fs as f64 / dur
    );
    println!(
        "  reference: {:8.1}x real time ({rw:.4} s wall, {:.0} soma steps per simulated s)",
        dur / rw,
        rs as f64 / dur
    );
    println!(
        "  mean rate of active neurons: fast {mf:.2} Hz, reference {mr:.2} Hz, error {:+.2} %; worst neuron {:.2} %",
        100.0 * (mf / mr - 1.0),
        100.0 * worst
    );
}

fn main() {
    if std::env::var_os("EMU_PROFILE_FAST").is_some() {
        // For `perf`: only the fast integrator, 10 simulated seconds.
        let (o, w, _) = run(ChipConfig::default(), 10_000_000);
        println!("{} spikes, {:.1}x real time", o.len(), 10.0 / w);
        return;
    }
    summary();
    divan::main();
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
