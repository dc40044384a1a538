#!/bin/sh
# test_snap.sh: snapping to the box (--snap-box, the default;
# --no-snap-box leaves the boundary as it is) on a bounded cube-shaped set
# from Python's random (tests/independent/gen.py), with a target of 18
# degrees and without one (the repair's climb, then its rounds at the bar).
# The independent checker judges the output (impact bound against the
# ORIGINAL points, local Delaunay, the reported figures, the 18-degree bar);
# this script adds what snapping promises: far fewer tets peeled than
# without it, flat faces (points sharing the extreme coordinate), and the
# same bits on 1 and 2 threads.
# Prints "test_snap: N passed, N failed".
BIN=${DL_BIN:-build/bin/desliver}
DIR=$(dirname "$0")/../independent
pass=0; fail=0
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL $*"; }
if ! command -v python3 >/dev/null; then
    echo "python3 missing (make deps installs it)"
    echo "test_snap: 0 passed, 1 failed"; exit 1
fi

python3 "$DIR/gen.py" poisson 3000 bounded 1301 "$tmp/in.json" >/dev/null

# clean NAME OPTIONS...
clean() {
    name=$1; shift
    "$BIN" clean "$tmp/in.json" -o "$tmp/$name.json" --quiet \
        --time-limit 0 "$@" 2>"$tmp/err" ||
        { bad "clean $name $*"; cat "$tmp/err"; }
}
clean snap1 --target-dihedral 18 --snap-box --threads 1
clean snap2 --target-dihedral 18 --snap-box --threads 2
clean plain --target-dihedral 18 --no-snap-box --threads 2
clean auto1 --threads 1
clean auto2 --threads 2

for name in snap2 auto2; do
    if python3 "$DIR/check.py" "$tmp/in.json" "$tmp/$name.json" \
           --min-dihedral 18 >"$tmp/chk"; then ok; else
        bad "the checker refused the snapped output $name"; head -5 "$tmp/chk"
    fi
done
# everything but the timings and the thread count
mesh() {
    jq -c '[.points, .tetrahedra, .quality, .moved_points, .repair_moves,
            .repair_pair_moves, .repair_rounds, .peeled]' "$1"
}
for name in snap auto; do
    if [ "$(mesh "$tmp/${name}1.json")" = "$(mesh "$tmp/${name}2.json")" ]
    then ok; else
        bad "$name: 1 and 2 threads give different outputs"
    fi
done

# peeled share with and without snapping, and the faces
python3 - "$tmp/in.json" "$tmp/snap2.json" "$tmp/plain.json" \
    "$tmp/auto2.json" >"$tmp/fig" <<'EOF'
import json, sys
pts = json.load(open(sys.argv[1]))["points"]
def share(path):
    d = json.load(open(path))
    return d["peeled"] / (d["peeled"] + len(d["tetrahedra"])), d
snap, ds = share(sys.argv[2])
plain, _ = share(sys.argv[3])
auto, _ = share(sys.argv[4])
out = ds["points"]
flat = 0
for a in range(3):
    for f in (min, max):
        ext = f(p[a] for p in out)
        flat += sum(1 for p in out if p[a] == ext) >= 20
orig_flat = sum(sum(1 for p in pts if p[a] == f(q[a] for q in pts)) >= 20
                for a in range(3) for f in (min, max))
print(f"{snap:.4f} {plain:.4f} {auto:.4f} {flat} {orig_flat}")
EOF
read -r snap plain auto flat orig_flat <"$tmp/fig"
echo "test_snap: peeled $snap with --snap-box at 18 degrees, $plain" \
     "without, $auto without a target; $flat of 6 sides flat" \
     "(input: $orig_flat)"
for s in $snap $auto; do
    if python3 -c "import sys; sys.exit(not ($s <= 0.03 and $s * 3 < $plain))"
    then ok; else
        bad "snapping peeled $s of the tets (without: $plain)"
    fi
done
if [ "$flat" = 6 ] && [ "$orig_flat" = 0 ]; then ok; else
    bad "--snap-box: $flat of 6 sides flat (input: $orig_flat)"
fi

# A time limit that falls after the climb, in the rounds at the bar, gives
# the climb's mesh or better, never worse: a 10k jittered cube ends its
# climb after about 0.55 s (here) and came out at 6.93 degrees with a limit
# of 1 s, 8.98 with 2 s and 9.60 with 4 s, against 12.97 with 0.4 s, until
# the repair went back to the climb's points and skin (16.49 degrees). A
# slower build that is still climbing at the limit ends above 12 too.
"$BIN" gen jittered 10000 --seed 7 -o "$tmp/cube.json" >/dev/null
for limit in 2 5; do
    "$BIN" clean "$tmp/cube.json" -o "$tmp/cut.json" --quiet \
        --time-limit $limit 2>"$tmp/err" || { bad "clean --time-limit $limit"; cat "$tmp/err"; }
    worst=$(jq '.quality.after.min_dihedral.min' "$tmp/cut.json")
    echo "test_snap: --time-limit $limit: $worst degrees," \
         "$(jq '.peeled' "$tmp/cut.json") tets peeled"
    if python3 -c "import sys; sys.exit(not ($worst >= 12))"; then ok; else
        bad "--time-limit $limit: the mesh came out at $worst degrees"
    fi
done

echo "test_snap: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
