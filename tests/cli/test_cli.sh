#!/bin/sh
# test_cli.sh: the `desliver` command end to end ($DL_BIN): gen -> clean ->
# stats on small sets in every output format, options from the file and
# from flags, progress lines, and every class of bad input (exit 1 with
# "desliver: FILE: message", never a signal or a sanitizer report) and of
# usage error (exit 2). Ends with "test_cli: N passed, N failed".
BIN=${DL_BIN:-build/bin/desliver}
case $BIN in /*) ;; *) BIN=$(pwd)/$BIN ;; esac
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT INT TERM
pass=0
fail=0

ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*"; }

# run CMD...: stdout to $T/out, stderr to $T/err, exit code in $rc.
run() { "$@" >"$T/out" 2>"$T/err"; rc=$?; }

# No signal, no sanitizer report: a crash is never an answer.
sane() {
    if [ "$rc" -ge 128 ] || grep -q -e 'Sanitizer' -e 'runtime error' \
        "$T/err"; then
        bad "$1: crashed (exit $rc): $(head -c 400 "$T/err")"
        return 1
    fi
    return 0
}

# expect WANT DESC CMD...: the exit code.
expect() {
    want=$1; desc=$2; shift 2
    run "$@"
    sane "$desc" || return 1
    if [ "$rc" -eq "$want" ]; then ok; else
        bad "$desc: exit $rc, want $want: $(head -c 300 "$T/err")"; fi
}

# refuse WANT FRAGMENT DESC CMD...: exit WANT and the fragment on stderr,
# in the "desliver: " form.
refuse() {
    want=$1; frag=$2; desc=$3; shift 3
    run "$@"
    sane "$desc" || return 1
    if [ "$rc" -eq "$want" ] && grep -q -F -- "$frag" "$T/err" \
        && grep -q '^desliver: ' "$T/err"; then ok; else
        bad "$desc: exit $rc (want $want), stderr '$(head -c 300 "$T/err")'" \
            "lacks '$frag'"
    fi
}

# check DESC CMD...: the command succeeds (a test, not desliver).
check() {
    desc=$1; shift
    if "$@"; then ok; else bad "$desc"; fi
}

# The "after" quality object of a result file, one member per line, the
# indentation stripped (to compare with `stats --json`).
after_q() {
    awk '/^    "after": \{/ { on = 1; print "{"; next }
         on && /^    \}/ { print "}"; exit }
         on { sub(/^ +/, ""); print }' "$1"
}
strip() { sed 's/^ *//' "$1"; }
# The value of a top-level "key": number line of a result file.
value() { sed -n "s/^  \"$1\": \([^,]*\),*\$/\1/p" "$2"; }

cd "$T" || exit 1

# ---- gen ----------------------------------------------------------------
for kind in grid jittered poisson uniform; do
    expect 0 "gen $kind" "$BIN" gen $kind 300 --seed 5 -o $kind.json
    expect 0 "validate gen $kind" "$BIN" validate $kind.json
    check "validate $kind prints ok" grep -qx ok "$T/out"
done
expect 0 "gen periodic" "$BIN" gen jittered 500 --periodic --seed 3 \
    --jitter 0.3 -o p.json
check "gen periodic says so" grep -q '"periodic": true' p.json
"$BIN" gen jittered 500 --periodic --seed 3 > p2.json
check "gen to stdout = gen -o" cmp -s p.json p2.json
"$BIN" gen jittered 500 --periodic --seed 4 > p3.json
check "another seed, other points" eval '! cmp -s p.json p3.json'
expect 0 "gen .node" "$BIN" gen jittered 500 --periodic --seed 3 -o p.node
check ".node has the periodic comment" grep -q 'desliver periodic box' p.node

# ---- clean -> stats -----------------------------------------------------
# --time-limit 0 (none) with a reachable target: runs stop by quality, not
# by the clock, so repeated runs must give the same bits
CL="--time-limit 0 --target-dihedral 10 --quiet"
expect 0 "clean periodic to json" "$BIN" clean p.json -o m.json $CL
check "clean --quiet is quiet" test ! -s "$T/err"
check "result has quality before and after" \
    grep -q '"before": {' m.json
check "result has offsets" grep -q '"offsets": \[' m.json
expect 0 "stats m.json" "$BIN" stats m.json
check "stats prints a table" grep -q '^tetrahedra [0-9]' "$T/out"
check "stats says periodic" grep -q '^points 5[0-9]*, periodic' "$T/out"
check "stats prints a histogram" grep -q '^ *0- 5 |' "$T/out"
expect 0 "stats --json m.json" "$BIN" stats m.json --json
strip "$T/out" > s_json.txt
after_q m.json > a_json.txt
check "stats --json = quality.after of the result" cmp -s s_json.txt \
    a_json.txt
