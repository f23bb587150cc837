#!/usr/bin/env bash
# Installs the Debian 12 packages granbath needs, only those that are missing.
# Idempotent: a second run installs nothing and returns quickly.
set -euo pipefail
packages=(
  build-essential cmake ninja-build pkg-config clang-format
  libdeal.ii-dev libsuitesparse-dev
  libeigen3-dev libgtest-dev libbenchmark-dev
  librandom123-dev libfftw3-dev nlohmann-json3-dev libgsl-dev libboost-dev
  openmpi-bin
  # an optimised BLAS for UMFPACK (the reference BLAS libdeal.ii-dev pulls in
  # makes the stage factorisations 1.7x slower; docs/benchmarks.md, "Stage
  # solves"); serial, since ctest runs two tests at once on two cores
  libopenblas0-serial
  python3-matplotlib python3-numpy
  # the Python package (docs/python.md) and its tests
  pybind11-dev python3-dev python3-pytest
)
missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
