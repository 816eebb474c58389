#!/usr/bin/env bash
# Installs the Debian packages ringflow needs, only when some are missing.
# Usage: scripts/install-deps.sh [--fuzz] [--hypre] [--check]   (--check: list what is missing, install nothing)
set -euo pipefail

PACKAGES=(
  build-essential cmake pkg-config
  libeigen3-dev libhdf5-dev libtomlplusplus-dev
  libassimp-dev libfcl-dev libbullet-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libopenmpi-dev openmpi-bin
  python3-numpy python3-h5py python3-matplotlib
  time
)

# --fuzz: also what `make fuzz` needs (clang with libFuzzer and its sanitizer runtimes, LLVM's OpenMP).
if [[ "${1:-}" == "--fuzz" ]]; then
  PACKAGES+=(clang libclang-rt-dev libomp-dev)
  shift
fi
# --hypre: also what `make bench-amg` needs (hypre's BoomerAMG, built by Debian with MPI).
if [[ "${1:-}" == "--hypre" ]]; then
  PACKAGES+=(libhypre-dev)
  shift
fi

missing=()
for pkg in "${PACKAGES[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null || true)
  if [[ "$status" != "install ok installed" ]]; then
    missing+=("$pkg")
  fi
done

if [[ ${#missing[@]} -eq 0 ]]; then
  exit 0
fi

if [[ "${1:-}" == "--check" ]]; then
  printf 'missing: %s\n' "${missing[*]}"
  exit 1
fi

echo "install-deps: installing missing Debian packages: ${missing[*]}"
if [[ $(id -u) -eq 0 ]]; then
  SUDO=()
elif command -v sudo >/dev/null 2>&1; then
  SUDO=(sudo)
else
  echo "install-deps: not root and no sudo; please install: ${missing[*]}" >&2
  exit 1
fi
export DEBIAN_FRONTEND=noninteractive
"${SUDO[@]}" apt-get update -q
"${SUDO[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
