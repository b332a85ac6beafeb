//! Exports the emulator's benchmark network (`snn_runtime::emu::testnet`, the network of
//! `runtime/benches/emu.rs`) for the Brian2 comparison of `docs/brian2.md`: the per-neuron
//! constants the emulator really uses (after bias quantisation and, optionally, chip 3's frozen
//! mismatch), every synapse's weight current, the input trains, and the emulator's own result
//! (spike counts per neuron, final plastic states, wall time) for its reference and fast
//! integrators, run exactly as the benchmark runs them (5 ms closed-loop slices).
//!
//! Nothing here re-implements the model: the constants come from `NeuronConsts::new`,
//! `ChipMismatch::draw` and `SynParams::new`, i.e. the emulator's own code.
//!
//! Usage: `brian2-export [--no-mismatch] [--chip N] [--seconds S] [--repeat N] --out FILE.json`
//! (`--repeat N` runs each integrator N times and keeps the fastest wall time; the runs are
//! deterministic, so the spikes are the same every time).

use std::time::Instant;

use serde_json::{Value, json};
use snn_rolls::circuit::{I_0, I_ANORM, PhysicalParams};
use snn_runtime::emu::mismatch::ChipMismatch;
use snn_runtime::emu::neuron::NeuronConsts;
use snn_runtime::emu::plastic::SynParams;
use snn_runtime::emu::{Chip, ChipConfig, DT, MismatchSpec, OutEvent, testnet};

struct Args {
    chip: u64,
    mismatch: bool,
    seconds: f64,
    repeat: usize,
    out: String,
}

fn parse_args() -> Result<Args, String> {
    let mut a = Args {
        chip: 3,
        mismatch: true,
        seconds: 10.0,
        repeat: 1,
        out: String::new(),
    };
    let mut it = std::env::args().skip(1);
    while let Some(k) = it.next() {
        match k.as_str() {
            "--no-mismatch" => a.mismatch = false,
            "--chip" => a.chip = it.next().and_then(|v| v.parse().ok()).ok_or("--chip N")?,
            "--seconds" => {
                a.seconds = it
                    .next()
                    .and_then(|v| v.parse().ok())
                    .ok_or("--seconds S")?
            }
            "--repeat" => a.repeat = it.next().and_then(|v| v.parse().ok()).ok_or("--repeat N")?,
            "--out" => a.out = it.next().ok_or("--out FILE")?,
            _ => return Err(format!("unknown argument {k}")),
        }
    }
    if a.out.is_empty() {
        return Err("--out FILE is required".into());
    }
    Ok(a)
}

/// One emulator run as the benchmark does it: program by AER words, queue all stimuli, advance
/// in 5 ms slices.
fn run_emulator(seed: u64, cfg: ChipConfig, until_us: u64) -> Result<Value, String> {
    let mut chip = Chip::new(seed, cfg);
    for w in testnet::words() {
        chip.apply(w).map_err(|e| e.to_string())?;
    }
    chip.push_stimuli(testnet::stimuli(0, until_us))
        .map_err(|e| e.to_string())?;
    let mut out: Vec<OutEvent> = Vec::new();
    let t = Instant::now();
    let mut now = 0;
    while now < until_us {
        now += 5_000;
        chip.run_until(now, &mut out);
    }
    let wall = t.elapsed().as_secs_f64();
    let mut counts = vec![0u64; testnet::USED];
    for e in &out {
        if let Some(c) = counts.get_mut(usize::from(e.neuron)) {
            *c += 1;
        }
    }
    let plastic: Vec<Value> = testnet::plastic_synapses()
        .iter()
        .map(|&(pre, post)| {
            json!({
                "pre": pre, "post": post,
                "w": chip.plastic_weight(pre, post),
                "high": chip.plastic_state(pre, post),
            })
        })
        .collect();
    Ok(json!({
        "wall_s": wall,
        "soma_steps": chip.soma_steps(),
        "spikes": out.len(),
        "counts": counts,
        "plastic_final": plastic,
    }))
}

fn neuron_json(c: &NeuronConsts) -> Value {
    json!({
        // The testnet keeps every neuron on τ2 (no SetTau1 word): index 0 of the pairs.
        "i_tau": c.i_tau[0], "tau": c.tau[0], "i_th": c.i_th, "i_dc": c.i_dc,
        "n_ref": c.n_ref, "i_reset": c.i_reset, "i_spkthr": c.i_spkthr,
        "i_again": c.i_again, "i_ath": c.i_ath, "ahp_jump": c.ahp_jump, "i_nmda": c.i_nmda,
        "gain": c.gain, "pulse_ticks": c.pulse, "tau_lin": c.tau_lin, "virt_w": c.virt_w,
        "ca_jump": c.ca_jump, "tau_ca": c.tau_ca, "theta_ca": c.theta_ca,
        "theta_mem": c.theta_mem,
    })
}

