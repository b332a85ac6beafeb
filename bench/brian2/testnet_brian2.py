#!/usr/bin/env python3
"""The emulator's benchmark network (runtime/src/emu/testnet.rs) in Brian2.

Reads the JSON written by the Rust exporter in ./export (the per-neuron constants the emulator
really uses, after bias quantisation and optionally chip 3's frozen mismatch; every synapse's
weight current; the input trains; the emulator's own spike counts), builds the same model in
Brian2 and runs it in one of Brian2's modes, then compares the mean firing rate of the active
neurons with the emulator's reference (Euler, 10 us) and fast integrators.

Model (docs/reference/rolls-chip.md sections 3.1-3.5, as implemented by snn_runtime::emu):
* soma: teili DPI adaptive exponential I&F, current mode,
    tau (1 + Ith/(Imem+I0)) dImem/dt = (Ith/Itau)(Iin + I0 + Ia - Iahp) - Ith - (1 + (Iahp-Ia)/Itau) Imem
    Ia = Iagain / (1 + exp(-(Imem - Iath)/Ianorm)),  spike at Imem > Ispkthr, reset to Ireset,
    held there for the refractory period, floored at I0;  integrated with --method (Euler default);
* five linear DPIs per neuron (STP exc/inh, plastic, virtual exc/inh) with a pulse extender,
    tau_s dI/dt = -I + gain * sum(Iw * pulse(t)), floored at I0, integrated exactly per step
    (or by Euler with --dpi euler, which is what the emulator's reference does);
* the plastic synapses' calcium-gated bistable rule (Brader/Fusi form of section 3.5) with
    lazily integrated drift, as in runtime/src/emu/plastic.rs;
* adaptation is off in the default biases (jump 0): it is left out when every jump is 0.

Pulses: a pulse of n_k = pulse_ticks * 10 us is represented on the Brian2 grid by a drive that
is on for round(n_k / dt) steps (at least one) with its weight scaled so the charge I_w * t_pulse
is exact; at dt = 10 us this is the emulator's pulse exactly, at dt = 100 us the 20 us STP and
plastic pulses become one-step pulses of a fifth of the current.

Usage: python testnet_brian2.py --net net.json --mode cpp_standalone --dt-us 100 --seconds 10
"""

import argparse
import json
import math
import os
import shutil
import sys
import tempfile
import time

# One core: no threaded BLAS, no OpenMP (must be set before numpy is imported).
for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import numpy as np  # noqa: E402

CLASSES = ("npe", "npi", "pe", "ve", "vi")  # NPDPIE, NPDPII, PDPIE, VDPIE, VDPII


def parse_args():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--net", required=True, help="JSON from the Rust exporter (export/)")
    p.add_argument("--mode", default="cpp_standalone", choices=["numpy", "cython", "cpp_standalone"])
    p.add_argument("--dt-us", type=float, default=100.0, help="time step in us (default 100)")
    p.add_argument("--seconds", type=float, default=None, help="simulated seconds (default: the export's)")
    p.add_argument("--method", default="euler", help="Brian2 state updater of the soma (euler, rk2, rk4)")
    p.add_argument("--dpi", default="exact", choices=["exact", "euler"], help="DPI integration per step")
    p.add_argument("--warmup-ms", type=float, default=1.0,
                   help="runtime modes: the first run() of this length absorbs code generation and compilation")
    p.add_argument("--build-dir", default=None, help="cpp_standalone project dir (default: a fresh temp dir)")
    p.add_argument("--repeat", type=int, default=1,
                   help="cpp_standalone: run the compiled binary this many times; the RTF is from the fastest run")
    p.add_argument("--out", default=None, help="write the result as JSON here")
    return p.parse_args()


