#!/usr/bin/env bash
# Regenerates the pump meshes of meshes/ with `ringflow pump-geometry` (parameters: meshes/README.md).
# Usage: scripts/make_pump_meshes.sh [RINGFLOW_BINARY]   (default: build/ringflow)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-build/ringflow}
"$bin" pump-geometry --out meshes                                   # the default pump (docs/pump.md)
"$bin" pump-geometry --blades 8 --out meshes/variants/blades8
"$bin" pump-geometry --blades 16 --out meshes/variants/blades16
"$bin" pump-geometry --blade-angle 30 --out meshes/variants/curved30
"$bin" pump-geometry --eccentricity 0.004 --out meshes/variants/eccentricity4mm
# The default before the pump work (impeller radius 50 mm, 3 mm blades, axis at 8 mm: a 2 mm tip
# gap), kept for the guard tests and cases/pump_static_2d.toml.
"$bin" pump-geometry --impeller-radius 0.05 --eccentricity 0.008 --blade-thickness 0.003 --out meshes/variants/r50_gap2mm
