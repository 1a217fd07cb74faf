#!/bin/sh
# paper.sh: the paper's experiments (issue 7, item 4) in one command.
#
#   runtime/paper/paper.sh PIEZOSHELL [CASE.yaml] [OUT]
#
# Four runs of design -> codegen -> sim, each in OUT/<experiment>/, from
# one shared model (fe + reduce of CASE, or, without a CASE, the synthetic
# stand-in tests/data/synthetic/reduce with runtime/paper/synthetic.yaml):
#   e1  f1 sine,     f1 design,    A2R-S2L     (paper Fig. 5)
#   e2  three sines, f1 design,    A2R-S2L     (Fig. 6)
#   e3  three sines, f1-f3 design, A2R-S2L     (Fig. 7, and Fig. 9)
#   e4  three sines, f1-f3 design, A2R-S1R     (Fig. 8)
# and, for the comparison of the two realizations of the internal model,
#   e3c the f1-f3 design of e3 in the companion form (2.4) exactly as the
#       paper wrote it (design stage only: codegen refuses the companion
#       form, docs/codegen.md)
# and OUT/report.md: our metrics (fixed in issue 7: RMS over the 2 s
# before switch-on vs [1, 3) s after it) beside the paper's numbers, with
# the plots.  The metric is not tuned to fit; where the ordering differs
# the report says so.  An experiment whose stage fails is reported as not
# run, with the stage's error; exit status 1 then (0 when all ran).
set -eu
PZ=${1:?usage: paper.sh PIEZOSHELL [CASE.yaml] [OUT]}
CASE=${2:-}
OUT=${3:-out/paper}
case $PZ in /*) ;; *) PZ=$(pwd)/$PZ ;; esac
HERE=$(cd "$(dirname "$0")" && pwd)
SRC=$(cd "$HERE/../.." && pwd)
# The paper's f1..f3 (Sec. 3).  PAPER_F1..PAPER_F3 replace them for a study
# of a model whose own frequencies differ (meshes/funnel/README.md: the
# stinger rows "own tones"); the report then says so.
F1=${PAPER_F1:-9.573}; F2=${PAPER_F2:-23.333}; F3=${PAPER_F3:-31.439}
TONES_NOTE=""
if [ "$F1 $F2 $F3" != "9.573 23.333 31.439" ]; then
    TONES_NOTE="NOT the paper's tones: PAPER_F1..F3 = $F1, $F2, $F3 Hz (design and excitation)."
fi
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)

if [ -n "$CASE" ]; then
    MODEL="case $CASE"
    "$PZ" fe "$CASE" -o "$OUT/base"
    "$PZ" reduce "$CASE" -o "$OUT/base"
else
    CASE="$HERE/synthetic.yaml"
    MODEL="synthetic stand-in (tests/data/synthetic: 3 modes, 20-mode truth)"
    rm -rf "$OUT/base"
    mkdir -p "$OUT/base"
    cp -r "$SRC/tests/data/synthetic/reduce" "$OUT/base/reduce"
fi

# f1..f3: the paper's eigenfrequencies (Sec. 3), which the calibrated funnel
# and the synthetic model both match (meshes/funnel/README.md); the
# disturbance and design tones of every experiment.
if [ -n "$TONES_NOTE" ]; then echo "paper: $TONES_NOTE"; else
    echo "paper: f1 = $F1 Hz, f2 = $F2 Hz, f3 = $F3 Hz (the paper's)"; fi

# the amplitude of each sine: the case's own (its first sim.excitation
# item), so that the experiments drive the structure as the case does
AMP=$(awk '/^sim:/ { s = 1; next } /^[^ #]/ { s = 0 }
    s && /amplitude:/ { v = $0; sub(/.*amplitude: */, "", v); sub(/[^0-9.eE+-].*/, "", v); print v; exit }' "$CASE")
AMP=${AMP:-1.0}
echo "paper: $AMP N per sine (the case's sim.excitation)"
SINE1="[{sine: $F1, amplitude: $AMP}]"
SINE3="[{sine: $F1, amplitude: $AMP}, {sine: $F2, amplitude: $AMP}, {sine: $F3, amplitude: $AMP}]"

