#!/usr/bin/env bash
# install-deps.sh: install piezoshell's Debian 12 dependencies.
#
#   scripts/install-deps.sh            install the core and distributed sets
#                                      (needs root)
#   scripts/install-deps.sh --all      every set of docs/DESIGN: core, deploy,
#                                      tests and tools, benchmark peers (CI)
#   scripts/install-deps.sh --check    exit 0 if the core set is installed,
#                                      else print what is missing, exit 1
#   scripts/install-deps.sh --print    print the apt-get line for the core set
set -euo pipefail

core=(cmake ninja-build make gcc g++ pkg-config libsuitesparse-dev
      liblapacke-dev libopenblas-dev libeigen3-dev libspectra-dev
      libcmocka-dev libyaml-dev libxxhash-dev gmsh gnuplot-nox
      libmumps-seq-dev python3)
deploy=(gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm)
# python3-vtk9, python3-numpy: VTK's own reader of the MPI path's binary
# pieces, for /usr/bin/python3 (test mpi.vtk)
tools=(valgrind clang libclang-rt-14-dev calculix-ccx python3-vtk9 python3-numpy)
# distributed (piezoshell-mpi, docs/mpi.md): PETSc and SLEPc bring Open MPI
# and the MPI build of MUMPS; installed when root runs the default install
# and with --all (CI), never required by --check (the component is optional)
distributed=(petsc-dev slepc-dev)
python_pkgs=(numpy scipy control xxhash)

mode=${1:-install}
missing() {
  local p out=()
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || out+=("$p")
  done
  echo "${out[@]:-}"
}

case "$mode" in
  --check)
    m=$(missing "${core[@]}")
    if [ -n "$m" ]; then echo "missing Debian packages: $m"; exit 1; fi
    exit 0 ;;
  --print)
    echo "sudo apt-get update && sudo apt-get install -y ${core[*]}"
    exit 0 ;;
  install|--all) ;;
  *) echo "usage: $0 [--all|--check|--print]" >&2; exit 2 ;;
esac

if [ "$(id -u)" != 0 ]; then
  echo "install-deps.sh: not root; run: sudo $0 $mode" >&2
  exit 1
fi
pkgs=("${core[@]}" "${distributed[@]}")
if [ "$mode" = --all ]; then pkgs+=("${deploy[@]}" "${tools[@]}"); fi
m=$(missing "${pkgs[@]}")
if [ -n "$m" ]; then
  echo "install-deps.sh: installing $m"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  # shellcheck disable=SC2086
  apt-get install -y -qq --no-install-recommends $m >/dev/null
fi
if [ "$mode" = --all ]; then
  py=$(command -v python3 || true)
  if [ -n "$py" ] && ! "$py" -c 'import numpy, scipy, control, xxhash' 2>/dev/null; then
    echo "install-deps.sh: installing Python packages ${python_pkgs[*]} (benchmarks and oracle scripts)"
    "$py" -m pip install -q "${python_pkgs[@]}" || echo "install-deps.sh: pip install failed; benchmark peers unavailable" >&2
  fi
fi
