#!/bin/sh
# test_independent.sh: the CLI judged by code that is not ours. Point sets
# from Python's random (tests/independent/gen.py, not `desliver gen`) are
# cleaned, and tests/independent/check.py, which shares no code with
# desliver, checks the output: orientation, face sharing, local Delaunay,
# volume, the impact bound against its own nearest neighbours, the reported
# figures against its own, and the 18-degree bar. Then it is shown broken
# outputs, which it must refuse, so that a checker that passes everything
# would fail here. Prints "test_independent: N passed, N failed".
BIN=${DL_BIN:-build/bin/desliver}
DIR=$(dirname "$0")/../independent
pass=0; fail=0
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL $*"; }
if ! command -v python3 >/dev/null; then
    echo "python3 missing (make deps installs it)"
    echo "test_independent: 0 passed, 1 failed"; exit 1
fi

# name, generator arguments, clean options, checker options
run_case() {
    name=$1 gen=$2 opts=$3 chk=$4
    # shellcheck disable=SC2086
    python3 "$DIR/gen.py" $gen "$tmp/$name.in.json" >/dev/null &&
    "$BIN" clean "$tmp/$name.in.json" -o "$tmp/$name.out.json" --quiet \
        $opts 2>"$tmp/err" &&
    python3 "$DIR/check.py" "$tmp/$name.in.json" "$tmp/$name.out.json" \
        $chk >"$tmp/chk"
    rc=$?
    if [ $rc -eq 0 ]; then ok; else
        bad "$name (exit $rc):"; cat "$tmp/err" "$tmp/chk" | head -5
    fi
}

run_case jp "jittered 1728 periodic 1219" "--target-dihedral 18" \
    "--min-dihedral 18"
run_case pbox "poisson 2000 periodic 1220 2,1,1" "--target-dihedral 18" \
    "--min-dihedral 18"
run_case jb "jittered 1728 bounded 1221" "" "--min-dihedral 18"
run_case pb "poisson 2000 bounded 1222" "" "--min-dihedral 18"
run_case pbh "poisson 2000 bounded 1222" "--no-peel" "--hull"
# without the paper's pass (the repair alone, from the original points)
run_case jpn "jittered 1728 periodic 1223" "--target-dihedral 18 --no-pass" \
    "--min-dihedral 18"
run_case jbn "jittered 1728 bounded 1224" "--no-pass" "--min-dihedral 18"
# a curved hull, which no box face straightens: its flat tets go to
# peeling (about 8% of them at this size), and the rest must reach the bar
run_case pball "poisson 4000 ball 1227" "" "--min-dihedral 18"
# issue 2's share of peeled tets, on a 10k cube that came out at 3.09%
# before the repair waited a third stalled round when peeling would take
# more than 2.9% (REPAIR_LATE_SHARE)
run_case jb10k "jittered 10000 bounded 8803" "--time-limit 0" \
    "--min-dihedral 18 --max-peeled 0.03"

# Broken outputs the checker must refuse: each edit breaks one property.
src=$tmp/jp.out.json
breaks() {
    what=$1 code=$2
    python3 -c "
import json, sys
d = json.load(open(sys.argv[1]))
$code
json.dump(d, open(sys.argv[2], 'w'))" "$src" "$tmp/broken.json" &&
    if python3 "$DIR/check.py" "$tmp/jp.in.json" "$tmp/broken.json" \
           --min-dihedral 18 >"$tmp/chk"; then
        bad "the checker took an output with $what"
    else ok; fi
}
if [ -f "$src" ]; then
    breaks "a tet turned inside out" \
        "t = d['tetrahedra'][7]; t[0], t[1] = t[1], t[0]; o = d['offsets'][7]; o[0], o[1] = o[1], o[0]"
    breaks "a tet missing" \
        "del d['tetrahedra'][7]; del d['offsets'][7]"
    breaks "a point moved past the impact bound" \
        "p = d['points'][100]; p[0] += 0.3 / 12"
    breaks "a wrong reported min dihedral" \
        "d['quality']['after']['min_dihedral']['min'] += 1e-3"
    breaks "a wrong moved-point count" "d['moved_points'] -= 1"
else
    bad "no output to break"
fi
# a peeled output does not tile the convex hull
if [ -f "$tmp/jb.out.json" ] &&
   ! python3 "$DIR/check.py" "$tmp/jb.in.json" "$tmp/jb.out.json" --hull \
       >/dev/null; then ok; else bad "the checker took a peeled mesh as the hull"; fi
echo "test_independent: $pass passed, $fail failed"
[ $fail -eq 0 ]
