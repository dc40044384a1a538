# lib.inc: helpers of the HTTP suites (sourced by tests/http/*.sh; not a
# suite itself). POSIX sh + curl + jq. Each suite starts real daemons on
# free ports (--listen 127.0.0.1:0) with spools in a temporary directory,
# and ends with finish, which prints "NAME: N passed, N failed".
# Environment: DL_BIN, the desliver binary (build/bin/desliver); T_DAEMON,
# the binary that serves (default DL_BIN; the TSan suite sets it), with
# T_EXTRA added to its flags.

: "${DL_BIN:=build/bin/desliver}"
case $DL_BIN in /*) ;; *) DL_BIN=$(pwd)/$DL_BIN ;; esac
: "${T_DAEMON:=$DL_BIN}"
: "${T_EXTRA:=}"
T_PASS=0
T_FAIL=0
T_PIDS=""
T_WORK=$(mktemp -d "${TMPDIR:-/tmp}/desliver-http.XXXXXX")
OPENAPI=api/openapi.yaml

pass() { T_PASS=$((T_PASS + 1)); }

# section NAME: prints the time since the previous section (to stderr).
T_T0=$(date +%s)
section() {
    t_now=$(date +%s)
    echo "-- $1 (+$((t_now - T_T0)) s)" >&2
    T_T0=$t_now
}
fail() { T_FAIL=$((T_FAIL + 1)); echo "FAIL: $*" >&2; }

# check DESCRIPTION COMMAND...: one test.
check() {
    t_desc=$1
    shift
    if "$@"; then pass; else fail "$t_desc"; fi
}

eq() {
    [ "$1" = "$2" ] && return 0
    echo "    expected '$2', got '$1'" >&2
    return 1
}

contains() {
    case $1 in *"$2"*) return 0 ;; esac
    echo "    '$2' not in: $(printf '%s' "$1" | head -c 400)" >&2
    return 1
}

lacks() {
    case $1 in *"$2"*) echo "    '$2' in: $1" >&2; return 1 ;; esac
    return 0
}

# matches STRING EXTENDED-REGEX
matches() {
    printf '%s\n' "$1" | grep -Eq -- "$2" && return 0
    echo "    '$1' does not match /$2/" >&2
    return 1
}

ge() {
    [ "$1" -ge "$2" ] 2>/dev/null && return 0
    echo "    expected >= $2, got '$1'" >&2
    return 1
}

# need TOOL...: the suite cannot run without them.
need() {
    for t in "$@"; do
        command -v "$t" >/dev/null 2>&1 && continue
        echo "$T_NAME: needs $t (Debian package: $t); make deps installs it" >&2
        fail "missing $t"
        finish
    done
}

# start_daemon NAME [FLAGS...]: starts `desliver serve`; sets D_PID, D_URL,
# D_SPOOL (kept across restarts of the same NAME), D_LOG.
start_daemon() {
    t_name=$1
    shift
    D_SPOOL=$T_WORK/$t_name.spool
    D_LOG=$T_WORK/$t_name.log
    t_out=$T_WORK/$t_name.out
    : >"$t_out"
    # shellcheck disable=SC2086
    "$T_DAEMON" serve --listen 127.0.0.1:0 --spool "$D_SPOOL" \
        --openapi "$OPENAPI" $T_EXTRA "$@" >"$t_out" 2>>"$D_LOG" &
    D_PID=$!
    T_PIDS="$T_PIDS $D_PID"
    t_port=""
    t_i=0
    while [ $t_i -lt 300 ] && [ -z "$t_port" ]; do
        t_port=$(sed -n 's/^listening on 127\.0\.0\.1:\([0-9][0-9]*\)$/\1/p' \
                 "$t_out")
        [ -n "$t_port" ] || sleep 0.05
        t_i=$((t_i + 1))
    done
    if [ -z "$t_port" ]; then
        fail "daemon $t_name did not start: $(tail -n 5 "$D_LOG")"
        finish
    fi
    D_URL=http://127.0.0.1:$t_port
}

# stop_daemon PID [SIGNAL]: signals it (TERM) and reaps it; T_RC is its
# exit status.
stop_daemon() {
    kill "-${2:-TERM}" "$1" 2>/dev/null
    wait "$1" 2>/dev/null
    T_RC=$?
    t_rest=""
    for p in $T_PIDS; do [ "$p" = "$1" ] || t_rest="$t_rest $p"; done
    T_PIDS=$t_rest
}

finish() {
    for p in $T_PIDS; do kill -KILL "$p" 2>/dev/null; done
    if [ "${T_KEEP:-0}" = 1 ]; then
        echo "$T_NAME: kept $T_WORK" >&2
    else
        rm -rf "$T_WORK"
    fi
    echo "$T_NAME: $T_PASS passed, $T_FAIL failed"
    [ "$T_FAIL" -eq 0 ]
    exit
}

# req METHOD URL [CURL ARGS...]: one request; R_CODE is the status, the
# body and headers are in $T_WORK/body and $T_WORK/hdr.
req() {
    t_m=$1
    t_u=$2
    shift 2
    if [ "$t_m" = HEAD ]; then set -- -I "$@"; else set -- -X "$t_m" "$@"; fi
    R_CODE=$(curl -s -o "$T_WORK/body" -D "$T_WORK/hdr" -w '%{http_code}' \
             --max-time 120 "$@" "$t_u")
}

# hdr NAME: a response header of the last req.
hdr() {
    grep -i "^$1:" "$T_WORK/hdr" | head -n 1 | sed 's/^[^:]*: *//' |
        tr -d '\r'
}

body() { cat "$T_WORK/body"; }
jbody() { jq -r "$1" "$T_WORK/body" 2>/dev/null; }

# example NAME: a request example of api/openapi.yaml (kept on one line).
example() {
    sed -n "s/^ *value: \(.*\) # example: $1\$/\1/p" "$OPENAPI" |
        sed "s/^'\(.*\)'\$/\1/"
}

# submit FILE [QUERY]: POSTs a file; S_ID is the job id (from Location),
# R_CODE the status. (Not for $(...): the variables would stay there.)
submit() {
    req POST "$D_URL/v1/jobs${2:-}" --data-binary "@$1" \
        -H 'Content-Type: application/json'
    S_ID=$(hdr Location | sed -n 's|^/v1/jobs/\([0-9a-f]*\)$|\1|p')
}

# state ID: the job's state now; wait_final ID [S]: long-polls until final.
state() { curl -s "$D_URL/v1/jobs/$1" | jq -r .state; }
wait_final() {
    t_s=""
    t_i=0
    while [ $t_i -lt 20 ]; do
        t_s=$(curl -s --max-time 100 "$D_URL/v1/jobs/$1?wait=${2:-60}" |
              jq -r .state)
        case $t_s in succeeded|failed|canceled) break ;; esac
        t_i=$((t_i + 1))
    done
    echo "$t_s"
}

# wait_running ID: until the job runs with a worker pid; prints the pid.
wait_running() {
    t_i=0
    while [ $t_i -lt 400 ]; do
        t_pid=$(curl -s "$D_URL/v1/jobs/$1" |
                jq -r 'select(.state == "running") | .worker_pid // empty')
        if [ -n "$t_pid" ] && [ "$t_pid" != 0 ]; then
            echo "$t_pid"
            return 0
        fi
        sleep 0.05
        t_i=$((t_i + 1))
    done
    return 1
}

# Comparable form of a result: without the lines that legitimately differ
# between two runs (wall-clock timings, threads used).
strip_run() { grep -v -e '"timings"' -e '"threads"' "$1"; }
