#!/usr/bin/env bash
# Wall time of cases/dam_break_2d.toml: median of N runs (default 5) under /usr/bin/time -v, with
# 2 threads, plus where the time goes (the summary's timing block) and the front error.
# Usage: bench/run_dam_break.sh [N] [extra ringflow options...]
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-5}
shift || true
mkdir -p bench/results
log=bench/results/dam_break_2d.txt
: > "$log"
for k in $(seq 1 "$runs"); do
  out=bench/results/run$k
  /usr/bin/time -v build/ringflow run cases/dam_break_2d.toml --out "$out" --threads 2 --quiet "$@" 2> "$out.time" || true
  wall=$(grep "Elapsed (wall clock)" "$out.time" | awk '{print $NF}')
  rss=$(grep "Maximum resident" "$out.time" | awk '{print $NF}')
  echo "run $k: wall $wall, max RSS ${rss} kB" | tee -a "$log"
done
/usr/bin/python3 - "$runs" <<'PY' | tee -a "$log"
import json, statistics, sys
runs = int(sys.argv[1])
s = [json.load(open(f"bench/results/run{k}/summary.json")) for k in range(1, runs + 1)]
wall = [x["wall_time_s"] for x in s]
print(f"median wall time {statistics.median(wall):.2f} s over {runs} runs (min {min(wall):.2f}, max {max(wall):.2f})")
x = s[0]
p = x["particles"]
print(f"particles {p['fluid']} fluid + {p['wall']} wall + {p['dummy']} dummy, steps {x['steps']}, status {x['status']}")
print(f"particle-steps/s {statistics.median([y['particle_steps_per_s'] for y in s]):.3g}")
v = x["validation"]
print(f"front error: RMS {100*v['martin_moyce_rms']:.1f} %, max {100*v['martin_moyce_max']:.1f} %; "
      f"+0.175 shift: RMS {100*v['martin_moyce_rms_shift_0.175']:.1f} %, max {100*v['martin_moyce_max_shift_0.175']:.1f} %")
if "martin_moyce_third_rms" in v:  # the third-largest x, as the peer codes were scored
    print(f"front error (third-largest x): RMS {100*v['martin_moyce_third_rms']:.1f} %; "
          f"+0.175 shift: RMS {100*v['martin_moyce_third_rms_shift_0.175']:.1f} %")
t = x["timing"]
loop = t["time_loop_s"]
print("where the time goes (run 1): " + ", ".join(f"{k[:-2]} {100*t[k]/loop:.0f} %" for k in t if k != "time_loop_s"))
print(f"pressure solve: mean {x['pressure_solver']['mean_iterations']:.1f} CG iterations")
PY