expect 0 "clean to vtu" "$BIN" clean p.json -o m.vtu $CL
expect 0 "stats m.vtu" "$BIN" stats m.vtu --json
strip "$T/out" > s_vtu.txt
check "stats of .vtu = stats of .json" cmp -s s_vtu.txt s_json.txt
expect 0 "clean to node/ele" "$BIN" clean p.json -o m.node $CL
check "clean -o .node writes .node and .ele" test -s m.node -a -s m.ele
expect 0 "stats m.ele" "$BIN" stats m.ele --json
strip "$T/out" > s_ele.txt
check "stats of .node/.ele = stats of .json" cmp -s s_ele.txt s_json.txt
expect 0 "clean .node input" "$BIN" clean p.node -o m2.json $CL
expect 0 "stats m2.json" "$BIN" stats m2.json --json
strip "$T/out" > s_m2.txt
check ".node input = .json input" cmp -s s_m2.txt s_json.txt
expect 0 "clean a .vtu mesh (its points)" "$BIN" clean m.vtu -o v.json $CL
expect 0 "clean a .node/.ele mesh (its points)" "$BIN" clean m.ele \
    -o v2.json $CL
grep -v -e '"timings"' v.json > v.txt
grep -v -e '"timings"' v2.json > v2.txt
check ".vtu and .node/.ele inputs hold the same points" cmp -s v.txt v2.txt
# stdin in, stdout out; and the thread count does not change the output
"$BIN" clean - --threads 1 $CL < p.json > t1.json
"$BIN" clean - --threads 2 $CL < p.json > t2.json
grep -v -e '"timings"' -e '"threads"' t1.json > t1.txt
grep -v -e '"timings"' -e '"threads"' t2.json > t2.txt
check "stdin/stdout works" test -s t1.txt
check "same output with 1 and 2 threads" cmp -s t1.txt t2.txt
grep -v -e '"timings"' -e '"threads"' m.json > m.txt
check "same output from a file and from stdin" cmp -s m.txt t1.txt
# bounded set, peeling, the summary line on stderr
expect 0 "clean bounded" "$BIN" clean jittered.json -o b.json --time-limit 5
check "clean prints a summary" grep -q 'min dihedral' "$T/err"
check "bounded result has no offsets" eval '! grep -q "\"offsets\"" b.json'
expect 0 "stats of a point set (its Delaunay)" "$BIN" stats jittered.json

# ---- export: the same files as clean writes --------------------------------
expect 0 "export to vtu" "$BIN" export m.json -o e.vtu --original p.json
check "export .vtu = clean .vtu" cmp -s e.vtu m.vtu
expect 0 "export to ele" "$BIN" export m.json -o e.ele
check "export .node/.ele = clean .node/.ele" sh -c \
    'cmp -s e.node m.node && cmp -s e.ele m.ele'
expect 0 "export vtu to json" "$BIN" export m.vtu -o e.json
expect 0 "stats e.json" "$BIN" stats e.json --json
strip "$T/out" > s_e.txt
check "json -> vtu -> json keeps the mesh" cmp -s s_e.txt s_json.txt
refuse 1 "not a mesh" "export a point set" "$BIN" export p.json -o x.vtu
refuse 1 "desliver: jittered.json: " "export with other originals" \
    "$BIN" export m.json -o x.vtu --original jittered.json
refuse 2 "unknown output format" "export to .txt" \
    "$BIN" export m.json -o x.txt
refuse 2 "needs a mesh and -o OUT" "export without -o" "$BIN" export m.json

# ---- options: from the file, overridden by flags --------------------------
# (max_impact_used is measured in floating point: a relative 1e-9 over the
# bound is rounding, the exact bound is the engine tests' business)
sed 's/^{$/{ "options": {"max_impact": 0.1, "seed": 9},/' p.json > po.json
expect 0 "clean with file options" "$BIN" clean po.json -o o1.json $CL
v=$(value max_impact_used o1.json)
check "file option max_impact 0.1 holds ($v)" \
    awk "BEGIN { exit !($v <= 0.1 * (1 + 1e-9) && $v > 0) }"
expect 0 "clean with a flag over a file option" "$BIN" clean po.json \
    -o o2.json --max-impact 0.05 $CL
