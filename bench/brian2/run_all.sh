#!/usr/bin/env bash
# Reproduces docs/brian2.md: exports the emulator's benchmark network (and the emulator's own
# rates), runs it in Brian2's modes, prints the table. Not part of CI.
#   PY=/path/to/python (default python3, with brian2 installed: python3 -m pip install brian2)
#   SECONDS_SIM=10 (simulated seconds)
set -euo pipefail
cd "$(dirname "$0")"
PY=${PY:-python3}
T=${SECONDS_SIM:-10}
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1
mkdir -p out
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-$PWD/export/target}
cargo build --release --manifest-path export/Cargo.toml
EXP="$CARGO_TARGET_DIR/release/brian2-export"
# Each emulator integrator runs 5 times (deterministic: same spikes), the fastest wall time counts.
uptime
"$EXP" --chip 3 --seconds "$T" --repeat 5 --out out/net_mm.json
"$EXP" --chip 3 --no-mismatch --seconds "$T" --repeat 5 --out out/net_nomm.json
run() { uptime; # name net mode dt method dpi; cpp_standalone binaries also run 5 times, fastest counts
  "$PY" testnet_brian2.py --net "out/net_$2.json" --mode "$3" --dt-us "$4" --method "$5" --dpi "$6" \
    --seconds "$T" --repeat 5 --out "out/$1.json"
}
# Equivalence check at the emulator reference's own step (Euler soma and DPIs, 10 us).
run nomm_cpp_10_euler_euler nomm cpp_standalone 10 euler euler
run mm_cpp_10_euler_euler mm cpp_standalone 10 euler euler
run mm_cpp_10_euler_exact mm cpp_standalone 10 euler exact
# The issue's setting: dt = 0.1 ms, every mode.
run mm_cpp_100_euler_exact mm cpp_standalone 100 euler exact
run mm_cython_100_euler_exact mm cython 100 euler exact
run mm_numpy_100_euler_exact mm numpy 100 euler exact
run mm_cpp_100_rk2_exact mm cpp_standalone 100 rk2 exact
run mm_cpp_100_rk4_exact mm cpp_standalone 100 rk4 exact
run nomm_cpp_100_euler_exact nomm cpp_standalone 100 euler exact
# A finer step in the fastest mode.
run mm_cpp_20_euler_exact mm cpp_standalone 20 euler exact
"$PY" table.py out/net_mm.json out/net_nomm.json out/mm_*.json out/nomm_*.json
