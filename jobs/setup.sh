#!/usr/bin/env bash
# Idempotent, non-interactive set-up for a fresh Debian 12 machine: installs the Debian packages
# softdeca needs (only those missing), then configures and builds (Release) into build/.
#
#   jobs/setup.sh            install + build
#   SOFTDECA_SKIP_BUILD=1    install only
#   SOFTDECA_BUILD_DIR=dir   build elsewhere (default: build)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${SOFTDECA_BUILD_DIR:-$root/build}"

packages=(
  build-essential cmake pkg-config
  petsc-dev libopenmpi-dev openmpi-bin libhdf5-openmpi-dev hdf5-tools
  libmetis-dev libeigen3-dev libcgal-dev
  libcli11-dev libtomlplusplus-dev nlohmann-json3-dev libtinygltf-dev
  libgtest-dev libbenchmark-dev
  # zlib and liblzma: compressed VTU meshes (ParaView, VTK and meshio write them by default).
  zlib1g-dev liblzma-dev
  # A local Slurm for the `slurm` ctest (jobs/slurm-local.sh starts/stops the daemons by PID).
  slurmctld slurmd slurm-client munge
  # OpenBLAS as the system BLAS: MUMPS/PETSc dense kernels run 4-7x faster than with netlib BLAS.
  # This changes the BLAS of every program on the machine (Debian alternatives).
  libopenblas0-pthread
  # Training (src/train: libtorch, CPU) and the eval chart (jobs/plot_eval.py).
  libtorch-dev python3-matplotlib
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "[setup] installing: ${missing[*]}"
  sudo_cmd=""
  [ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "[setup] all Debian packages present"
fi

if [ "${SOFTDECA_SKIP_BUILD:-0}" = 1 ]; then exit 0; fi
# the cores, not OMP_NUM_THREADS (GNU nproc reports it; jobs/env.sh sets 1)
jobs=$(env -u OMP_NUM_THREADS -u OMP_THREAD_LIMIT nproc)
cmake -S "$root" -B "$build_dir" -DCMAKE_BUILD_TYPE=Release >"$build_dir.cmake.log" 2>&1 \
  || { cat "$build_dir.cmake.log"; exit 1; }
echo "[setup] building in $build_dir with $jobs jobs"
cmake --build "$build_dir" -j "$jobs"
