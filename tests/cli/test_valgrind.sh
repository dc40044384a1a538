#!/bin/sh
# test_valgrind.sh: the CLI's main paths under valgrind memcheck, which the
# sanitizer builds do not replace (uninitialised reads, leaks in a plain
# optimised build). Runs only against the plain build; prints
# "test_valgrind: N passed, N failed".
BIN=${DL_BIN:-build/bin/desliver}
pass=0; fail=0
case "$BIN" in *asan*|*tsan*) echo "test_valgrind: 0 passed, 0 failed"; exit 0;; esac
if ! command -v valgrind >/dev/null 2>&1; then
    echo "valgrind missing"; echo "test_valgrind: 0 passed, 1 failed"; exit 1
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
vg() {
    # $1: label, rest: desliver arguments
    label=$1; shift
    if valgrind -q --error-exitcode=99 --leak-check=full \
        --errors-for-leak-kinds=definite,indirect "$BIN" "$@" \
        >"$tmp/out" 2>"$tmp/err"; then
        pass=$((pass + 1))
    else
        rc=$?
        if [ $rc -eq 99 ] || ! grep -q '^desliver' "$tmp/err"; then
            fail=$((fail + 1)); echo "FAIL $label (exit $rc)"
            head -n 30 "$tmp/err"
        else
            pass=$((pass + 1)) # a refusal with a message, and no error
        fi
    fi
}
"$BIN" gen jittered 300 --periodic --seed 2 -o "$tmp/p.json"
"$BIN" gen poisson 300 --seed 2 -o "$tmp/b.json"
vg "gen" gen poisson 200 --periodic --seed 3 -o "$tmp/g.json"
vg "clean periodic" clean "$tmp/p.json" -o "$tmp/m.json" --target-dihedral 15 --threads 2 --quiet
vg "clean bounded" clean "$tmp/b.json" -o "$tmp/mb.vtu" --target-dihedral 15 --quiet
vg "stats" stats "$tmp/m.json"
vg "stats vtu" stats "$tmp/mb.vtu"
printf '{"points": [[0,0,0],[1,0,0],[0,1,0]]}' >"$tmp/bad.json"
vg "bad input" clean "$tmp/bad.json" -o "$tmp/x.json" --quiet
echo "test_valgrind: $pass passed, $fail failed"
[ $fail -eq 0 ]
