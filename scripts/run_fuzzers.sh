#!/usr/bin/env bash
# make fuzz: runs each libFuzzer target (tests/fuzz) for SECONDS (default 60), seeded with the
# project's scenes and meshes plus the regression inputs under tests/fuzz/<target>/. A finding
# (crash, sanitizer report, an exception other than InputError, a timeout, running out of memory)
# is left in BUILD/fuzz-artifacts/<target>/; once fixed, copy it into tests/fuzz/<target>/, where
# the test suite replays it (Fuzz.* tests).
# Usage: scripts/run_fuzzers.sh BUILD_DIR [SECONDS]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:?usage: run_fuzzers.sh BUILD_DIR [SECONDS]}
seconds=${2:-60}
status=0
for target in scene override mesh; do
  corpus="$build/fuzz-corpus/$target"
  artifacts="$build/fuzz-artifacts/$target"
  mkdir -p "$corpus" "$artifacts"
  case $target in
    scene) cp cases/*.toml "$corpus/" ;;
    override)
      for f in cases/dam_break_2d.toml cases/liquid_ring_pump_2d.toml cases/eccentric_rotor_2d.toml; do
        { echo "simulation.spacing=0.004"; cat "$f"; } > "$corpus/$(basename "$f").set"
        { echo "probe[0].position=[0.1, 0.02]"; cat "$f"; } > "$corpus/$(basename "$f").probe"
      done ;;
    mesh)  # first byte: even = STL, odd = OBJ
      for f in meshes/test/*.stl; do [[ -f $f ]] && { printf '\x00'; cat "$f"; } > "$corpus/$(basename "$f")"; done
      for f in meshes/test/*.obj; do [[ -f $f ]] && { printf '\x01'; cat "$f"; } > "$corpus/$(basename "$f")"; done ;;
  esac
  echo "fuzz_$target: ${seconds} s"
  # -max_len 65536: scenes and small meshes; -timeout 10 s per input; -rss_limit_mb 2048.
  if ! LSAN_OPTIONS=suppressions=tests/fuzz/lsan.supp "$build/tests/fuzz/fuzz_$target" -max_total_time="$seconds" -max_len=65536 -timeout=10 -rss_limit_mb=2048 \
        -artifact_prefix="$artifacts/" -print_final_stats=1 "$corpus" tests/fuzz/$target > "$build/fuzz-$target.log" 2>&1; then
    status=1
  fi
  grep -E "^stat::number_of_executed_units|^stat::new_units_added|^#[0-9]+.*DONE" "$build/fuzz-$target.log" | sed 's/^/  /' || true
  found=$(find "$artifacts" -type f | wc -l)
  if (( found > 0 )); then
    echo "  $found finding(s) in $artifacts (log: $build/fuzz-$target.log)"
    status=1
  fi
done
exit $status
