#!/usr/bin/env bash
# fuzz.sh: build the libFuzzer targets in build-fuzz/ (clang, ASan+UBSan,
# coverage-instrumented core and fe) and run each for FUZZ_SECONDS seconds.
#
#   scripts/fuzz.sh                    every target, FUZZ_SECONDS (60) each
#   FUZZ_SECONDS=20 scripts/fuzz.sh    the short bounded CI run
#   FUZZ_TARGETS="yaml case" scripts/fuzz.sh   some targets only
#   FUZZ_MINIMIZE=1 scripts/fuzz.sh    also re-minimize each kept corpus
#   FUZZ_FLAGS="-timeout=30" ...       more libFuzzer flags (they win)
#   FUZZ_CORPUS=/tmp/c ...             another corpus root than fuzz/corpus
#                                      (a run in a build that tolerates an
#                                      open sanitizer-only bug must not
#                                      merge into the kept corpus)
#   FZ_KNOWN="words|..." ...           tolerate these breaches (default: the
#                                      open bugs of fuzz/regressions/known.txt)
#   make fuzz FUZZ_SECONDS=600
#
# Each run starts from the kept corpus fuzz/corpus/<target>/ (plus its
# dictionary fuzz/dict/<target>.dict), with -rss_limit_mb=2048
# -malloc_limit_mb=1024 -timeout=10, and new inputs go to a scratch
# folder; afterwards the ones that add coverage are merged into
# fuzz/corpus/<target>/ (-merge=1), so that runs add up: commit the
# corpus.  Every run is appended to fuzz/ledger.tsv (date, target,
# seconds, executions, result, commit) and the totals per target are
# printed at the end (issue 9 asks for 30 minutes and 1e6 executions per
# target in total).
#
# A crash, leak, timeout, out-of-memory or broken contract (the harness
# aborts; see fuzz/fz_common.h) leaves its input in
# build-fuzz/artifacts/<target>/ and makes the script exit 1 after the
# other targets ran.  Reproduce with the normal build:
#   build/bin/pz_fuzz_replay <target> build-fuzz/artifacts/<target>/crash-*
# and once fixed, move the file to fuzz/regressions/<target>/, where the
# test fuzz.replay runs it for ever.
#
# Needs clang with libFuzzer (Debian: clang, libclang-rt-14-dev).  A
# missing clang is an error (exit 1), never a silent pass.
set -euo pipefail
# The whole script is one function, read before it runs: editing this file
# while a run is going cannot change what that run does.
main() {
cd "$(dirname "$0")/.."
root=$(pwd)
secs=${FUZZ_SECONDS:-60}
bdir=${FUZZ_BUILD:-build-fuzz}
jobs=${JOBS:-2}
cc=${FUZZ_CC:-clang}
cxx=${FUZZ_CXX:-clang++}

if ! command -v "$cc" >/dev/null 2>&1; then
    echo "fuzz.sh: error: '$cc' not found: the fuzz targets need clang and" \
         "libFuzzer (apt-get install clang libclang-rt-14-dev)" >&2
    exit 1
fi
if ! command -v "$cxx" >/dev/null 2>&1; then cxx=c++; fi
case $secs in ''|*[!0-9]*) echo "fuzz.sh: error: FUZZ_SECONDS='$secs' is not a number of seconds" >&2; exit 1;; esac

if [ ! -f "$bdir/build.ninja" ]; then
    CC=$cc CXX=$cxx cmake -S . -B "$bdir" -G Ninja -DPIEZOSHELL_FUZZ=ON \
        -DPIEZOSHELL_WERROR=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
fi
cmake --build "$bdir" --target pz_fuzz_all -j "$jobs"

targets=${FUZZ_TARGETS:-}
if [ -z "$targets" ]; then
    for exe in "$bdir"/fuzz/fuzz_*; do
        [ -x "$exe" ] && targets="$targets ${exe##*/fuzz_}"
    done
fi
if [ -z "${targets// /}" ]; then
    echo "fuzz.sh: error: no fuzz target was built in $bdir/fuzz/" >&2
    exit 1
fi

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:symbolize=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
# the harnesses' scratch files (case, manifest: a few files per input) on
# a RAM disk when there is one, else in the build folder; one folder per
# run of this script, so that two runs at once (two worktrees) do not
# remove each other's scratch at their end
if [ -z "${FUZZ_TMP:-}" ]; then
    FUZZ_TMP=$root/$bdir/tmp
    if [ -d /dev/shm ] && [ -w /dev/shm ]; then FUZZ_TMP=/dev/shm/piezoshell-fuzz-$(id -u); fi
fi
FUZZ_TMP=$FUZZ_TMP/run.$$
export TMPDIR=$FUZZ_TMP
mkdir -p "$TMPDIR"
ledger=fuzz/ledger.tsv
[ -f "$ledger" ] || printf 'date\ttarget\tseconds\texecutions\tresult\tcommit\n' > "$ledger"
commit=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
failed=""

