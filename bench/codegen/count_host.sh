#!/bin/sh
# count_host.sh: instructions per controller step on the host (callgrind).
#   bench/codegen/count_host.sh CTRL_DIR [NSTEP]
# Ir of <prefix>_output + <prefix>_update (inclusive) over NSTEP steps of
# step_main.c, divided by NSTEP.
set -e
CTRL=$(cd "$1" && pwd)
N=${2:-1000}
PFX=$(basename "$CTRL")
HERE=$(cd "$(dirname "$0")" && pwd)
B=${BUILD:-/tmp/pz-count-host-$PFX}
mkdir -p "$B"
cc -std=c99 -O2 -g -I"$CTRL" -DPFX="$PFX" -DPFX_H="\"$PFX.h\"" -DNSTEP=$N \
  -o "$B/step" "$HERE/step_main.c" "$CTRL/$PFX.c" "$CTRL/${PFX}_data.c"
valgrind --tool=callgrind --callgrind-out-file="$B/cg.out" "$B/step" \
  > /dev/null 2>&1
callgrind_annotate --inclusive=yes "$B/cg.out" 2>/dev/null \
  | awk -v p="$PFX" -v n="$N" '
      $0 ~ (p "_(output|update)") { gsub(",", "", $1); s += $1 }
      END { printf "%s host: %.0f instructions per step (output + update)\n",
            p, s / n }'
