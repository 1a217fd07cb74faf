#!/bin/sh
# spillover_sweep.sh: the truth-loop spectral radius of the design stage's
# controller (design.truth_check, docs/design.md "Spillover") for the
# design options against spillover, on one case:
#   modes in the design model (reduce.modes), the estimator bandwidth
#   (design.Rv, design.Qw), and the sensor (A2R with S2L or S1R).
# usage: bench/design/spillover_sweep.sh PIEZOSHELL CASE.yaml WORKDIR
#   WORKDIR/m<r>/ gets fe (once, copied) and reduce with reduce.modes = r.
# Prints one line per design: modes sensor Rv Qw radius worst_pole_Hz.
set -eu
B=$1; CASE=$2; W=$3
MODES=${MODES:-"3 4 5 6 8"}
RVS=${RVS:-"1.0e-6 1.0e-4 1.0e-3 1.0e-2 1.0e-1"}
QWS=${QWS:-"1.0"}
SENSORS=${SENSORS:-"S2L S1R"}
mkdir -p "$W/base"
[ -d "$W/base/fe" ] || "$B" fe "$CASE" -o "$W/base" -q >/dev/null
for m in $MODES; do
    mkdir -p "$W/m$m"
    [ -d "$W/m$m/fe" ] || cp -r "$W/base/fe" "$W/m$m/"
    "$B" reduce "$CASE" -o "$W/m$m" --set reduce.modes=$m -q >/dev/null
    for s in $SENSORS; do for rv in $RVS; do for qw in $QWS; do
        if "$B" design "$CASE" -o "$W/m$m" --set design.sensors="[$s]" \
            --set design.Rv=$rv --set design.Qw=$qw \
            --set design.truth_check=warn --set design.plots=false \
            -q >/dev/null 2>&1; then
            r=$(sed -n '/^  truth:/,/^  [a-z]*:$/p' "$W/m$m/design/manifest.yaml")
            rho=$(echo "$r" | sed -n 's/.*spectral_radius: //p')
            fw=$(echo "$r" | sed -n 's/.*worst_pole_freq_hz: //p')
            printf '%s %s %s %s %.6f %.1f\n' $m $s $rv $qw $rho $fw
        else
            printf '%s %s %s %s design-failed\n' $m $s $rv $qw
        fi
    done; done; done
done
