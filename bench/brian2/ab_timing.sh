#!/usr/bin/env bash
# Back-to-back timing on a shared box: alternates the emulator (fast and reference integrators,
# via the exporter) with the already compiled Brian2 cpp_standalone binary of the same network.
#   ab_timing.sh BUILD_DIR [ROUNDS]   (BUILD_DIR from testnet_brian2.py --build-dir)
set -euo pipefail
cd "$(dirname "$0")"
B=$1; N=${2:-5}
EXP="${CARGO_TARGET_DIR:-$PWD/export/target}/release/brian2-export"
export OMP_NUM_THREADS=1
for i in $(seq "$N"); do
  echo "round $i: $(cut -d' ' -f1-3 /proc/loadavg)"
  "$EXP" --chip 3 --seconds 10 --out /tmp/ab_net.json
  (cd "$B" && ./main >/dev/null && echo "brian2 cpp_standalone: $(awk '{printf "%.1fx real time (%.3f s)", 10/$1, $1}' results/last_run_info.txt)")
done
