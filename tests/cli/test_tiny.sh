#!/bin/sh
# test_tiny.sh: tiny and degenerate-looking inputs of every generator kind,
# bounded and periodic, through `desliver clean`: each must succeed or be
# refused with a message (exit 0 or 1), never crash. A tetrahedron alone
# must come back whole. Prints "test_tiny: N passed, N failed".
BIN=${DL_BIN:-build/bin/desliver}
pass=0; fail=0
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL $*"; }
for n in 4 5 6 7 8 9 10 12 16 27 30; do
    for k in uniform poisson grid jittered; do
        for per in "" --periodic; do
            "$BIN" gen $k $n $per --seed $n -o "$tmp/g.json" 2>/dev/null \
                || continue
            "$BIN" clean "$tmp/g.json" -o "$tmp/o.json" --quiet \
                2>"$tmp/err"
            rc=$?
            if [ $rc -le 1 ]; then ok; else
                bad "clean of gen $k $n $per: exit $rc"; head -3 "$tmp/err"
            fi
            if [ $rc -eq 1 ] && ! grep -q '^desliver: ' "$tmp/err"; then
                bad "gen $k $n $per: refused without a message"
            fi
        done
    done
done
printf '{"points": [[0,0,0],[1,0,0],[0,1,0],[0,0,1]]}' >"$tmp/t.json"
if "$BIN" clean "$tmp/t.json" -o "$tmp/t.out.json" --quiet &&
   grep -q '"tetrahedra": \[' "$tmp/t.out.json" &&
   [ "$("$BIN" stats "$tmp/t.out.json" --json | grep -c '"tets": 1')" -ge 1 ]
then ok; else bad "one tetrahedron"; fi
echo "test_tiny: $pass passed, $fail failed"
[ $fail -eq 0 ]