run() {   # name frequencies sensor excitation
    d="$OUT/$1"
    rm -rf "$d"
    mkdir -p "$d"
    for s in fe reduce; do
        [ -d "$OUT/base/$s" ] && cp -r "$OUT/base/$s" "$d/$s"
    done
    for s in design codegen sim; do
        # truth_check warn: a pair whose loop spills over on the truth
        # model is reported with its (unstable) numbers, not left out
        if ! "$PZ" -q "$s" "$CASE" -o "$d" --set "design.frequencies=$2" \
                --set "design.sensors=[$3]" --set "sim.excitation=$4" \
                --set design.truth_check=warn \
                2> "$d/stderr.txt"; then
            echo "$s: $(grep -m1 'error' "$d/stderr.txt" | sed 's/^piezoshell: error: //')" \
                > "$d/FAILED"
            echo "paper: $1 failed at $s (see $d/stderr.txt)" >&2
            FAILED=1
            return 0
        fi
    done
}
FAILED=0

run_design() {   # name frequencies sensor internal_model: the design stage only
    d="$OUT/$1"
    rm -rf "$d"
    mkdir -p "$d"
    for s in fe reduce; do
        [ -d "$OUT/base/$s" ] && cp -r "$OUT/base/$s" "$d/$s"
    done
    if ! "$PZ" -q design "$CASE" -o "$d" --set "design.frequencies=$2" \
            --set "design.sensors=[$3]" --set "design.internal_model=$4" \
            --set design.truth_check=warn 2> "$d/stderr.txt"; then
        echo "design: $(grep -m1 'error' "$d/stderr.txt" | sed 's/^piezoshell: error: //')" \
            > "$d/FAILED"
        echo "paper: $1 failed at design (see $d/stderr.txt)" >&2
        FAILED=1
    fi
}

run e1 "[$F1]" S2L "$SINE1"
run e2 "[$F1]" S2L "$SINE3"
run e3 "[$F1, $F2, $F3]" S2L "$SINE3"
run e4 "[$F1, $F2, $F3]" S1R "$SINE3"
run_design e3c "[$F1, $F2, $F3]" S2L companion