v=$(value max_impact_used o2.json)
check "flag --max-impact 0.05 wins ($v)" \
    awk "BEGIN { exit !($v <= 0.05 * (1 + 1e-9) && $v > 0) }"

# ---- the pass: --no-pass, or "pass": false in the file ------------------
# with the repair stopped before its first move, only the pass moves points
NR="--time-limit 0.000001 --quiet"
expect 0 "clean --no-pass" "$BIN" clean p.json -o np1.json --no-pass $NR
v=$(value moved_points np1.json)
check "--no-pass: no point moved ($v)" test "$v" = 0
expect 0 "clean --pass" "$BIN" clean p.json -o np2.json --pass $NR
v=$(value moved_points np2.json)
check "--pass: the pass moved points ($v)" test "$v" -gt 0
sed 's/^{$/{ "options": {"pass": false},/' p.json > pp.json
expect 0 "clean with \"pass\": false" "$BIN" clean pp.json -o np3.json $NR
check "\"pass\": false = --no-pass" test "$(value moved_points np3.json)" = 0
expect 0 "--pass over \"pass\": false" "$BIN" clean pp.json -o np4.json \
    --pass $NR
check "--pass wins" test "$(value moved_points np4.json)" -gt 0
refuse 1 "options.pass: expected true or false" "\"pass\": 1 refused" \
    sh -c "sed 's/^{\$/{ \"options\": {\"pass\": 1},/' p.json |
           \"$BIN\" clean - -o np5.json"

# ---- progress -----------------------------------------------------------
expect 0 "progress fd" "$BIN" clean p.json -o pr.json --progress-fd 3 $CL \
    3>prog.txt
check "progress lines were written" test -s prog.txt
check "progress lines are well formed" \
    eval '! grep -v -E "^progress [a-z_]+ [0-9]+(\.[0-9]+)?\$" prog.txt'

# ---- bad inputs: exit 1, the place named --------------------------------
printf '{"points": [[0,0,0],[1,0,0] [0,1,0]]}' > syn.json
printf '{"points": [[0,0,0],[1,0],[0,1,0],[0,0,1]]}' > shape.json
printf '{"points": [[0,0,0],[1,0,0],[0,"a",0],[0,0,1]]}' > nan.json
printf '{"points": [[0,0,0],[1,0,0],[0,1,0],[0,0,1e999]]}' > inf.json
P4='"points": [[0,0,0],[1,0,0],[0,1,0],[0,0,1]]'
printf '{%s, "options": {"foo": 1}}' "$P4" > opt.json
printf '{%s, "options": {"max_impact": "big"}}' "$P4" > opttype.json
printf '{%s, "options": {"max_impact": 0.7}}' "$P4" > optrange.json
printf '{"points": [[0,0,0],[1,0,0],[0,1,0]]}' > three.json
printf '{"points": [[0,0,0],[1,0,0],[0,1,0],[1,1,0],[2,5,0]]}' > flat.json
printf '{"points": [[0,0,0],[1,1,1],[2,2,2],[3,3,3],[5,5,5]]}' > line.json
printf '{"points": [[0,0,0],[1,0,0],[0,1,0],[0,0,1],[1,0,0]]}' > dup.json
printf '{"points": [[0.1,0.1,0.1],[0.6,0.2,0.3],[0.2,0.7,0.4],'\
'[0.3,0.3,0.8],[1.5,0.5,0.5]], "periodic": true}' > outside.json
printf '{"points": [[0.1,0.1,0.1],[0.6,0.2,0.3],[0.2,0.7,0.4],'\
'[0.3,0.3,0.8],[0.7,0.6,0.5]], "periodic": true}' > sparse.json
printf '3 3 0 0\n0 0 0 0\n1 1 0 0\n3 0 1 0\n' > badidx.node
head -c 3000 /dev/urandom > junk.json 2>/dev/null || printf '\001\002' \
    > junk.json
