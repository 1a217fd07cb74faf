#!/usr/bin/env bash
# bench.sh: every benchmark, each against its peer in the same run; numbers
# go to files (bench/<module>/results.md and bench/results/<date>.log).
# Timings on a shared machine are noisy: compare the ratios, not the times.
#
#   scripts/bench.sh [BUILD]          (default build)
#   BENCH_QUICK=1 scripts/bench.sh    smaller sizes (minutes, not an hour)
set -uo pipefail
BUILD=${1:-build}
cd "$(dirname "$0")/.."
mkdir -p bench/results
log=bench/results/$(date +%Y%m%d-%H%M%S).log
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1
quick=${BENCH_QUICK:-0}
fail=0
step() {  # name command...
  local name=$1; shift
  echo "== $name: $*" | tee -a "$log"
  if ! "$@" 2>&1 | tee -a "$log"; then echo "== $name FAILED" | tee -a "$log"; fail=1; fi
}
py=$(command -v python3 || true)
if [ -z "$py" ] || ! "$py" -c 'import numpy, scipy' 2>/dev/null; then
  echo "bench: python3 with numpy and scipy is needed for the peers (scripts/install-deps.sh --all)" >&2
  exit 2
fi
# fe: assembly rate (CPU and wall) and memory of structured cones and of
# the gmsh-meshed funnel up to >= 1e6 DOF; the tables replace the part of
# bench/fe/results.md between its bench_fe markers; CalculiX peer
if [ "$quick" = 1 ]; then fe_args="200000 --funnel . 100000"; else fe_args="1500000 --funnel . 1000000"; fi
fe_tab=bench/results/fe-$(date +%Y%m%d-%H%M%S).md
# shellcheck disable=SC2086
step fe sh -c "\"$BUILD/bin/bench_fe\" $fe_args > $fe_tab"
cat "$fe_tab" >>"$log"
if grep -q '^|' "$fe_tab" && grep -q '<!-- bench_fe: begin' bench/fe/results.md; then
  awk -v tab="$fe_tab" -v when="$(date -u '+%Y-%m-%d %H:%M UTC'), load average $(cut -d' ' -f1-3 /proc/loadavg), \`scripts/bench.sh\` with \`bench_fe $fe_args\`" '
    /<!-- bench_fe: begin/ { print; print ""; print "Measured " when ":"; print "";
                             while ((getline l < tab) > 0) print l; print ""; skip = 1; next }
    /<!-- bench_fe: end/   { skip = 0 }
    !skip' bench/fe/results.md >bench/fe/results.md.new && mv bench/fe/results.md.new bench/fe/results.md
fi
if command -v ccx >/dev/null; then PIEZOSHELL=$BUILD/bin/piezoshell step fe-calculix bench/fe/ccx_funnel.sh; fi
# reduce: our block Lanczos vs single-vector Spectra and scipy eigsh on the
# same K, M (bench/reduce/results.md: the shell panels of shellmodel.py)
if [ "$quick" = 1 ]; then step reduce "$py" bench/reduce/bench.py --build "$BUILD" --dof 20000 --k 20
else step reduce "$py" bench/reduce/bench.py --build "$BUILD" --dof 100000 --k 20 50; fi
# ... and on the funnel refined by fe (issue 4 names it), table in
# bench/reduce/funnel.md: about 1e5 DOF at lc 0.010 with scipy, then 4.1e5
# at lc 0.0047 without it (scipy's SuperLU needs 2.2 GB at 1e5 DOF on the
# funnel and grows faster than n: it does not fit this 24 GB machine at
# 4e5); quick: 2.6e4 DOF at lc 0.02 only
if [ "$quick" = 1 ]; then funnel_lcs="0.02"; else funnel_lcs="0.010 0.0047"; fi
append=""
for lc in $funnel_lcs; do
  fdir=$(mktemp -d)
  noscipy=""; [ "$lc" = 0.0047 ] && noscipy="--no-scipy --repeat 2"
  if step reduce-funnel-fe-$lc "$BUILD/bin/piezoshell" -q fe meshes/funnel/funnel.yaml --set geometry.lc=$lc -o "$fdir"; then
    # shellcheck disable=SC2086
    step reduce-funnel-$lc "$py" bench/reduce/bench.py --build "$BUILD" --K "$fdir/fe/K.mtx" --M "$fdir/fe/M.mtx" --name "funnel, lc $lc" --k 20 50 --out bench/reduce/funnel.md $append $noscipy
    append="--out-append"
    # and with both cores to BLAS (the default of an OpenBLAS program: what
    # `piezoshell reduce` gets outside the tests), at the largest size only
    if [ "$lc" = 0.0047 ]; then
      # shellcheck disable=SC2086
      OMP_NUM_THREADS=2 OPENBLAS_NUM_THREADS=2 step reduce-funnel-$lc-2threads "$py" bench/reduce/bench.py --build "$BUILD" --K "$fdir/fe/K.mtx" --M "$fdir/fe/M.mtx" --name "funnel, lc $lc, 2 threads" --k 20 50 --out bench/reduce/funnel.md $append $noscipy
    fi
  fi
  rm -rf "$fdir"
done
# mpi: piezoshell-mpi with 1 and 2 ranks beside piezoshell fe + reduce on
# the refined funnel (bench/mpi/results.md has the analysis; built only
# with PETSc and SLEPc)
if [ -x "$BUILD/bin/piezoshell-mpi" ]; then
  if [ "$quick" = 1 ]; then mpi_lcs="0.03"; else mpi_lcs="0.03 0.015 0.0075"; fi
  # shellcheck disable=SC2086
  step mpi bench/mpi/scaling.sh "$BUILD" $mpi_lcs
fi
# design: DARE vs scipy solve_discrete_are
step design "$py" bench/design/run.py "$BUILD"
# codegen: instructions per step of the funnel's order-8 and order-12
# controllers on Cortex-M4F/M3 under qemu, host callgrind, against the
# hand-counted floor; flash/RAM (bench/codegen/results.md)
step codegen bench/codegen/run.sh "$BUILD"
# sim: a simulated minute of the order-12 controller with the 20-mode plant
step sim "$BUILD/bin/bench_sim" .
echo "bench: log in $log" | tee -a "$log"
exit $fail
