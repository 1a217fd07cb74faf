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
# fe: assembly rate and memory up to 1e6 DOF (bench/fe/results.md); CalculiX peer
if [ "$quick" = 1 ]; then step fe "$BUILD/bin/bench_fe" 200000; else step fe "$BUILD/bin/bench_fe" 1500000; fi
if command -v ccx >/dev/null; then PIEZOSHELL=$BUILD/bin/piezoshell step fe-calculix bench/fe/ccx_funnel.sh; fi
# reduce: our Lanczos vs scipy eigsh on the same K, M
if [ "$quick" = 1 ]; then step reduce "$py" bench/reduce/bench.py --build "$BUILD" --dof 20000 --k 20
else step reduce "$py" bench/reduce/bench.py --build "$BUILD" --dof 100000 --k 20 50; fi
# design: DARE vs scipy solve_discrete_are
step design "$py" bench/design/run.py "$BUILD"
# codegen: instructions per step on Cortex-M4F/M3 under qemu, host callgrind
if [ -d out/funnel/codegen ]; then
  ctrl=$(ls -d out/funnel/codegen/*/ | head -n 1)
  step codegen-m4f bench/codegen/count.sh "$ctrl" m4f
  step codegen-m3 bench/codegen/count.sh "$ctrl" m3
  command -v valgrind >/dev/null && step codegen-host bench/codegen/count_host.sh "$ctrl"
fi
# sim: a simulated minute of the order-12 controller with the 20-mode plant
step sim "$BUILD/bin/bench_sim" .
echo "bench: log in $log" | tee -a "$log"
exit $fail
