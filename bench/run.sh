#!/bin/sh
# bench/run.sh: the standard benchmark matrix (`make bench`), one case at a
# time (the cases are timed, so they must not compete for the cores).
# Families jittered (0.3 cell) and poisson, periodic and bounded, at each
# size; then the JSON wire-format cost at the largest size. Prints Markdown
# tables on stdout (progress on stderr) and keeps the raw TSV.
# Environment:
#   BENCH_SIZES     sizes (default "10000 100000 1000000")
#   BENCH_FAMILIES  default "jittered poisson"
#   BENCH_MODES     default "periodic bounded"
#   BENCH_ARGS      extra options for every clean, e.g. "--threads 2"
#   BENCH_JSON      0: skip the JSON benchmark
#   BENCH_JSON_N    size of the JSON case (default: the largest size)
#   BENCH_BIN       directory of the bench binaries (default $BUILD/bench,
#                   BUILD defaulting to build as in the Makefile)
#   BENCH_OUT       raw TSV output (default $BENCH_BIN/results.tsv; the JSON
#                   figures go to the same name with .json.tsv)
set -u

SIZES=${BENCH_SIZES:-"10000 100000 1000000"}
FAMILIES=${BENCH_FAMILIES:-"jittered poisson"}
MODES=${BENCH_MODES:-"periodic bounded"}
ARGS=${BENCH_ARGS:-}
BIN=${BENCH_BIN:-${BUILD:-build}/bench}
OUT=${BENCH_OUT:-$BIN/results.tsv}
JOUT=${OUT%.tsv}.json.tsv

for b in bench_clean bench_json; do
    if [ ! -x "$BIN/$b" ]; then
        echo "run.sh: $BIN/$b not built (make bench builds it)" >&2
        exit 2
    fi
done

largest=0
for n in $SIZES; do
    [ "$n" -gt "$largest" ] && largest=$n
done
JSON_N=${BENCH_JSON_N:-$largest}

# The conditions of the run, so a table can be traced to its commit.
rev=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
if [ -n "$(git status --porcelain -- core 2>/dev/null)" ]; then
    rev="$rev with uncommitted changes in core/"
fi
stale=$(find core api -newer "$BIN/bench_clean" -name '*.[ch]' 2>/dev/null \
        | head -n 3 | tr '\n' ' ')
if [ -n "$stale" ]; then
    echo "run.sh: warning: sources newer than $BIN/bench_clean: $stale" >&2
    rev="$rev (binaries older than the sources: $stale)"
fi
cpu=$(sed -n 's/^model name[^:]*: *//p' /proc/cpuinfo | head -n 1)
echo "Date: $(date -u '+%Y-%m-%d %H:%M UTC'); commit: $rev"
echo "Machine: $(nproc) cores, ${cpu:-unknown CPU}; load average at start:" \
     "$(cut -d ' ' -f 1-3 /proc/loadavg)"
echo "Options: defaults (max impact 0.2, target 0, default time limit," \
     "all threads)${ARGS:+ plus $ARGS}; points seed 7, jitter 0.3"
echo ""

failed=0
"$BIN/bench_clean" --header --tsv >"$OUT" || exit 2
for n in $SIZES; do
    for fam in $FAMILIES; do
        for mode in $MODES; do
            echo "run.sh: $fam $mode $n ..." >&2
            # shellcheck disable=SC2086  # ARGS is a list of options
            if ! "$BIN/bench_clean" "$fam" "$mode" "$n" $ARGS --tsv \
                    >>"$OUT"; then
                echo "run.sh: FAILED: $fam $mode $n" >&2
                failed=$((failed + 1))
            fi
        done
    done
done

if [ "${BENCH_JSON:-1}" != 0 ]; then
    echo "run.sh: json jittered periodic $JSON_N ..." >&2
    # shellcheck disable=SC2086
    if ! "$BIN/bench_json" jittered periodic "$JSON_N" $ARGS --header \
            --tsv >"$JOUT"; then
        echo "run.sh: FAILED: json $JSON_N" >&2
        failed=$((failed + 1))
    fi
fi

