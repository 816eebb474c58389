#!/usr/bin/env bash
# Wall time of the 0.5 s 2D dam break (default MPS, and SPH at c0 = 39.6 m/s) alone and beside one
# busy process (`yes > /dev/null`), with the thread count fixed at the cores (--threads N) and
# chosen by the run (no --threads: the team follows the cores other work leaves free), in
# alternation, R rounds (default 3). Results: bench/results/competing_load.txt.
# Usage: bench/competing_load.sh [R] [BINARY]
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=${1:-3}
bin=${2:-build/ringflow}
cores=$(nproc)
mkdir -p bench/results
log=bench/results/competing_load.txt
out=$(mktemp -d)
trap 'rm -rf "$out"; [[ -n "${busy:-}" ]] && kill "$busy" 2>/dev/null || true' EXIT
wall() {  # case mode -> seconds
  local extra=() threads=()
  [[ $1 == sph ]] && extra=(--set sph.sound_speed=39.6)
  [[ $2 == fixed ]] && threads=(--threads "$cores")
  local scene=cases/dam_break_2d.toml
  [[ $1 == sph ]] && scene=cases/dam_break_2d_sph.toml
  "$bin" run "$scene" --set simulation.end_time=0.5 "${extra[@]}" "${threads[@]}" --quiet --out "$out/run" > /dev/null
  /usr/bin/python3 -c "import json,sys; s=json.load(open(sys.argv[1])); print(f\"{s['wall_time_s']:.2f} {s['threads'].get('mean', s['threads']['most']):.2f}\")" "$out/run/summary.json"
}
{
  echo "# $(date -u +%F) $(git rev-parse --short HEAD) on $(nproc) cores ($(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs))"
  echo "# method mode load wall_s mean_threads"
  for r in $(seq 1 "$rounds"); do
    for method in mps sph; do
      for mode in fixed auto; do
        echo "$method $mode idle $(wall $method $mode)"
        yes > /dev/null & busy=$!
        echo "$method $mode loaded $(wall $method $mode)"
        kill "$busy"; wait "$busy" 2>/dev/null || true; busy=
      done
    done
  done
} | tee "$log"
/usr/bin/python3 - "$log" <<'PY'
import sys, statistics
rows = [l.split() for l in open(sys.argv[1]) if l.strip() and not l.startswith("#")]
for method in ("mps", "sph"):
    for mode in ("fixed", "auto"):
        idle = [float(r[3]) for r in rows if r[:3] == [method, mode, "idle"]]
        loaded = [float(r[3]) for r in rows if r[:3] == [method, mode, "loaded"]]
        ratio = [l / i for i, l in zip(idle, loaded)]
        print(f"{method} {mode:5s}: alone {min(idle):.2f}-{max(idle):.2f} s, beside a busy process {min(loaded):.2f}-{max(loaded):.2f} s,"
              f" slowdown {min(ratio):.2f}-{max(ratio):.2f}x (median {statistics.median(ratio):.2f}x)")
PY