fn main() {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("brian2-export: {e}");
            std::process::exit(2);
        }
    };
    let spec = if args.mismatch {
        MismatchSpec::default()
    } else {
        MismatchSpec::none()
    };
    let params = PhysicalParams::default();
    let mm = ChipMismatch::draw(args.chip, spec);
    let neurons: Vec<Value> = (0..testnet::USED)
        .map(|n| neuron_json(&NeuronConsts::new(&params, &mm, n)))
        .collect();

    // Static synapses: the weight current exactly as `emu::deliver` builds it from the latches
    // and the synapse's three branch factors.
    let l = &params.stp;
    let statics: Vec<Value> = testnet::static_synapses()
        .iter()
        .map(|&(pre, post, w)| {
            let m = w.unsigned_abs();
            let (exc, w0, w1) = (w > 0, m == 2 || m == 4, m >= 3);
            let f = &mm.stp[usize::from(post) * 256 + usize::from(pre)];
            let (b, a0, a1) = if exc {
                (l.exc_base, l.exc_w0, l.exc_w1)
            } else {
                (l.inh_base, l.inh_w0, l.inh_w1)
            };
            let mut iw = b * f64::from(f[0]);
            if w0 {
                iw += a0 * f64::from(f[1]);
            }
            if w1 {
                iw += a1 * f64::from(f[2]);
            }
            json!([pre, post, if exc { 0 } else { 1 }, iw])
        })
        .collect();
    let plastic: Vec<Value> = testnet::plastic_synapses()
        .iter()
        .map(|&(pre, post)| {
            let p = SynParams::new(
                &params.learn,
                &mm.ltp[usize::from(post) * 256 + usize::from(pre)],
            );
            json!({
                "pre": pre, "post": post, "theta_w": p.theta_w, "alpha": p.alpha,
                "beta": p.beta, "up": p.up, "down": p.down, "i_w_high": p.i_w_high,
            })
        })
        .collect();
    let until_us = (args.seconds * 1e6).round() as u64;
    let stimuli: Vec<Value> = testnet::stimuli(0, until_us)
        .iter()
        .map(|s| json!([s.t_us, s.addr]))
        .collect();

    let mut emu = serde_json::Map::new();
    for (name, integrator) in [
        ("reference", ChipConfig::reference().integrator),
        ("fast", ChipConfig::default().integrator),
    ] {
        let cfg = ChipConfig {
            mismatch: spec,
            integrator,
            ..ChipConfig::default()
        };
        let mut best: Option<Value> = None;
        let mut walls = Vec::new();
        for _ in 0..args.repeat.max(1) {
            match run_emulator(args.chip, cfg, until_us) {
                Ok(v) => {
                    let w = v["wall_s"].as_f64().unwrap_or(f64::INFINITY);
                    walls.push(w);
                    let better = best
                        .as_ref()
                        .is_none_or(|b| w < b["wall_s"].as_f64().unwrap_or(f64::INFINITY));
                    if better {
                        best = Some(v);
                    }
                }
                Err(e) => {
                    eprintln!("brian2-export: emulator run failed: {e}");
                    std::process::exit(1);
                }
            }
        }
        match best {
            Some(mut v) => {
                v["wall_all_s"] = json!(walls);
                eprintln!(
                    "{name}: {} spikes, {:.1}x real time",
                    v["spikes"],
                    args.seconds / v["wall_s"].as_f64().unwrap_or(f64::NAN)
                );
                emu.insert(name.into(), v);
            }
            None => {
                eprintln!("brian2-export: no run");
                std::process::exit(1);
            }
        }
    }

    let doc = json!({
        "chip": args.chip,
        "mismatch": args.mismatch,
        "seconds": args.seconds,
        "tick_s": DT,
        "I0": I_0,
        "Ianorm": I_ANORM,
        "neurons": neurons,
        "static": statics,
        "plastic": plastic,
        "stimuli": stimuli,
        "emulator": Value::Object(emu),
    });
    let text = match serde_json::to_string(&doc) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("brian2-export: {e}");
            std::process::exit(1);
        }
    };
    if let Err(e) = std::fs::write(&args.out, text) {
        eprintln!("brian2-export: cannot write {}: {e}", args.out);
        std::process::exit(1);
    }
}
