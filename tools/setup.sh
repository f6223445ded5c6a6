#!/usr/bin/env bash
# Install what is missing (Debian 12 packages only) and build cpm-petsc into build/.
# Idempotent: quick when everything is already there.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
packages=(build-essential cmake pkg-config git petsc-dev libhypre-dev libopenmpi-dev openmpi-bin libhdf5-openmpi-dev
          libeigen3-dev libyaml-cpp-dev libgtest-dev python3-petsc4py python3-mpi4py python3-h5py-mpi python3-numpy
          python3-matplotlib python3-yaml python3-pytest python3-scipy python3-meshio python3-venv slurm-wlm munge clang libclang-rt-14-dev)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
cmake -S "$here" -B "$here/build" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$here/build" -j"$(nproc)" 2>&1 | grep -E "error|warning: unused|Built target cpm_petsc" || true
test -x "$here/build/cpm_petsc" || { echo "setup: build failed" >&2; exit 1; }
