#!/usr/bin/env bash
# deploy.sh: cross-compile the generated controller of a case for Cortex-M
# and run its test vectors under qemu (issue 6, item 7).
#
#   scripts/deploy.sh PIEZOSHELL CASE.yaml [OUT]
#
# Runs the pipeline up to design into OUT/model (stages that are up to date
# are skipped), then for each variant -- fixed 32/32, fixed 16/32, float --
# copies the model folders into OUT/<variant>/, emits the controller there
# with codegen, and runs the folder's test vectors on the Cortex-M4F
# (mps2-an386) and, for fixed point, the Cortex-M3 (mps2-an385).  The
# harness (runtime/targets/cortexm/) fails unless the target's outputs match
# the host's vectors (bit for bit in fixed point, 1e-5 of RMS in float).
set -euo pipefail
PZ=${1:?usage: deploy.sh PIEZOSHELL CASE.yaml [OUT]}
CASE=${2:?usage: deploy.sh PIEZOSHELL CASE.yaml [OUT]}
OUT=${3:-out/deploy}
case $PZ in /*) ;; *) PZ=$(pwd)/$PZ ;; esac
HERE=$(cd "$(dirname "$0")/.." && pwd)
for tool in arm-none-eabi-gcc qemu-system-arm; do
  command -v $tool >/dev/null || { echo "deploy: $tool not found (scripts/install-deps.sh --all)" >&2; exit 2; }
done
for s in fe reduce design; do "$PZ" -q "$s" "$CASE" -o "$OUT/model"; done
status=0
run() {  # variant target set...
  local v=$1 t=$2; shift 2
  local d="$OUT/$v"
  mkdir -p "$d"
  for s in fe reduce design; do rm -rf "${d:?}/$s"; cp -r "$OUT/model/$s" "$d/$s"; done
  "$PZ" -q codegen "$CASE" -o "$d" "$@"
  local prefix
  prefix=$(sed -n 's/^  prefix: *"\{0,1\}\([A-Za-z0-9_]*\)"\{0,1\}$/\1/p' "$d/codegen/manifest.yaml" | head -n 1)
  echo "deploy: $v on $t"
  if ! make -s -f "$HERE/runtime/targets/cortexm/Makefile" CTRL="$d/codegen/$prefix" TARGET="$t" \
       BUILD="$d/build-$t" run; then status=1; fi
}
run fixed32 m4f --set codegen.numeric=fixed --set codegen.coef_bits=32 --set codegen.state_bits=32
run fixed32 m3  --set codegen.numeric=fixed --set codegen.coef_bits=32 --set codegen.state_bits=32
run fixed16 m4f --set codegen.numeric=fixed --set codegen.coef_bits=16 --set codegen.state_bits=32
run fixed16 m3  --set codegen.numeric=fixed --set codegen.coef_bits=16 --set codegen.state_bits=32
run float   m4f --set codegen.numeric=float
exit $status