def build(net, args):
    """Create every Brian2 object of the network; returns (Network, neurons, spike monitor)."""
    import brian2 as b2
    from brian2 import amp, second, Hz

    dt = args.dt_us * 1e-6
    tick = net["tick_s"]
    I0 = net["I0"]
    ns = net["neurons"]
    N = len(ns)
    col = lambda key: np.array([n[key] for n in ns], dtype=float)  # noqa: E731

    # Pulse representation per class: steps on the grid and the weight scale that keeps the
    # charge exact (the pulse widths are the same for every neuron: no mismatch on them).
    pulse_s = [ns[0]["pulse_ticks"][k] * tick for k in range(5)]
    steps = [max(1, int(round(pulse_s[k] / dt))) for k in range(5)]
    scale = [pulse_s[k] / (steps[k] * dt) for k in range(5)]

    use_ahp = any(n["ahp_jump"] > 0 for n in ns)
    ahp_term = "Iahp" if use_ahp else "0*amp"
    eqs = f"""
    dImem/dt = (a_s - b_s*Imem) / (tau*(1 + Ith/(Imem + I_0))) : amp (unless refractory)
    a_s = (Ith/Itau)*(Iin + I_0 + Ia - {ahp_term}) - Ith : amp
    b_s = 1 + ({ahp_term} - Ia)/Itau : 1
    Ia = Iagain/(1 + exp(-(Imem - Iath)/Ianorm)) : amp
    Iin = clip(I_0 + int(Imem > Inmda)*(Ipe - I_0) + (Inpe - I_0) - (Inpi - I_0) + (Ive - I_0) - (Ivi - I_0) + Idc, I_0, 1*amp) : amp
    Itau : amp (constant)
    tau : second (constant)
    Ith : amp (constant)
    Idc : amp (constant)
    Ireset : amp (constant)
    Ispkthr : amp (constant)
    Iagain : amp (constant)
    Iath : amp (constant)
    Inmda : amp (constant)
    tref : second (constant)
    ca_jump : amp (constant)
    tau_ca : second (constant)
    th1 : amp (constant)
    th2 : amp (constant)
    th3 : amp (constant)
    theta_mem : amp (constant)
    Ca : amp
    tca : second
    """
    for c in CLASSES:
        eqs += f"""
    I{c} : amp
    D{c} : amp
    g{c} : 1 (constant)
    d{c} : 1 (constant)
    """
    if use_ahp:
        eqs += """
    Iahp : amp
    ahp_jump : amp (constant)
    dahp : 1 (constant)
    """
    reset = "Imem = Ireset\nCa = Ca*exp(-(t - tca)/tau_ca) + ca_jump\ntca = t"
    if use_ahp:
        reset += "\nIahp += ahp_jump"
    namespace = {"I_0": I0 * amp, "Ianorm": net["Ianorm"] * amp}
    G = b2.NeuronGroup(N, eqs, threshold="Imem > Ispkthr", reset=reset, refractory="tref",
                       method=args.method, namespace=namespace, name="neurons")

    G.Itau = col("i_tau") * amp
    G.tau = col("tau") * second
    G.Ith = col("i_th") * amp
    G.Idc = col("i_dc") * amp
    G.Ireset = col("i_reset") * amp
    G.Ispkthr = col("i_spkthr") * amp
    G.Iagain = col("i_again") * amp
    G.Iath = col("i_ath") * amp
    G.Inmda = col("i_nmda") * amp
    # The emulator holds the soma at I_reset for n_ref ticks after the spike tick; Brian2 holds
    # a neuron for the steps with timestep(t - lastspike) < timestep(tref), i.e. one step fewer
    # than tref/dt after the spike step: so tref = (held steps + 1) dt.
    held = np.maximum(1, np.round(col("n_ref") * tick / dt))
    G.tref = (held + 1) * dt * second
    G.ca_jump = col("ca_jump") * amp
    G.tau_ca = col("tau_ca") * second
    th = np.array([n["theta_ca"] for n in ns])
    G.th1, G.th2, G.th3 = th[:, 0] * amp, th[:, 1] * amp, th[:, 2] * amp
    G.theta_mem = col("theta_mem") * amp
    G.Imem = I0 * amp
    G.Ca = 0 * amp
    G.tca = 0 * second
    tau_lin = np.array([n["tau_lin"] for n in ns])
    gains = np.array([n["gain"] for n in ns])
    for k, c in enumerate(CLASSES):
        setattr(G, f"I{c}", I0 * amp)
        setattr(G, f"g{c}", gains[:, k])
        d = np.exp(-dt / tau_lin[:, k]) if args.dpi == "exact" else 1.0 - dt / tau_lin[:, k]
        setattr(G, f"d{c}", d)
    if use_ahp:
        G.ahp_jump = col("ahp_jump") * amp
        G.dahp = np.exp(-dt / tau_lin[:, 5]) if args.dpi == "exact" else 1.0 - dt / tau_lin[:, 5]

    # Linear integrators first in every step (the emulator's reference order: synapses, then
    # the soma with the new synaptic currents), exactly for a drive constant over the step. The
    # soma's floor at I0 is applied here too: it cannot matter in between (the threshold and
    # the learning rule only compare I_mem with currents far above I0).
    code = []
    for k, c in enumerate(CLASSES):
        code.append(f"I{c} = clip(g{c}*D{c} + (I{c} - g{c}*D{c})*d{c}, I_0, 1*amp)")
        if steps[k] == 1:
            code.append(f"D{c} = 0*amp")  # a one-step pulse: used once
    if use_ahp:
        code.append("Iahp = Iahp*dahp")
    code.append("Imem = clip(Imem, I_0, 1*amp)")
    G.run_regularly("\n".join(code), when="before_groups", name="linear")

    def pathway(k, weight_expr):
        """on_pre dict (and the 'off' delay) of a pulse of class k with weight weight_expr."""
        c = CLASSES[k]
        on = {"pre": f"D{c}_post += {scale[k]!r}*{weight_expr}"}
        if steps[k] > 1:
            on["off"] = f"D{c}_post -= {scale[k]!r}*{weight_expr}"
        return on

    objs = [G]
    # Static (STP array) synapses: excitatory and inhibitory classes.
    st = np.array(net["static"], dtype=float)
    for cls in (0, 1):
        sel = st[:, 2] == cls
        S = b2.Synapses(G, G, "iw : amp (constant)", on_pre=pathway(cls, "iw"),
                        namespace=namespace, name=f"stp_{CLASSES[cls]}")
        S.connect(i=st[sel, 0].astype(int), j=st[sel, 1].astype(int))
        S.iw = st[sel, 3] * amp
        if steps[cls] > 1:
            S.off.delay = steps[cls] * dt * second
        objs.append(S)

    # Plastic (LTP array) synapses with the stop-learning rule, lazily drifting weight.
    pl = net["plastic"]
    learn = f"""
    w = clip(w + alpha*(t - tlast)*int(w > theta_w) - beta*(t - tlast)*int(w <= theta_w), 0, 1)
    tlast = t
    ca = Ca_post*exp(-(t - tca_post)/tau_ca_post)
    w = clip(w + up*int(Imem_post > theta_mem_post and ca > th1_post and ca < th3_post) - down*int(Imem_post <= theta_mem_post and ca > th1_post and ca < th2_post), 0, 1)
    Dpe_post += {scale[2]!r}*iwh*int(w > theta_w)
    """
    on_pl = {"pre": learn}
    if steps[2] > 1:
        # The pulse ends with the weight current it started with.
        on_pl["off"] = f"Dpe_post -= {scale[2]!r}*iwon"
        on_pl["pre"] += "\niwon = iwh*int(w > theta_w)"
    pmodel = """
    w : 1
    tlast : second
    theta_w : 1 (constant)
    alpha : Hz (constant)
    beta : Hz (constant)
    up : 1 (constant)
    down : 1 (constant)
    iwh : amp (constant)
    iwon : amp
    """
    P = b2.Synapses(G, G, pmodel, on_pre=on_pl, namespace=namespace, name="ltp")
    P.connect(i=[s["pre"] for s in pl], j=[s["post"] for s in pl])
    P.w = 0
    P.tlast = 0 * second
    for key, attr, unit in (("theta_w", "theta_w", 1), ("alpha", "alpha", Hz), ("beta", "beta", Hz),
                            ("up", "up", 1), ("down", "down", 1), ("i_w_high", "iwh", amp)):
        setattr(P, attr, np.array([s[key] for s in pl]) * unit)
    if steps[2] > 1:
        P.off.delay = steps[2] * dt * second
    objs.append(P)

    # External input: the virtual rows 512..519, quantised like the emulator's AER input (to
    # the first grid step at or after the event).
    stim = np.array(net["stimuli"], dtype=np.int64)
    if args.seconds is not None:
        stim = stim[stim[:, 0] < args.seconds * 1e6]
    addrs = np.unique(stim[:, 1])
    index_of = {int(a): i for i, a in enumerate(addrs)}
    dt_us = args.dt_us
    t_q = np.ceil(stim[:, 0] / dt_us - 1e-9) * dt_us * 1e-6
    idx = np.array([index_of[int(a)] for a in stim[:, 1]])
    order = np.lexsort((idx, t_q))
    SG = b2.SpikeGeneratorGroup(len(addrs), idx[order], t_q[order] * second, name="aer_in")
    objs.append(SG)
    for k in (3, 4):
        pre, post, w = [], [], []
        for a in addrs:
            row, n = int(a) // 256, int(a) % 256
            if (row < 516) == (k == 3):
                pre.append(index_of[int(a)])
                post.append(n)
                w.append(ns[n]["virt_w"][row - 512])
        if not pre:
            continue
        V = b2.Synapses(SG, G, "iw : amp (constant)", on_pre=pathway(k, "iw"),
                        namespace=namespace, name=f"virt_{CLASSES[k]}")
        V.connect(i=pre, j=post)
        V.iw = np.array(w) * amp
        if steps[k] > 1:
            V.off.delay = steps[k] * dt * second
        objs.append(V)

    M = b2.SpikeMonitor(G, record=False, name="spikes")
    objs.append(M)
    return b2.Network(*objs), G, M, P, {"steps": steps, "scale": scale, "use_ahp": use_ahp}


