#!/usr/bin/env bash
# Installs the build tree BUILD into a temporary prefix, builds examples/ against it with
# find_package(ringflow) and runs the example. Usage: package_example.sh BUILD SOURCE
set -euo pipefail
build=$1
source=$2
work=$(mktemp -d "${TMPDIR:-/tmp}/ringflow-package-XXXXXX")
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" > "$work/install.log"
find "$work/prefix" -name ringflowConfig.cmake | grep -q . || { echo "no ringflowConfig.cmake installed"; exit 1; }
cmake -S "$source/examples" -B "$work/example" -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$work/prefix" > "$work/configure.log" \
  || { cat "$work/configure.log"; exit 1; }
cmake --build "$work/example" > "$work/build.log" 2>&1 || { cat "$work/build.log"; exit 1; }
OMP_NUM_THREADS=1 "$work/example/hydrostatic_in_memory"
