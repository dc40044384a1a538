#!/bin/sh
# test_threads.sh: the repair's threads. Sets large enough that blocks of
# one colour are repaired at once, cleaned with 1, 2 and 3 threads: the
# meshes must be the same bits, and the ThreadSanitizer build (when it has
# been built, as `make test` does) must report no race. Runs against the
# plain build only; prints "test_threads: N passed, N failed".
BIN=${DL_BIN:-build/bin/desliver}
TSAN=build-tsan/bin/desliver
pass=0; fail=0
case "$BIN" in *asan*|*tsan*) echo "test_threads: 0 passed, 0 failed"; exit 0;; esac
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
check() {
    # $1: label, $2: 0 when the check held
    if [ "$2" -eq 0 ]; then pass=$((pass + 1)); else
        fail=$((fail + 1)); echo "FAIL $1"; fi
}
mesh() {
    jq -c '[.points, .tetrahedra, .offsets, .quality, .moved_points,
            .repair_moves, .repair_pair_moves, .repair_rounds,
            .peeled]' "$1"
}
# periodic: a target high enough for many rounds (a tet's quality that
# depended on which rotation of it a copy holds made 1 and 2 threads part
# here); bounded: the default target without snapping, with the skin, and
# with snapping (the default: the climb, the rounds at the bar, the
# hand-over to peeling), smaller. None has a time limit: the
# ThreadSanitizer build, ten times slower, would reach it (set b did, in
# 60 s), and a run cut by the clock depends on the clock
# (seed 6: the set that still needs a pair move at 22 degrees once the
# repair moves the vertices in most bad tets first)
"$BIN" gen jittered 6000 --periodic --seed 6 -o "$tmp/p.json"
"$BIN" gen jittered 6000 --seed 3 -o "$tmp/b.json"
"$BIN" gen jittered 2000 --seed 3 -o "$tmp/s.json"
opt_p="--target-dihedral 22 --time-limit 0"
opt_b="--target-dihedral 0 --no-snap-box --time-limit 0"
opt_s="--time-limit 0"
for set in p b s; do
    eval opt=\$opt_$set
    for t in 1 2 3; do
        "$BIN" clean "$tmp/$set.json" -o "$tmp/$set$t.json" $opt \
            --threads $t --quiet
        check "$set: clean with $t threads" $?
    done
    mesh "$tmp/${set}1.json" >"$tmp/ref"
    if [ $set = p ]; then
        # the target needs a pair move: the comparisons cover them
        jq -e '.repair_pair_moves > 0' "$tmp/p1.json" >/dev/null
        check "p: pair moves made" $?
    fi
    for t in 2 3; do
        mesh "$tmp/$set$t.json" | cmp -s - "$tmp/ref"
        check "$set: $t threads give the bits of 1 thread" $?
    done
    if [ -x "$TSAN" ]; then
        TSAN_OPTIONS="halt_on_error=1 exitcode=66" "$TSAN" clean \
            "$tmp/$set.json" -o "$tmp/${set}t.json" $opt --threads 2 \
            --quiet 2>"$tmp/tsan.err"
        rc=$?
        [ $rc -eq 0 ] && ! grep -q ThreadSanitizer "$tmp/tsan.err"
        r=$?
        check "$set: ThreadSanitizer, 2 threads (exit $rc)" $r
        [ $r -eq 0 ] || head -n 40 "$tmp/tsan.err"
        mesh "$tmp/${set}t.json" | cmp -s - "$tmp/ref"
        check "$set: the ThreadSanitizer build gives the same bits" $?
    fi
done
# past 2^16 points the Delaunay builds insert their last rounds in two
# regions at once: a clean (both builds, the pass and some repair) must
# give the same bits on 1 and 2 threads, and the builds alone must run
# without a race under ThreadSanitizer
"$BIN" gen jittered 70000 --seed 5 -o "$tmp/big.json"
for t in 1 2; do
    "$BIN" clean "$tmp/big.json" -o "$tmp/big$t.json" --target-dihedral 5 \
        --threads $t --quiet
    check "70k: clean with $t threads" $?
done
mesh "$tmp/big1.json" >"$tmp/ref"
mesh "$tmp/big2.json" | cmp -s - "$tmp/ref"
check "70k: 2 threads give the bits of 1 thread" $?
if [ -x "$TSAN" ]; then
    "$BIN" clean "$tmp/big.json" -o "$tmp/bigd.json" --max-impact 0 \
        --no-peel --threads 2 --quiet
    TSAN_OPTIONS="halt_on_error=1 exitcode=66" "$TSAN" clean \
        "$tmp/big.json" -o "$tmp/bigt.json" --max-impact 0 --no-peel \
        --threads 2 --quiet 2>"$tmp/tsan.err"
    rc=$?
    [ $rc -eq 0 ] && ! grep -q ThreadSanitizer "$tmp/tsan.err"
    r=$?
    check "70k builds: ThreadSanitizer, 2 threads (exit $rc)" $r
    [ $r -eq 0 ] || head -n 40 "$tmp/tsan.err"
    mesh "$tmp/bigd.json" >"$tmp/ref"
    mesh "$tmp/bigt.json" | cmp -s - "$tmp/ref"
    check "70k builds: the ThreadSanitizer build gives the same bits" $?
fi
# a periodic repair long enough for the copies of the triangulation to part
# in the outer layer of the margin, which no zone guards: the candidates'
# order may not read it (circles of the flat faces there, whose tubes reach
# everywhere, made 1 and 2 threads part on this set)
"$BIN" gen jittered 100000 --periodic --seed 5 -o "$tmp/pbig.json"
for t in 1 2; do
    "$BIN" clean "$tmp/pbig.json" -o "$tmp/pbig$t.json" --target-dihedral 18 \
        --time-limit 0 --threads $t --quiet
    check "100k periodic: clean with $t threads" $?
done
mesh "$tmp/pbig1.json" >"$tmp/ref"
mesh "$tmp/pbig2.json" | cmp -s - "$tmp/ref"
check "100k periodic: 2 threads give the bits of 1 thread" $?
echo "test_threads: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