# Tables from the TSV, by column name so that the column order can change.
awk -F '\t' '
NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
function v(name) { return $(c[name]) }
{ rows[NR] = $0 }
END {
    print "Reference: TetGen plain Delaunay of the same N points (periodic" \
          " cases too: TetGen has no periodic mode)."
    print ""
    print "| family | periodic | n | tets | TetGen s | clean s | ratio |" \
          " min dih before | min dih after | <5 before/after |" \
          " <10 before/after | peeled (%) | max impact | RSS MB |" \
          " us/point |"
    print "|---|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|"
    for (r = 2; r <= NR; r++) {
        $0 = rows[r]
        printf "| %s | %s | %d | %d | %.3f | %.3f | %.2f | %.2f | %.2f |" \
               " %d / %d | %d / %d | %d (%.2f) | %.4f | %.0f | %.1f |\n",
               v("family"), v("periodic") == "periodic" ? "yes" : "no",
               v("n"), v("tets"), v("tetgen_s"), v("clean_s"), v("ratio"),
               v("min_dih_before"), v("min_dih_after"), v("below5_before"),
               v("below5_after"), v("below10_before"), v("below10_after"),
               v("peeled"), v("peeled_pct"), v("max_impact_used"),
               v("rss_clean_kb") / 1024, v("us_per_point")
    }
    print ""
    print "Phases (seconds), repair rounds and moves, why the repair" \
          " stopped, threads:"
    print ""
    print "| family | periodic | n | nn | delaunay | pass | rebuild |" \
          " repair | peel | output | rounds | repair moves | moved |" \
          " stop | threads | TetGen RSS MB |"
    print "|---|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|---|--:|--:|"
    for (r = 2; r <= NR; r++) {
        $0 = rows[r]
        printf "| %s | %s | %d | %.3f | %.3f | %.3f | %.3f | %.3f |" \
               " %.3f | %.3f | %d | %d | %d | %s | %d | %.0f |\n",
               v("family"), v("periodic") == "periodic" ? "yes" : "no",
               v("n"), v("nn_s"), v("delaunay_s"), v("pass_s"),
               v("rebuild_s"), v("repair_s"), v("peel_s"), v("output_s"),
               v("repair_rounds"), v("repair_moves"), v("moved"),
               ("repair_stop" in c) ? v("repair_stop") : "?",
               v("threads"), v("rss_tetgen_kb") / 1024
    }
    nb = 0
    for (r = 2; r <= NR; r++) {
        $0 = rows[r]
        if (v("periodic") == "periodic" || v("min_dih_deep") < 0)
            continue
        if (nb++ == 0) {
            print ""
            print "Bounded outputs: where the tets below 10 degrees are" \
                  " (\"deep\": no vertex on the convex hull):"
            print ""
            print "| family | n | min dih after | min dih deep |" \
                  " <10 touching hull | <10 deep |"
            print "|---|--:|--:|--:|--:|--:|"
        }
        printf "| %s | %d | %.2f | %.2f | %d | %d |\n", v("family"),
               v("n"), v("min_dih_after"), v("min_dih_deep"),
               v("below10_hull"), v("below10_deep")
    }
}' "$OUT"

# Growth of the time per point between consecutive sizes of each family and
# mode. O(n log n) predicts log(10n)/log(n) = 1.2 for 100k -> 1M; the
# requirement is <= 1.5 there. Sizes are matched by the requested order of
# magnitude since grids round n to a cube (100k -> 97336).
echo ""
echo "Growth of time per point (clean; TetGen for comparison):"
echo ""
echo "| family | periodic | from n | to n | clean us/pt | growth | clean without repair us/pt | growth | TetGen us/pt | growth | check |"
echo "|---|---|--:|--:|--:|--:|--:|--:|--:|--:|---|"
awk -F '\t' '
NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
function v(name) { return $(c[name]) }
{
    key = v("family") SUBSEP v("periodic")
    if (!(key in seen)) { seen[key] = 1; order[++nk] = key }
    m = ++cnt[key]
    n_[key, m] = v("n"); us[key, m] = v("us_per_point")
    tg[key, m] = 1e6 * v("tetgen_s") / v("n")
    fx[key, m] = 1e6 * (v("clean_s") - v("repair_s")) / v("n")
}
END {
    for (k = 1; k <= nk; k++) {
        key = order[k]; split(key, kk, SUBSEP)
        for (m = 2; m <= cnt[key]; m++) {
            g = us[key, m] / us[key, m - 1]
            gt = tg[key, m] / tg[key, m - 1]
            gf = fx[key, m] / fx[key, m - 1]
            lo = n_[key, m - 1]; hi = n_[key, m]
            chk = "info"
            if (lo >= 50000 && lo < 500000 && hi >= 500000)
                chk = g <= 1.5 ? "ok (<= 1.5)" : "OVER 1.5"
            printf "| %s | %s | %d | %d | %.2f -> %.2f | %.2fx |" \
                   " %.2f -> %.2f | %.2fx | %.2f -> %.2f | %.2fx | %s |\n",
                   kk[1], kk[2] == "periodic" ? "yes" : "no", lo, hi,
                   us[key, m - 1], us[key, m], g, fx[key, m - 1],
                   fx[key, m], gf, tg[key, m - 1], tg[key, m], gt, chk
        }
    }
}' "$OUT"

if [ "${BENCH_JSON:-1}" != 0 ] && [ -s "$JOUT" ]; then
    echo ""
    echo "JSON wire format (in memory) next to the clean:"
    echo ""
    echo "| case | n | tets | input MB | output MB | print input s | parse input s | validate s | clean s | print output s | parse output s | (parse in + print out) / clean |"
    echo "|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|"
    awk -F '\t' '
    NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
    function v(name) { return $(c[name]) }
    { printf "| %s %s | %d | %d | %.1f | %.1f | %.3f | %.3f | %.3f |" \
             " %.3f | %.3f | %.3f | %.3f |\n", v("family"), v("periodic"),
             v("n"), v("tets"), v("in_MB"), v("out_MB"), v("print_in_s"),
             v("parse_in_s"), v("validate_in_s"), v("clean_s"),
             v("print_out_s"), v("parse_out_s"), v("io_ratio") }' "$JOUT"
fi

echo ""
echo "Load average at end: $(cut -d ' ' -f 1-3 /proc/loadavg)"
echo "run.sh: raw figures in $OUT and $JOUT" >&2
if [ "$failed" -ne 0 ]; then
    echo "run.sh: $failed case(s) failed" >&2
    exit 1
fi
exit 0
