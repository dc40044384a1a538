#!/bin/sh
# tests/http/test_http.sh: the HTTP service end to end (issue 3). Starts
# real daemons (`desliver serve --listen 127.0.0.1:0`) on temporary spools
# and drives them with curl: submit / poll / fetch and the equality with
# the CLI's output, ?wait, the formats and reports, every error class,
# auth, a crashing worker, the time limit, cancel, kill -9 and restart,
# 8 concurrent clients, /metrics, the SIGTERM drain.
# Needs curl and jq (xmllint, from libxml2-utils, for the XML checks when
# present). Run from the repository root; DL_BIN names the binary.
T_NAME=test_http
. tests/http/lib.inc
need curl jq
. tests/http/cases.inc

start_daemon main --workers 2 --max-body 2M --job-time-limit 120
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
req GET "$D_URL/metrics"
check "metrics: a worker restart counted" matches \
    "$(body | sed -n 's/^desliver_worker_restarts_total //p')" '^[1-9]'
check "metrics: jobs by state" contains "$(body)" \
    'desliver_jobs{state="failed"} 1'
stop_daemon "$D_PID"
check "main daemon: exit 0" eq "$T_RC" 0
section t_time_limit
t_time_limit
section t_memory_limit
t_memory_limit
section t_queue_full
t_queue_full
section t_auth
t_auth
section t_kill9
t_kill9
section t_drain
t_drain
section t_retention
t_retention
section t_tls
t_tls
section t_rebuilt
t_rebuilt
section t_concurrent
t_concurrent
section end
finish
