#!/bin/sh
# test_snap.sh: snapping to the box (--snap-box; --no-snap-box, the
# default, leaves the boundary as it is) on a bounded cube-shaped set from
# Python's random (tests/independent/gen.py). The independent checker judges the output
# (impact bound against the ORIGINAL points, local Delaunay, the reported
# figures, the 18-degree bar); this script adds what snapping promises:
# far fewer tets peeled than without it, flat faces (points sharing the
# extreme coordinate), and the same bits on 1 and 2 threads.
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
        --target-dihedral 18 --time-limit 0 "$@" 2>"$tmp/err" ||
        { bad "clean $name $*"; cat "$tmp/err"; }
}
clean snap1 --snap-box --threads 1
clean snap2 --snap-box --threads 2
clean plain --no-snap-box --threads 2

if python3 "$DIR/check.py" "$tmp/in.json" "$tmp/snap2.json" \
       --min-dihedral 18 >"$tmp/chk"; then ok; else
    bad "the checker refused the snapped output"; head -5 "$tmp/chk"
fi
# everything but the timings and the thread count
mesh() {
    jq -c '[.points, .tetrahedra, .quality, .moved_points, .repair_moves,
            .repair_pair_moves, .repair_rounds, .peeled]' "$1"
}
if [ "$(mesh "$tmp/snap1.json")" = "$(mesh "$tmp/snap2.json")" ]; then ok; else
    bad "--snap-box: 1 and 2 threads give different outputs"
fi

# peeled share with and without snapping, and the faces
python3 - "$tmp/in.json" "$tmp/snap2.json" "$tmp/plain.json" >"$tmp/fig" <<'EOF'
import json, sys
pts = json.load(open(sys.argv[1]))["points"]
def share(path):
    d = json.load(open(path))
    return d["peeled"] / (d["peeled"] + len(d["tetrahedra"])), d
snap, ds = share(sys.argv[2])
plain, _ = share(sys.argv[3])
out = ds["points"]
flat = 0
for a in range(3):
    for f in (min, max):
        ext = f(p[a] for p in out)
        flat += sum(1 for p in out if p[a] == ext) >= 20
orig_flat = sum(sum(1 for p in pts if p[a] == f(q[a] for q in pts)) >= 20
                for a in range(3) for f in (min, max))
print(f"{snap:.4f} {plain:.4f} {flat} {orig_flat}")
EOF
read -r snap plain flat orig_flat <"$tmp/fig"
echo "test_snap: peeled $snap with --snap-box, $plain without;" \
     "$flat of 6 sides flat (input: $orig_flat)"
if python3 -c "import sys; sys.exit(not ($snap <= 0.03 and $snap * 3 < $plain))"
then ok; else
    bad "--snap-box peeled $snap of the tets (without: $plain)"
fi
if [ "$flat" = 6 ] && [ "$orig_flat" = 0 ]; then ok; else
    bad "--snap-box: $flat of 6 sides flat (input: $orig_flat)"
fi

echo "test_snap: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
