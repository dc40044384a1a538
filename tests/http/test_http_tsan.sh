#!/bin/sh
# tests/http/test_http_tsan.sh: the daemon built with ThreadSanitizer
# (DL_BIN_TSAN, default build-tsan/bin/desliver, made by `make test`)
# under the HTTP cases that exercise its threads: parked requests resumed
# by the pool and the wait registry, concurrent clients, cancels, a
# crashing worker, the drain. The workers run the normal binary (DL_BIN):
# what is checked here is the daemon. Any ThreadSanitizer report fails
# the suite. Without the TSan binary the suite reports nothing (0 tests).
T_NAME=test_http_tsan
: "${DL_BIN_TSAN:=build-tsan/bin/desliver}"
if [ ! -x "$DL_BIN_TSAN" ]; then
    echo "$T_NAME: $DL_BIN_TSAN not built (make test builds it); skipped"
    echo "$T_NAME: 0 passed, 0 failed"
    exit 0
fi
. tests/http/lib.inc
need curl jq
case $DL_BIN_TSAN in /*) ;; *) DL_BIN_TSAN=$(pwd)/$DL_BIN_TSAN ;; esac
T_DAEMON=$DL_BIN_TSAN
T_EXTRA="--worker-bin $DL_BIN"
TSAN_OPTIONS="halt_on_error=0 second_deadlock_stack=1 ${TSAN_OPTIONS:-}"
export TSAN_OPTIONS
. tests/http/cases.inc

tsan_clean() {
    if grep -q 'ThreadSanitizer' "$1"; then
        grep -A 30 'WARNING: ThreadSanitizer' "$1" | head -n 60 >&2
        return 1
    fi
    return 0
}

start_daemon tsan --workers 2 --max-body 2M --job-time-limit 120
section t_service
t_service
section t_roundtrip
t_roundtrip
section t_wait
t_wait
JOBS_SO_FAR=$(ls "$D_SPOOL/jobs" | wc -l)
section t_errors
t_errors
section t_crash
t_crash
section t_cancel
t_cancel
stop_daemon "$D_PID"
check "exit 0 after SIGTERM" eq "$T_RC" 0
check "no ThreadSanitizer report (main)" tsan_clean "$D_LOG"
section t_concurrent
HTTP_JOBS_PER_CLIENT=${HTTP_JOBS_PER_CLIENT:-20}
t_concurrent
check "no ThreadSanitizer report (busy)" tsan_clean "$D_LOG"
section t_drain
t_drain
check "no ThreadSanitizer report (drain)" tsan_clean "$D_LOG"
section end
finish