for cmd in clean validate; do
    refuse 1 "cannot open" "$cmd missing file" "$BIN" $cmd nope.json
    refuse 1 "malformed JSON at byte 28" "$cmd malformed" "$BIN" $cmd syn.json
    refuse 1 "points[1] has 2 coordinates, expected 3" "$cmd shape" \
        "$BIN" $cmd shape.json
    refuse 1 "points[2][1]: not a number" "$cmd non-number" \
        "$BIN" $cmd nan.json
    refuse 1 "points[3][2] = 1e999: not a finite number" "$cmd 1e999" \
        "$BIN" $cmd inf.json
    refuse 1 "options.foo: unknown option" "$cmd unknown option" \
        "$BIN" $cmd opt.json
    refuse 1 "options.max_impact: expected a number" "$cmd option type" \
        "$BIN" $cmd opttype.json
    refuse 1 "options.max_impact = " "$cmd option range" \
        "$BIN" $cmd optrange.json
    refuse 1 "desliver: three.json: " "$cmd 3 points" "$BIN" $cmd three.json
    refuse 1 "desliver: flat.json: " "$cmd coplanar" "$BIN" $cmd flat.json
    refuse 1 "desliver: line.json: " "$cmd collinear" "$BIN" $cmd line.json
    refuse 1 "points[1]" "$cmd duplicates" "$BIN" $cmd dup.json
    refuse 1 "points[4][0]" "$cmd outside the box" "$BIN" $cmd outside.json
    refuse 1 "line 4: point index 3, expected 2" "$cmd bad .node" \
        "$BIN" $cmd badidx.node
    refuse 1 "desliver: junk.json: " "$cmd junk" "$BIN" $cmd junk.json
done
refuse 1 "desliver: sparse.json: " "clean too sparse periodic" \
    "$BIN" clean sparse.json -q
cp m.json x.vtu
refuse 1 "desliver: x.vtu: " "stats .vtu that is JSON" "$BIN" stats x.vtu
refuse 1 "cannot open" "stats missing .ele" sh -c \
    "cp m.node lone.node && \"$BIN\" stats lone.node"
refuse 1 "malformed JSON" "stats malformed" "$BIN" stats syn.json
refuse 1 "cannot create" "clean to a missing directory" \
    "$BIN" clean p.json -o nodir/m.json $CL
if [ -w /dev/full ]; then
    refuse 1 "write failed" "gen to a full disk" sh -c \
        "\"$BIN\" gen grid 1000 > /dev/full"
fi
rm -f half.json
"$BIN" clean dup.json -o half.json -q 2>/dev/null
check "no output file after a failure" test ! -e half.json
check "no temporary files left" eval '! ls | grep -q "\.tmp\."'

# ---- usage errors: exit 2 -----------------------------------------------
expect 2 "no arguments" "$BIN"
expect 0 "--help" "$BIN" --help
refuse 2 "unknown command" "unknown command" "$BIN" frobnicate
refuse 2 "needs an input" "clean without input" "$BIN" clean
refuse 2 "unknown option '--foo'" "clean unknown flag" \
    "$BIN" clean p.json --foo
refuse 2 "--max-impact abc: expected a finite number" "bad flag value" \
    "$BIN" clean p.json --max-impact abc
refuse 2 "--max-impact 0.7: must be" "flag out of range" \
    "$BIN" clean p.json --max-impact 0.7
refuse 2 "--max-impact needs a value" "flag without value" \
    "$BIN" clean p.json --max-impact
refuse 2 "--threads -1" "negative threads" "$BIN" clean p.json --threads -1
refuse 2 "--seed -5" "negative seed" "$BIN" clean p.json --seed -5
refuse 2 "--peel takes no value" "flag with a value" \
    "$BIN" clean p.json --peel=1
refuse 2 "unknown output format" "unknown output extension" \
    "$BIN" clean p.json -o m.txt
refuse 2 "not an open file descriptor" "closed progress fd" \
    "$BIN" clean p.json --progress-fd 97
refuse 2 "unexpected argument" "two inputs" "$BIN" clean p.json p2.json
refuse 2 "desliver: gen: " "gen unknown kind" "$BIN" gen hexagonal 100
refuse 2 "N = abc" "gen bad count" "$BIN" gen grid abc
refuse 2 "N = 0" "gen zero count" "$BIN" gen grid 0
refuse 2 "needs a kind and a count" "gen without count" "$BIN" gen grid
refuse 2 "desliver: gen: " "gen negative jitter" \
    "$BIN" gen jittered 100 --jitter -1
refuse 2 "unknown option" "gen unknown flag" "$BIN" gen grid 100 --fast
refuse 2 "needs a mesh file" "stats without file" "$BIN" stats
refuse 2 "unknown option" "stats unknown flag" "$BIN" stats m.json --csv
refuse 2 "unexpected argument" "validate two inputs" \
    "$BIN" validate p.json p2.json
check "usage errors print the usage" grep -q '^usage: ' "$T/err"

echo "test_cli: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
