#!/bin/sh
# tests/run.sh [BUILD...]: runs every test suite and sums the counts.
# A suite is a test binary in BUILD/tests/ or a script tests/http/*.sh or
# tests/cli/*.sh; each prints "name: N passed, N failed" as its last such
# line. A suite that exits non-zero without reporting counts as one failure.
builds=${*:-"build build-asan"}
pass=0; fail=0
log=$(mktemp)
run_suite() {
    # $1: label, rest: command
    label=$1; shift
    "$@" >"$log" 2>&1; rc=$?
    line=$(grep -E '[0-9]+ passed, [0-9]+ failed' "$log" | tail -n 1)
    p=$(echo "$line" | sed -nE 's/.* ([0-9]+) passed, ([0-9]+) failed.*/\1/p')
    f=$(echo "$line" | sed -nE 's/.* ([0-9]+) passed, ([0-9]+) failed.*/\2/p')
    [ -n "$p" ] || { p=0; f=0; }
    if [ $rc -ne 0 ] && [ "$f" -eq 0 ]; then f=1; fi
    pass=$((pass + p)); fail=$((fail + f))
    if [ "$f" -ne 0 ]; then
        echo "FAILED $label (exit $rc):"; tail -n 40 "$log" | sed 's/^/    /'
    else
        echo "ok     $label: $p passed"
    fi
}
for b in $builds; do
    [ -d "$b/tests" ] || continue
    for t in "$b"/tests/test_*; do
        [ -x "$t" ] || continue
        run_suite "$t" env DL_BIN="$b/bin/desliver" \
            ASAN_OPTIONS=detect_leaks=1 "$t"
    done
    for s in tests/cli/*.sh; do
        [ -f "$s" ] || continue
        run_suite "$s ($b)" env DL_BIN="$b/bin/desliver" sh "$s"
    done
done
# The service (test_http_tsan.sh runs the ThreadSanitizer daemon itself).
for s in tests/http/*.sh; do
    [ -f "$s" ] || continue
    run_suite "$s" env DL_BIN=build/bin/desliver sh "$s"
done
rm -f "$log"
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
