#!/usr/bin/env python3
"""Prints the markdown tables of docs/brian2.md from the exporter's and testnet_brian2.py's JSON.

Usage: python table.py out/net_mm.json out/net_nomm.json out/RESULT.json ...
"""
import json
import sys

nets, results = [], []
for path in sys.argv[1:]:
    with open(path) as f:
        d = json.load(f)
    (nets if "neurons" in d else results).append((path, d))

print("| network | emulator integrator | RTF (one core) | mean rate of the active neurons | vs reference |")
print("|---|---|---|---|---|")
for path, n in nets:
    name = f"chip {n['chip']}, " + ("mismatch" if n["mismatch"] else "no mismatch")
    ref = n["emulator"]["reference"]["counts"]
    active = [i for i, c in enumerate(ref) if c / n["seconds"] >= 5.0]
    mref = sum(ref[i] for i in active) / len(active) / n["seconds"]
    for integ in ("reference", "fast"):
        e = n["emulator"][integ]
        m = sum(e["counts"][i] for i in active) / len(active) / n["seconds"]
        print(f"| {name} | {integ} | {n['seconds'] / e['wall_s']:.1f}x | {m:.2f} Hz ({len(active)} active) "
              f"| {100 * (m / mref - 1):+.2f} % |")

print()
print("| network | Brian2 mode | dt | soma / DPI | RTF (one core) | setup + compile | mean rate | vs emulator reference "
      "| per-neuron r | plastic high (emulator) |")
print("|---|---|---|---|---|---|---|---|---|---|")
for path, r in sorted(results, key=lambda x: (not x[1]["mismatch"], x[1]["dt_us"], x[1]["mode"], x[1]["method"])):
    name = f"chip {r['chip']}, " + ("mismatch" if r["mismatch"] else "no mismatch")
    print(f"| {name} | {r['mode']} | {r['dt_us']:g} us | {r['method']} / {r['dpi']} | {r['rtf']:.2f}x "
          f"| {r['timing']['build_objects_s'] + r['timing']['compile_s']:.0f} s | {r['mean_rate_hz']:.2f} Hz | {r['diff_vs_reference_pct']:+.2f} % "
          f"| {r['neuron_corr_vs_reference']:.4f} | {r['plastic_high']} ({r['plastic_high_emulator_reference']}) |")
