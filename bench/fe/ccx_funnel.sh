#!/bin/sh
# ccx_funnel.sh: CalculiX peer run on the bare funnel shell (no patches):
# the same gmsh mesh (funnel.geo at element size LC), S4/S3 shells (ccx
# expands them into one layer of C3D8I/C3D6 bricks), 4 mm GFRP, the four
# bolt nodes fixed (1-6), the first six frequencies; then piezoshell fe +
# reduce on the same bare case (bench/fe/funnel_bare.yaml) for comparison.  Usage: ccx_funnel.sh [LC] [OUTDIR]
# Needs gmsh, ccx (Debian calculix-ccx) and build/bin/piezoshell (or
# PIEZOSHELL=path).  Prints a markdown table row per tool.
set -eu
LC=${1:-0.03}
OUT=${2:-/tmp/ccx_funnel}
SRC=$(cd "$(dirname "$0")/../.." && pwd)
PZ=${PIEZOSHELL:-$SRC/build/bin/piezoshell}
mkdir -p "$OUT"
gmsh -2 "$SRC/meshes/funnel/funnel.geo" -format inp -o "$OUT/mesh.inp" -nt 1 \
     -setnumber lc "$LC" -string "Mesh.SaveGroupsOfNodes=1;" >"$OUT/gmsh.log" 2>&1
sed -e 's/type=CPS3/type=S3/' -e 's/type=CPS4/type=S4/' "$OUT/mesh.inp" >"$OUT/funnel.inp"
cat >>"$OUT/funnel.inp" <<'INP'
*MATERIAL, NAME=GFRP
*ELASTIC
20.0E9, 0.3
*DENSITY
1900.
*SHELL SECTION, ELSET=shell, MATERIAL=GFRP
0.004
*BOUNDARY
mounts, 1, 6
*STEP
*FREQUENCY
6
*END STEP
INP
t0=$(date +%s.%N)
(cd "$OUT" && ccx funnel >ccx.log 2>&1)
t1=$(date +%s.%N)
nodes=$(awk '/^\*NODE/{f=1;next} /^\*/{f=0} f' "$OUT/mesh.inp" | wc -l)
freqs=$(awk '/E I G E N V A L U E   O U T P U T/{f=1;next} f && NF==5 && $1 ~ /^[0-9]+$/ {printf "%.3f ", $4} f && /P A R T I C/{exit}' "$OUT/funnel.dat")
echo "| CalculiX ccx (S4/S3 -> C3D8I/C3D6 bricks) | $nodes nodes | $freqs | $(echo "$t1 - $t0" | bc) s |"
# piezoshell on the same bare case
sed -e "s|^mesh: .*|mesh: $SRC/meshes/funnel/funnel.geo|" \
    -e "s|^  lc: .*|  lc: $LC|" "$SRC/bench/fe/funnel_bare.yaml" >"$OUT/bare.yaml"
t0=$(date +%s.%N)
"$PZ" fe "$OUT/bare.yaml" -o "$OUT/pz" -q
t1=$(date +%s.%N)
"$PZ" reduce "$OUT/bare.yaml" -o "$OUT/pz" -q
t2=$(date +%s.%N)
pf=$(awk 'NR>3 {printf "%.3f ", $1}' "$OUT/pz/reduce/freq_hz.mtx")
echo "| piezoshell fe + reduce (MITC4/MITC3) | $nodes nodes | $pf | fe $(echo "$t1 - $t0" | bc) s, reduce $(echo "$t2 - $t1" | bc) s |"
