#!/usr/bin/env bash
# bench/mpi/scaling.sh: piezoshell-mpi with 1 and 2 ranks beside the CHOLMOD
# backend (piezoshell fe + reduce) on the funnel refined by geometry.lc:
# wall time and peak resident memory per rank (GNU time, one per process).
#   bench/mpi/scaling.sh BUILD LC [LC ...]      e.g. build 0.03 0.015
# RECOMB=0: gmsh's simple quad recombination instead of the case's blossom
# (geometry.recombination; blossom grows too fast for 1e6-DOF meshes).
# RANKS="2": only these rank counts (default "1 2"); SEQ=0: without the
# CHOLMOD backend (the rank runs mesh on their own).
# Writes lines "lc backend ranks dofs wall_s maxrss_MB(per rank)" to stdout.
# Timings with more ranks than cores mean nothing (docs/mpi.md).
set -euo pipefail
build=${1:?usage: scaling.sh BUILD LC...}; shift
case_=meshes/funnel/funnel.yaml
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
T=/usr/bin/time
printf "%-7s %-14s %5s %8s %8s %s\n" lc backend ranks dofs wall_s maxrss_MB
for lc in "$@"; do
  set_="--set geometry.lc=$lc --set geometry.lc_patch=$(python3 -c "print(min($lc, 0.0125))")"
  if [ -n "${RECOMB:-}" ]; then set_="$set_ --set geometry.recombination=$RECOMB"; fi
  n=-
  if [ "${SEQ:-1}" != 0 ]; then
    o=$tmp/seq_$lc
    t0=$(date +%s.%N)
    $T -f "%M" -o $tmp/rss_fe $build/bin/piezoshell fe $case_ -o $o -q $set_
    $T -f "%M" -o $tmp/rss_rd $build/bin/piezoshell reduce $case_ -o $o -q $set_
    t1=$(date +%s.%N)
    n=$(sed -n 's/^  ndof: //p' $o/fe/manifest.yaml)
    printf "%-7s %-14s %5s %8s %8.1f %s\n" $lc "fe+reduce" 1 $n \
      "$(echo "$t1 - $t0" | bc)" \
      "$(( $(cat $tmp/rss_fe) / 1024 )),$(( $(cat $tmp/rss_rd) / 1024 ))"
  fi
  for np in ${RANKS:-1 2}; do
    o=$tmp/mpi${np}_$lc
    t0=$(date +%s.%N)
    mpirun --oversubscribe -np $np sh -c \
      "$T -f %M -o $tmp/rss_mpi_\$OMPI_COMM_WORLD_RANK $build/bin/piezoshell-mpi reduce $case_ -o $o -q $set_"
    t1=$(date +%s.%N)
    if [ "$n" = - ]; then
      n=$(sed -n 's/^    ndof: //p' $o/reduce/manifest.yaml)
    fi
    rss=$(for r in $(seq 0 $((np - 1))); do echo $(( $(cat $tmp/rss_mpi_$r) / 1024 )); done | paste -sd,)
    printf "%-7s %-14s %5s %8s %8.1f %s\n" $lc "piezoshell-mpi" $np $n \
      "$(echo "$t1 - $t0" | bc)" "$rss"
    rm -f $tmp/rss_mpi_*
  done
done
