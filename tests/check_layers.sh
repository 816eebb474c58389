#!/usr/bin/env bash
# The include rules of docs/architecture.md: the numerical core (core, neighbor, kernels, mps, sph)
# includes neither the scene model nor io, sim or app; the model includes no solver. Usage:
# check_layers.sh SOURCE_DIR; prints each offending include and exits 1 when there is one.
set -uo pipefail
cd "$1/src"
status=0
for dir in core neighbor kernels mps sph; do
  if grep -nE '#include "(model|io|sim|app)/' "$dir"/*.hpp "$dir"/*.cpp 2>/dev/null; then status=1; fi
done
if grep -nE '#include "(mps/(mps_solver|pressure_solver|operators|lattice)|sph/sph_solver|sim/|app/)' model/*.hpp model/*.cpp; then
  status=1
fi
# The sweep starts `ringflow run` processes: it reads scenes and summaries, it runs no solver.
if grep -nE '#include "(mps|sph|neighbor|kernels|sim|app)/' sweep/*.hpp sweep/*.cpp; then status=1; fi
[ $status -eq 0 ] && echo "layers: the core includes no model, io, sim or app header; the model includes no solver"
exit $status
