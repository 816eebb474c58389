#!/usr/bin/env bash
# The speed-up of `ringflow sweep --jobs 2` and of two MPI ranks over one point at a time, on one
# machine: the same 4-point sweep (cases/dam_break_2d.toml to 0.5 s, the four kernels of the
# paper's stabilised family) run in each configuration, REPS times in alternation; prints the wall
# time of each run and the medians. Also the sweep's own overhead per point: a 10-point sweep of
# near-empty runs (0.001-0.010 s), process wall minus the run's own wall time.
# Usage: bench/sweep_speedup.sh [REPS]   (default 2; needs an otherwise idle machine)
set -euo pipefail
cd "$(dirname "$0")/.."
reps=${1:-2}
B=build/ringflow
C=cases/dam_break_2d.toml
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
cores=$(nproc)
args=(--vary 'mps.kernel=["standard", "log", "hyperbolic", "cubic"]' --set simulation.end_time=0.5 --no-plots --quiet)
declare -A times
configs=("one point at a time, 1 thread|$B sweep $C --jobs 1 --cores 1"
         "one point at a time, $cores threads|$B sweep $C --jobs 1"
         "--jobs $cores, 1 thread each|$B sweep $C --jobs $cores"
         "mpirun -n $cores, 1 thread each|mpirun -n $cores --bind-to none $B sweep $C")
for rep in $(seq 1 "$reps"); do
  for k in "${!configs[@]}"; do
    name=${configs[$k]%%|*}
    command=${configs[$k]#*|}
    out=$tmp/run_${k}_$rep
    start=$(date +%s.%N)
    eval "$command" '"${args[@]}"' --out "$out" > "$out.log" 2>&1 || { cat "$out.log"; exit 1; }
    end=$(date +%s.%N)
    t=$(awk -v a="$start" -v b="$end" 'BEGIN {print b - a}')
    times[$k]="${times[$k]:-} $t"
    printf '%-36s rep %d: %6.1f s\n' "$name" "$rep" "$t"
  done
done
echo "medians (speed-up over one point at a time on 1 thread):"
base=""
for k in "${!configs[@]}"; do
  name=${configs[$k]%%|*}
  median=$(printf '%s\n' ${times[$k]} | sort -g | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}')
  [ -z "$base" ] && base=$median
  printf '  %-36s %6.1f s  x%.2f\n' "$name" "$median" "$(awk -v a="$base" -v b="$median" 'BEGIN {print a / b}')"
done
# The sweep's overhead per point.
$B sweep $C --vary 'simulation.end_time=[0.001, 0.002, 0.003, 0.004, 0.005, 0.006, 0.007, 0.008, 0.009, 0.01]' \
  --jobs 1 --cores 1 --no-plots --quiet --out "$tmp/overhead" > /dev/null
/usr/bin/python3 - "$tmp/overhead" <<'PY'
import csv, json, os, sys
d = sys.argv[1]
rows = list(csv.DictReader(open(os.path.join(d, "sweep.csv"))))
over = [float(r["wall_time_s"]) - json.load(open(os.path.join(d, r["folder"], "summary.json")))["wall_time_s"] for r in rows]
print(f"overhead per point (process wall minus the run's own): median {sorted(over)[len(over) // 2] * 1e3:.0f} ms, "
      f"range {min(over) * 1e3:.0f}-{max(over) * 1e3:.0f} ms over {len(over)} points")
PY