def main():
    args = parse_args()
    with open(args.net) as f:
        net = json.load(f)
    T = args.seconds if args.seconds is not None else net["seconds"]
    if T > net["seconds"] + 1e-9:
        sys.exit(f"the export has only {net['seconds']} s of input")

    import brian2 as b2
    from brian2 import second

    b2.prefs.codegen.target = "numpy" if args.mode == "numpy" else "cython"
    b2.defaultclock.dt = args.dt_us * 1e-6 * second
    tmp = tempfile.mkdtemp(prefix="b2testnet_")
    timing = {}
    if args.mode == "cython":
        # A fresh cache, so the compile time below is a real compilation.
        b2.prefs.codegen.runtime.cython.cache_dir = os.path.join(tmp, "cython_cache")
    if args.mode == "cpp_standalone":
        b2.set_device("cpp_standalone", build_on_run=False)
        b2.prefs.devices.cpp_standalone.openmp_threads = 0

    t0 = time.perf_counter()
    network, G, M, P, info = build(net, args)
    # Object creation; in cython mode this already compiles the synapse-creation code.
    timing["build_objects_s"] = time.perf_counter() - t0

    if args.mode == "cpp_standalone":
        network.run(T * second, report=None)
        d = args.build_dir or os.path.join(tmp, "standalone")
        t1 = time.perf_counter()
        b2.device.build(directory=d, compile=True, run=False, clean=True)
        timing["compile_s"] = time.perf_counter() - t1  # code generation + g++
        runs, walls = [], []
        for _ in range(max(1, args.repeat)):
            t2 = time.perf_counter()
            b2.device.run(directory=d, with_output=False, run_args=[])
            walls.append(time.perf_counter() - t2)  # the process, incl. array I/O
            runs.append(b2.device._last_run_time)  # the network's run loop alone
        timing["binary_wall_s"] = min(walls)
        timing["sim_wall_all_s"] = runs
        timing["sim_wall_s"] = min(runs)
        timed_sim = T
    else:
        warm = args.warmup_ms * 1e-3
        t1 = time.perf_counter()
        network.run(warm * second, report=None)
        timing["compile_s"] = time.perf_counter() - t1  # code generation (+ Cython) + warm-up
        t2 = time.perf_counter()
        network.run((T - warm) * second, report=None)
        timing["sim_wall_s"] = time.perf_counter() - t2
        timed_sim = T - warm

    counts = np.asarray(M.count[:], dtype=float)
    w_final = np.asarray(P.w[:], dtype=float)
    rate = counts / T
    emu = net["emulator"]
    ref = np.asarray(emu["reference"]["counts"], dtype=float) / net["seconds"]
    fast = np.asarray(emu["fast"]["counts"], dtype=float) / net["seconds"]
    if abs(T - net["seconds"]) > 1e-9:
        print(f"warning: emulator rates are over {net['seconds']} s, Brian2 over {T} s", file=sys.stderr)
    active = ref >= 5.0
    mean = lambda r: float(r[active].mean())  # noqa: E731
    high = [bool(w > s["theta_w"]) for w, s in zip(w_final, net["plastic"])]
    emu_high = [p["high"] for p in emu["reference"]["plastic_final"]]
    res = {
        "brian2": b2.__version__,
        "numpy": np.__version__,
        "python": sys.version.split()[0],
        "mode": args.mode,
        "dt_us": args.dt_us,
        "method": args.method,
        "dpi": args.dpi,
        "seconds": T,
        "chip": net["chip"],
        "mismatch": net["mismatch"],
        "pulse_steps": info["steps"],
        "timing": timing,
        "loadavg_end": list(os.getloadavg()),
        "rtf": timed_sim / timing["sim_wall_s"],
        "active": int(active.sum()),
        "mean_rate_hz": mean(rate),
        "emu_reference_mean_hz": mean(ref),
        "emu_fast_mean_hz": mean(fast),
        "diff_vs_reference_pct": 100.0 * (mean(rate) / mean(ref) - 1.0),
        "fast_vs_reference_pct": 100.0 * (mean(fast) / mean(ref) - 1.0),
        "neuron_corr_vs_reference": float(np.corrcoef(rate[active], ref[active])[0, 1]),
        "neuron_max_abs_diff_hz": float(np.abs(rate[active] - ref[active]).max()),
        "spikes": int(counts.sum()),
        "plastic_high": int(sum(high)),
        "plastic_high_emulator_reference": int(sum(emu_high)),
        "plastic_state_agreement": int(sum(a == b for a, b in zip(high, emu_high))),
        "rates_hz": rate.tolist(),
    }
    print(
        f"brian2 {res['brian2']} {args.mode} dt={args.dt_us:g}us {args.method}/{args.dpi}: "
        f"RTF {res['rtf']:.2f}x (sim {timing['sim_wall_s']:.3f} s wall for {timed_sim:.3f} s), "
        f"compile {timing['compile_s']:.2f} s; {res['active']} active: {res['mean_rate_hz']:.2f} Hz vs "
        f"emulator reference {res['emu_reference_mean_hz']:.2f} Hz ({res['diff_vs_reference_pct']:+.2f} %), "
        f"fast {res['emu_fast_mean_hz']:.2f} Hz ({res['fast_vs_reference_pct']:+.2f} %); "
        f"per-neuron r = {res['neuron_corr_vs_reference']:.4f}; plastic high {res['plastic_high']} "
        f"(emulator {res['plastic_high_emulator_reference']}, agree {res['plastic_state_agreement']}/20)"
    )
    if args.out:
        with open(args.out, "w") as f:
            json.dump(res, f, indent=1)
    shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
