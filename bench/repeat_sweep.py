"""An experiment file repeated N times back to back, printed as TOML (stdlib only).

    python3 bench/repeat_sweep.py examples/experiments/sweep.toml 28 > /tmp/sweep_1h.toml

The same schedule `snn suite --sweeps N` builds in memory (src/suite_cmd.rs): the goal events
(`set`/`off` of the goal command) shifted by k x duration for k = 0..N, every other event once,
duration N x duration. Used for the memory measurements of docs/performance.md.
"""
import sys, tomllib
src, n = sys.argv[1], int(sys.argv[2])
exp = tomllib.load(open(src, "rb"))
def secs(v):
    v = str(v).strip()
    if v.endswith("ms"): return float(v[:-2]) / 1000
    if v.endswith("s"): return float(v[:-1])
    return float(v)
dur = secs(exp["duration"])
out = [f'duration = "{dur * n:g} s"']
for k in ("chip_seed", "plant_seed"): out.append(f"{k} = {exp[k]}")
out.append(f'goal = "{exp["goal"]}"')
for sec in ("plant", "metrics"):
    out.append(f"[{sec}]")
    for k, v in exp.get(sec, {}).items(): out.append(f"{k} = {v!r}".replace("'", '"'))
def ev(e, at):
    out.append("[[event]]"); out.append(f'at = "{at:g} s"')
    for k, v in e.items():
        if k != "at": out.append(f"{k} = " + ('"%s"' % v if isinstance(v, str) else str(v).lower()))
goal = exp["goal"]
for e in exp["event"]:
    if e.get("set") != goal and e.get("off") != goal: ev(e, secs(e["at"]))
for k in range(n):
    for e in exp["event"]:
        if e.get("set") == goal or e.get("off") == goal: ev(e, secs(e["at"]) + k * dur)
print("\n".join(out))