# a value of a manifest by its dotted path (data.lq.residual), block style
mval() {   # file dotted.key
    awk -v want="$2" '
        /^[ ]*(#|$)/ { next }
        {
            match($0, /^ */); ind = RLENGTH / 2; line = substr($0, RLENGTH + 1)
            if (line ~ /^- /) next
            k = line; sub(/:.*/, "", k)
            v = line; if (index(v, ":")) sub(/^[^:]*: */, "", v); else v = ""
            path[ind] = k; p = path[0]
            for (i = 1; i <= ind; i++) p = p "." path[i]
            if (p == want) { gsub(/"/, "", v); print v; exit }
        }' "$1"
}
g3() { awk -v x="$1" 'BEGIN { if (x == "") print "-"; else if (x !~ /^[-+]?[.]?[0-9]/) print x; else printf "%.3g", x }'; }
f6() { awk -v x="$1" 'BEGIN { if (x == "") print "-"; else printf "%.6f", x }'; }

# value of a top-level key, or of key under a top-level section
val() {   # file key [section]
    awk -v k="$2" -v s="${3:-}" '
        /^[^ #]/ { sec = $1; sub(":", "", sec) }
        s == "" && $1 == k ":" { print $2; exit }
        s != "" && sec == s && $1 == k ":" { print $2; exit }' "$1"
}
pct() { awk -v x="$1" 'BEGIN { printf "%.1f %%", 100 * x }'; }

R="$OUT/report.md"
{
    echo "# The paper's experiments"
    echo
    echo "Model: $MODEL.  Made by \`runtime/paper/paper.sh\`; every number"
    echo "below is read from \`<experiment>/sim/metrics.yaml\`.  Metrics fixed in"
    echo "issue 7 before any result: RMS over the 2 s before switch-on against"
    echo "RMS over [1, 3) s after it (\`amplitude_ratio\` at the feedback sensor;"
    echo "\`measurement_ratio\` over all measurement points together)."
    if [ -n "$TONES_NOTE" ]; then echo; echo "**$TONES_NOTE**"; fi
    echo
    echo "| exp. | excitation | design tones | pair | feedback sensor ratio | measurement points ratio | P1 / P2 / P3 | control RMS / peak [V] | spectral radius | paper |"
    echo "|---|---|---|---|---|---|---|---|---|---|"
    for e in e1 e2 e3 e4; do
        m="$OUT/$e/sim/metrics.yaml"
        if [ -f "$OUT/$e/FAILED" ]; then
            echo "| $e | | | | not run: $(cat "$OUT/$e/FAILED" | tr '|' '/') | | | | | |"
            continue
        fi
        case $e in
            e1) ex="f1"; tones="f1"; pair="A2R-S2L"; paper="Fig. 5: visibly reduced" ;;
            e2) ex="f1+f2+f3"; tones="f1"; pair="A2R-S2L"; paper="Fig. 6: worse than Fig. 7" ;;
            e3) ex="f1+f2+f3"; tones="f1-f3"; pair="A2R-S2L"; paper="Fig. 7/9: about 7 %" ;;
            e4) ex="f1+f2+f3"; tones="f1-f3"; pair="A2R-S1R"; paper="Fig. 8: about 60 %" ;;
        esac
        p1=$(awk '/^measurements:/{m=1} m && /ratio:/{print $2}' "$m" | head -3 | \
             awk '{ printf "%s%.1f %%", (NR>1?" / ":""), 100*$1 }')
        echo "| $e | $ex | $tones | $pair | $(pct "$(val "$m" amplitude_ratio)") |" \
             "$(pct "$(val "$m" measurement_ratio)") | $p1 |" \
             "$(val "$m" rms control | awk '{printf "%.2f", $1}') / $(val "$m" peak control | awk '{printf "%.1f", $1}') |" \
             "$(val "$m" spectral_radius | awk '{printf "%.6f", $1}') | $paper |"
    done
    echo
    for e in e1 e2 e3 e4; do
        m="$OUT/$e/sim/metrics.yaml"
        [ -f "$m" ] || continue
        if [ "$(val "$m" closed_loop_stable)" = "false" ]; then
            echo "- $e: UNSTABLE on the truth model (closed-loop spectral radius"
            echo "  $(val "$m" spectral_radius); design.truth_check would refuse it, the"
            echo "  experiments run with truth_check warn): its ratios describe a slowly"
            echo "  growing loop within the window, not a working controller."
        fi
    done
    echo
    echo "## Comparisons"
    echo
    if [ -f "$OUT/e2/FAILED" ] || [ -f "$OUT/e3/FAILED" ] || [ -f "$OUT/e4/FAILED" ]; then
        echo "- Not made: an experiment did not run (the table says where it stopped)."
    else
    r2=$(val "$OUT/e2/sim/metrics.yaml" measurement_ratio)
    r3=$(val "$OUT/e3/sim/metrics.yaml" measurement_ratio)
    r4=$(val "$OUT/e4/sim/metrics.yaml" measurement_ratio)
    if awk -v a="$r3" -v b="$r2" 'BEGIN { exit !(a < b) }'; then
        echo "- Three sines: the f1-f3 design (e3, $(pct "$r3") at the measurement points)"
        echo "  beats the f1 design (e2, $(pct "$r2")), as in the paper."
    else
        echo "- Three sines: the f1-f3 design (e3, $(pct "$r3")) does NOT beat the f1"
        echo "  design (e2, $(pct "$r2")) at the measurement points: the paper's ordering"
        echo "  does not hold here (see the plots)."
    fi
    if awk -v a="$r3" -v b="$r4" 'BEGIN { exit !(a < b) }'; then
        echo "- Pairs: A2R-S2L (e3, $(pct "$r3")) beats A2R-S1R (e4, $(pct "$r4")) at the"
        echo "  measurement points, the paper's ordering (7 % against 60 %)."
    else
        echo "- Pairs: A2R-S2L (e3, $(pct "$r3")) does NOT beat A2R-S1R (e4, $(pct "$r4"))"
        echo "  at the measurement points: the paper's ordering does not hold here."
    fi
    for e in e3 e4; do
        m="$OUT/$e/sim/metrics.yaml"
        if [ "$(val "$m" closed_loop_stable)" = "false" ]; then
            echo "  $e's loop is unstable on the truth model (radius"
            echo "  $(val "$m" spectral_radius | awk '{printf "%.6f", $1}'), the worst pole at $(mval "$OUT/$e/design/manifest.yaml" data.truth.worst_pole_freq_hz | awk '{printf "%.1f", $1}') Hz): its ratio"
            echo "  is that of a slowly growing loop over the window, and design.truth_check"
            echo "  refuses the pair in a normal run; the pair table below shows its modal"
            echo "  drive and observation."
        fi
    done
    echo "- Why, from the model: the modal drive and observation table below"
    echo "  (\"Pairs\"): the pairs share A2R, so they differ only in how their"
    echo "  sensor sees each mode (the last column, S1R against S2L), and the"
    echo "  shaker column says which modes the excitation drives at all."
    fi
    echo "- The feedback-sensor ratios of e3 and e4 are at different sensors and are"
    echo "  not comparable with each other; the measurement points decide."
    echo "- An internal model removes its tones from its feedback sensor completely"
    echo "  in steady state: the [1, 3) s window measures how fast the vibration falls"
    echo "  (the slowest closed-loop mode), and the measurement points show what the"
    echo "  feedback sensor does not."
    if [ "$MODEL" != "${MODEL#synthetic}" ]; then
        echo "- Synthetic stand-in: S1R sits near a nodal line of mode 2 (4 V per unit"
        echo "  modal displacement against 110 V for S2L; |Bz Cz| of the pairs 4.4, 0.14,"
        echo "  2.1 against 6.0, 3.85, 3.9 for modes 1..3; tests/data/synthetic/README.md),"
        echo "  so A2R-S1R observes f2 about 28 times worse: the participation numbers"
        echo "  that explain the pair comparison.  The funnel's own layout may differ."
    fi
    echo
    echo "## Internal model: rotation blocks (e3) against the companion form (2.4) (e3c)"
    echo
    echo "The f1-f3 design, A2R-S2L, Q = I, R = 10, the case's Qw and Rv; e3 with"
    echo "the rotation-block internal model (the default), e3c with the companion"
    echo 'form exactly as the paper wrote it.  From `<experiment>/design/manifest.yaml`'
    echo '(`data.lq`, `data.closed_loop`, `data.truth`) and `sim/metrics.yaml`.'
    echo
    echo "| form | LQ residual | digits of L | cond(P) | condition estimate | design loop radius | plant + controller radius | truth-model radius (worst pole) | worst tone closed/open | measurement points ratio |"
    echo "|---|---|---|---|---|---|---|---|---|---|"
    for e in e3 e3c; do
        m="$OUT/$e/design/manifest.yaml"
        case $e in e3) form="rotation (e3)" ;; *) form="companion (2.4) (e3c)" ;; esac
        if [ -f "$OUT/$e/FAILED" ] || [ ! -f "$m" ]; then
            echo "| $form | not run: $(cat "$OUT/$e/FAILED" 2>/dev/null | tr '|' '/') | | | | | | | | |"
            continue
        fi
        if [ -f "$OUT/$e/sim/metrics.yaml" ]; then
            mr=$(pct "$(val "$OUT/$e/sim/metrics.yaml" measurement_ratio)")
        else
            mr="not simulated (codegen refuses the companion form)"
        fi
        echo "| $form | $(g3 "$(mval "$m" data.lq.residual)") |" \
             "$(awk -v x="$(mval "$m" data.lq.digits)" 'BEGIN { printf "%.1f", x }') |" \
             "$(g3 "$(mval "$m" data.lq.cond_P)") | $(g3 "$(mval "$m" data.lq.cond)") |" \
             "$(f6 "$(mval "$m" data.lq.spectral_radius)") |" \
             "$(f6 "$(mval "$m" data.closed_loop.spectral_radius)") |" \
             "$(f6 "$(mval "$m" data.truth.spectral_radius)") ($(awk -v x="$(mval "$m" data.truth.worst_pole_freq_hz)" 'BEGIN { printf "%.1f", x }') Hz) |" \
             "$(g3 "$(mval "$m" data.closed_loop.attenuation_max_ratio)") | $mr |"
    done
    echo
    for e in e3 e3c; do
        m="$OUT/$e/design/manifest.yaml"
        [ -f "$m" ] || continue
        if [ "$(mval "$m" data.truth.stable)" = "false" ]; then
            echo "- $e: the $(mval "$m" data.internal_model) design SPILLS OVER on the truth model:"
            echo "  closed-loop spectral radius $(mval "$m" data.truth.spectral_radius) >= 1"
            echo "  ($(mval "$m" data.truth.unstable_poles) unstable pole(s), the worst at"
            echo "  $(mval "$m" data.truth.worst_pole_freq_hz) Hz); design.truth_check would refuse it."
        fi
    done
    if [ -f "$OUT/e3/design/manifest.yaml" ] && [ -f "$OUT/e3c/design/manifest.yaml" ]; then
        m3="$OUT/e3/design/manifest.yaml"; m3c="$OUT/e3c/design/manifest.yaml"
        echo "- Conditioning: the Riccati equation's condition estimate is"
        echo "  $(g3 "$(mval "$m3" data.lq.cond)") with rotation blocks against $(g3 "$(mval "$m3c" data.lq.cond)") in companion"
        echo "  coordinates, and the gain has about $(awk -v x="$(mval "$m3" data.lq.digits)" 'BEGIN { printf "%.1f", x }') against"
        echo "  $(awk -v x="$(mval "$m3c" data.lq.digits)" 'BEGIN { printf "%.1f", x }') correct digits (cond(P), the eigenvalue ratio of P,"
        echo "  depends on the units of the modal states and says less)."
        echo "- The same weights Q = I mean different controllers in the two coordinate"
        echo "  systems: in companion coordinates the internal-model states are large"
        echo "  combinations of y's history, so Q = I weights them far more heavily"
        echo "  (a higher-gain controller, which is what spills over).  This is why"
        echo "  the rotation form is the default and the only one codegen accepts."
    fi
    if [ ! -f "$OUT/e2/FAILED" ] && [ ! -f "$OUT/e3/FAILED" ] && command -v python3 >/dev/null; then
        echo
        echo "## Per tone and point: why e3 does or does not beat e2 (runtime/paper/why.py)"
        echo
        echo '```'
        python3 "$HERE/why.py" "$OUT/e2" "$OUT/e3" || echo "(why.py failed)"
        echo '```'
    fi
    if [ -f "$OUT/base/reduce/truth/B.mtx" ] && command -v python3 >/dev/null; then
        echo
        echo "## Pairs: modal drive and observation (runtime/paper/pairs.py)"
        echo
        echo "Per truth-model mode near the design band: the shaker's modal force"
        echo "|phi' f| [N per unit modal coordinate], A2R's modal drive |phi' b|,"
        echo "each sensor's observation |c phi| [V per unit modal displacement] and"
        echo "the pair's modal loop gain |phi' b| |c phi| (reduce/truth/ E, B, C, the"
        echo "matrices sim and design use; participation.yaml's drive_abs and"
        echo "sense_abs).  A mode the shaker does not drive is not excited by the"
        echo "tones; a mode the pair barely drives or sees is rejected slowly or not"
        echo "at all."
        echo
        echo '```'
        python3 "$HERE/pairs.py" "$OUT/base/reduce" A2R S2L S1R || echo "(pairs.py failed)"
        echo '```'
    fi
    PART="$OUT/base/reduce/participation.yaml"
    if [ -f "$PART" ]; then
        echo
        echo "## Participation (reduce/participation.yaml)"
        echo
        echo "The table that explains the pair comparison (our patch layout is our"
        echo "own; where the paper's ordering does not hold, these numbers say why):"
        echo
        echo '```yaml'
        cat "$PART"
        echo '```'
    fi
    echo
    echo "## Plots"
    echo
    for e in e1 e2 e3 e4; do
        [ -f "$OUT/$e/FAILED" ] && continue
        echo "- $e: [sensor]($e/sim/sensor.png), [control]($e/sim/control.png),"
        echo "  [measurement points]($e/sim/measurements.png), [spectra]($e/sim/spectrum.png)"
    done
} > "$R"
echo "paper: $R"
exit "$FAILED"