printf '%-10s %8s %12s %10s %8s  %s\n' target seconds executions exec/s corpus result
for t in $targets; do
    exe=$bdir/fuzz/fuzz_$t
    if [ ! -x "$exe" ]; then
        echo "fuzz.sh: error: no target $t ($exe)" >&2
        failed="$failed $t"
        continue
    fi
    corpus=${FUZZ_CORPUS:-fuzz/corpus}/$t
    new=$bdir/new/$t
    art=$bdir/artifacts/$t
    log=$bdir/logs/$t.log
    mkdir -p "$corpus" "$new" "$art" "$bdir/logs"
    dict=()
    [ -f "fuzz/dict/$t.dict" ] && dict=(-dict="fuzz/dict/$t.dict")
    # shellcheck disable=SC2206
    extra=(${FUZZ_FLAGS:-})
    # open bugs (fuzz/regressions/known.txt) are tolerated, so that the run
    # goes on to new ones; an allocation bug needs the harness's own check
    # rather than libFuzzer's malloc limit
    known=$(awk -F'|' -v t="$t/" 'index($0, t) == 1 { sub(/^[^|]*\| */, ""); printf "%s%s", sep, $0; sep="|" }' fuzz/regressions/known.txt 2>/dev/null || true)
    asan=$ASAN_OPTIONS
    alloc=()
    case $known in *"allocates what the file claims"*)
        # ASan, not libFuzzer, bounds one allocation (512 MB: NULL, then
        # the harness sees out-of-memory, a tolerated breach)
        alloc=(-malloc_limit_mb=65536)
        asan=$asan:allocator_may_return_null=1:max_allocation_size_mb=512;; esac
    start=$(date +%s)
    result=ok
    if ! FZ_KNOWN=${FZ_KNOWN:-$known} ASAN_OPTIONS=$asan "$exe" \
            -max_total_time="$secs" -rss_limit_mb=2048 \
            -malloc_limit_mb=1024 -timeout=10 -print_final_stats=1 \
            -artifact_prefix="$art/" "${dict[@]}" "${alloc[@]}" "${extra[@]}" \
            "$new" "$corpus" > "$log" 2>&1; then
        result=CRASH
        failed="$failed $t"
    fi
    took=$(( $(date +%s) - start ))
    execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
    execs=${execs:-0}
    # keep the new inputs that add coverage
    if [ -n "$(ls -A "$new")" ]; then
        FZ_KNOWN=${FZ_KNOWN:-$known} ASAN_OPTIONS=$asan "$exe" -merge=1 \
            -rss_limit_mb=2048 -malloc_limit_mb=1024 -timeout=10 \
            "${alloc[@]}" "$corpus" "$new" >> "$log" 2>&1 || true
        rm -rf "$new"
    fi
    if [ "${FUZZ_MINIMIZE:-0}" = 1 ]; then
        min=$bdir/min/$t
        rm -rf "$min" && mkdir -p "$min"
        if FZ_KNOWN=${FZ_KNOWN:-$known} ASAN_OPTIONS=$asan "$exe" -merge=1 \
                -rss_limit_mb=2048 -malloc_limit_mb=1024 -timeout=10 \
                "${alloc[@]}" "$min" "$corpus" >> "$log" 2>&1; then
            rm -rf "$corpus" && mv "$min" "$corpus"
        fi
    fi
    printf '%s\t%s\t%s\t%s\t%s\t%s\n' "$(date -u +%FT%TZ)" "$t" "$took" \
        "$execs" "$result" "$commit" >> "$ledger"
    printf '%-10s %8s %12s %10s %8s  %s\n' "$t" "$took" "$execs" \
        "$(( execs / (took > 0 ? took : 1) ))" "$(ls "$corpus" | wc -l)" "$result"
    if [ $result != ok ]; then
        grep -m3 -E 'ERROR: |runtime error|contract broken|SUMMARY' "$log" | sed 's/^/    /' || true
        ls "$art" | sed "s|^|    reproducer: $art/|"
        echo "    log: $log"
    fi
done

echo "totals over every run in $ledger:"
awk -F'\t' 'NR > 1 { s[$2] += $3; e[$2] += $4; n[$2]++; if ($5 != "ok") c[$2]++ }
    END { for (t in s) printf "  %-10s %6d runs %8d s %12d executions %3d failed\n", t, n[t], s[t], e[t], c[t] }' "$ledger" | sort
echo "corpus: $(du -sb fuzz/corpus | cut -f1) bytes"
rm -rf "$TMPDIR" 2>/dev/null || true    # this run's scratch (and killed inputs')
if [ -n "$failed" ]; then
    echo "fuzz.sh: FAILED:$failed (inputs in $bdir/artifacts/)" >&2
    exit 1
fi
}
main "$@"
exit
