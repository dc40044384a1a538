# cases.inc: the test cases of the HTTP suites (sourced after lib.inc by
# test_http.sh, which runs them all, and test_http_tsan.sh, which runs a
# part against the ThreadSanitizer build). Each t_* function expects a
# running daemon in D_URL unless it starts its own.

# A slow job (a few seconds of engine time) for the tests that need a job
# caught running.
"$DL_BIN" gen poisson 20000 --seed 3 -o "$T_WORK/slow.json" 2>/dev/null
# A periodic set big enough for the engine's guarantee (no slivers left).
"$DL_BIN" gen jittered 1000 --periodic --seed 5 -o "$T_WORK/periodic.json" \
    2>/dev/null
example bounded >"$T_WORK/small.json"
example quick >"$T_WORK/quick.json"
example malformed >"$T_WORK/malformed.json"
example invalid >"$T_WORK/invalid.json"
example bad-option >"$T_WORK/bad-option.json"
check "openapi examples extracted" test -s "$T_WORK/small.json" \
    -a -s "$T_WORK/malformed.json" -a -s "$T_WORK/slow.json"

xml_ok() {
    if command -v xmllint >/dev/null 2>&1; then
        xmllint --noout "$1"
    else
        head -c 300 "$1" | grep -q '<'
    fi
}

# ---- the service endpoints ----
t_service() {
    req GET "$D_URL/healthz"
    check "healthz 200" eq "$R_CODE" 200
    check "healthz body" eq "$(jbody .status)" ok
    check "Link to the source" eq "$(hdr Link)" '</v1/source>; rel="source"'
    req HEAD "$D_URL/healthz"
    check "HEAD healthz 200" eq "$R_CODE" 200
    req GET "$D_URL/readyz"
    check "readyz 200" eq "$R_CODE" 200
    req GET "$D_URL/v1/openapi.yaml"
    check "openapi served" eq "$R_CODE" 200
    check "openapi content" contains "$(body)" "openapi: 3.1"
    req GET "$D_URL/v1/source"
    check "source 200" eq "$R_CODE" 200
    check "source says AGPL" eq "$(jbody .license)" AGPL-3.0-or-later
}

# ---- submit, poll, fetch; equal to the CLI ----
t_roundtrip() {
    submit "$T_WORK/periodic.json"; id=$S_ID
    check "202 on submit" eq "$R_CODE" 202
    check "Location names a 128-bit id" matches "$id" '^[0-9a-f]{32}$'
    check "status in the body" matches "$(jbody .state)" '^(queued|running)$'
    check "final state succeeded" eq "$(wait_final "$id")" succeeded
    req GET "$D_URL/v1/jobs/$id/result"
    check "result 200" eq "$R_CODE" 200
    check "result is JSON" eq "$(hdr Content-Type)" application/json
    cp "$T_WORK/body" "$T_WORK/server.json"
    "$DL_BIN" clean "$T_WORK/periodic.json" -o "$T_WORK/cli.json" --quiet
    strip_run "$T_WORK/server.json" >"$T_WORK/a"
    strip_run "$T_WORK/cli.json" >"$T_WORK/b"
    check "result byte-identical to the CLI's (timings aside)" \
        cmp -s "$T_WORK/a" "$T_WORK/b"
    check "sliver-free: no tet below 5 degrees" \
        eq "$(jq '.quality.after.below["5"]' "$T_WORK/server.json")" 0
    check "better than before" eq "$(jq '.quality.after.min_dihedral.min >
        .quality.before.min_dihedral.min' "$T_WORK/server.json")" true
    n=$(jq '.points | length' "$T_WORK/server.json")
    check "every point back" eq "$n" "$(jq '.points | length' \
        "$T_WORK/periodic.json")"
    req GET "$D_URL/v1/jobs/$id/report"
    check "report 200" eq "$R_CODE" 200
    check "report has quality, no arrays" eq \
        "$(jbody '(.quality.before.tets > 0) and (.points == null)')" true
    check "report equals the result's quality" eq \
        "$(jq -S -c .quality "$T_WORK/body")" \
        "$(jq -S -c .quality "$T_WORK/server.json")"
    req GET "$D_URL/v1/jobs/$id/report.svg"
    check "report.svg 200" eq "$R_CODE" 200
    check "svg type" eq "$(hdr Content-Type)" image/svg+xml
    cp "$T_WORK/body" "$T_WORK/report.svg"
    check "svg is well-formed XML" xml_ok "$T_WORK/report.svg"
    check "svg has both series" eq \
        "$(grep -c -e 'class="before"' -e 'class="after"' \
           "$T_WORK/report.svg")" 6
    req GET "$D_URL/v1/jobs/$id/result?format=vtu"
    check "vtu 200" eq "$R_CODE" 200
    cp "$T_WORK/body" "$T_WORK/r.vtu"
    check "vtu is XML" xml_ok "$T_WORK/r.vtu"
    check "vtu is VTK" contains "$(head -c 400 "$T_WORK/r.vtu")" VTKFile
    req GET "$D_URL/v1/jobs/$id/result?format=node"
    check "node 200" eq "$R_CODE" 200
    check "node header: the points, in 3D" matches \
        "$(grep -v '^#' "$T_WORK/body" | head -n 1)" "^ *$n +3"
    req GET "$D_URL/v1/jobs/$id/result?format=ele"
    check "ele 200" eq "$R_CODE" 200
    req GET "$D_URL/v1/jobs/$id/result?format=xyz"
    check "unknown format 400" eq "$R_CODE" 400
    ROUND_ID=$id
}

# ---- ?wait and Prefer: wait ----
t_wait() {
    req POST "$D_URL/v1/jobs?wait=60" --data-binary "@$T_WORK/small.json"
    check "?wait: 200 with the result" eq "$R_CODE" 200
    check "?wait: the mesh" eq "$(jbody '.points | length')" 27
    check "?wait: Location too" matches "$(hdr Location)" \
        '^/v1/jobs/[0-9a-f]{32}$'
    req POST "$D_URL/v1/jobs" -H 'Prefer: wait=60' \
        --data-binary "@$T_WORK/small.json"
    check "Prefer: wait=60 gives 200" eq "$R_CODE" 200
    req POST "$D_URL/v1/jobs?wait=0.2" --data-binary "@$T_WORK/slow.json"
    check "?wait too short: 202" eq "$R_CODE" 202
    slow=$(hdr Location | sed 's|.*/||')
    req GET "$D_URL/v1/jobs/$slow?wait=0.3"
    check "GET ?wait returns the status" matches "$(jbody .state)" \
        '^(queued|running)$'
    req DELETE "$D_URL/v1/jobs/$slow"
    req POST "$D_URL/v1/jobs?wait=soon" --data-binary "@$T_WORK/small.json"
    check "malformed wait 400" eq "$R_CODE" 400
    req GET "$D_URL/v1/jobs?limit=1"
    check "list 200" eq "$R_CODE" 200
    check "list paged" eq "$(jbody '.jobs | length')" 1
    check "oldest first" eq "$(jbody '.jobs[0].id')" "$ROUND_ID"
    next=$(jbody .next)
    check "next page link" matches "$next" \
        '^/v1/jobs\?after=[0-9a-f]{32}&limit=1$'
    req GET "$D_URL$next"
    check "next page" matches "$(jbody '.jobs[0].id')" '^[0-9a-f]{32}$'
    check "next page is the second job" eq \
        "$(jbody '.jobs[0].id != "'"$ROUND_ID"'"')" true
    req GET "$D_URL/v1/jobs?limit=0"
    check "limit 0: 400" eq "$R_CODE" 400
}

# ---- errors ----
t_errors() {
    req POST "$D_URL/v1/jobs" --data-binary "@$T_WORK/malformed.json"
    check "malformed: 400" eq "$R_CODE" 400
    check "problem+json" eq "$(hdr Content-Type)" application/problem+json
    check "400 names the byte offset" eq "$(jbody .offset)" 28
    check "400 detail" contains "$(jbody .detail)" "byte 28"
    check "problem fields" eq "$(jbody '[.type, .title, .status, .instance]
        | map(. != null) | all')" true
    req POST "$D_URL/v1/jobs" --data-binary "@$T_WORK/invalid.json"
    check "invalid: 422" eq "$R_CODE" 422
    check "422 names the JSON path" eq "$(jbody .path)" "points[1]"
    req POST "$D_URL/v1/jobs" --data-binary "@$T_WORK/bad-option.json"
    check "bad option: 422" eq "$R_CODE" 422
    check "422 names the option" contains "$(jbody .detail)" max_impact
    printf '%s' '{"points": [[0,0,0],[1,0,0],[0,1,0],[0,0,1]],' \
        ' "options": {"colour": 1}}' >"$T_WORK/unknown.json"
    req POST "$D_URL/v1/jobs" --data-binary "@$T_WORK/unknown.json"
    check "unknown option: 422" eq "$R_CODE" 422
    printf '%s' '{"points": [[0,0,0],[1,0,0],[0,1,0],[0,0,1]],' \
        ' "options": {"pass": 1}}' >"$T_WORK/pass.json"
    req POST "$D_URL/v1/jobs" --data-binary "@$T_WORK/pass.json"
    check "pass: 1 refused: 422" eq "$R_CODE" 422
    check "422 names pass" contains "$(jbody .detail)" "options.pass"
    req POST "$D_URL/v1/jobs" --data-binary ''
    check "empty body: 400" eq "$R_CODE" 400
    head -c 3000000 /dev/zero | tr '\0' ' ' >"$T_WORK/big.json"
    req POST "$D_URL/v1/jobs" --data-binary "@$T_WORK/big.json"
    check "over --max-body: 413" eq "$R_CODE" 413
    req POST "$D_URL/v1/jobs" -H 'Transfer-Encoding: chunked' \
        --data-binary "@$T_WORK/big.json"
    check "chunked over --max-body: 413" eq "$R_CODE" 413
    req POST "$D_URL/v1/jobs" -H 'Content-Type: text/plain' \
        --data-binary "@$T_WORK/small.json"
    check "text/plain: 415" eq "$R_CODE" 415
    req POST "$D_URL/v1/jobs" \
        -H 'Content-Type: application/json; charset=utf-8' \
        --data-binary "@$T_WORK/invalid.json"
    check "json with charset passes the type check" eq "$R_CODE" 422
    req GET "$D_URL/nope"
    check "unknown route 404" eq "$R_CODE" 404
    req GET "$D_URL/v1/jobs/0123456789abcdef0123456789abcdef"
    check "unknown job 404" eq "$R_CODE" 404
    req GET "$D_URL/v1/jobs/..%2F..%2Fetc"
    check "bad id 404" eq "$R_CODE" 404
    req PUT "$D_URL/v1/jobs"
    check "PUT: 405" eq "$R_CODE" 405
    check "405 Allow" eq "$(hdr Allow)" "GET, HEAD, POST"
    req POST "$D_URL/v1/jobs/$ROUND_ID"
    check "POST on a job: 405" eq "$R_CODE" 405
    check "405 Allow on a job" eq "$(hdr Allow)" "GET, HEAD, DELETE"
    n=$(ls "$D_SPOOL/jobs" | wc -l)
    check "no bad request became a job" eq "$n" "$JOBS_SO_FAR"
}

# ---- a crash, the time limit, cancel ----
t_crash() {
    submit "$T_WORK/slow.json"; a=$S_ID
    pid=$(wait_running "$a")
    check "slow job running with a worker pid" test -n "$pid"
    submit "$T_WORK/small.json"; b=$S_ID
    kill -SEGV "$pid"
    check "crashed job failed" eq "$(wait_final "$a")" failed
    req GET "$D_URL/v1/jobs/$a"
    check "crash error type" eq "$(jbody .error.type)" \
        urn:desliver:problem:worker-crashed
    check "crash error detail" contains "$(jbody .error.detail)" \
        "signal 11 (SIGSEGV)"
    check "the next job still succeeds" eq "$(wait_final "$b")" succeeded
    req GET "$D_URL/v1/jobs/$a/result"
    check "no result for a failed job: 409" eq "$R_CODE" 409
    req GET "$D_URL/healthz"
    check "daemon alive after the crash" eq "$R_CODE" 200
}

t_cancel() {
    # Two workers: a and c run, b waits.
    submit "$T_WORK/slow.json"; a=$S_ID
    submit "$T_WORK/slow.json"; c=$S_ID
    submit "$T_WORK/slow.json"; b=$S_ID
    pid=$(wait_running "$a")
    wait_running "$c" >/dev/null
    check "queued behind a running job" eq "$(state "$b")" queued
    req DELETE "$D_URL/v1/jobs/$b"
    check "cancel queued: 200" eq "$R_CODE" 200
    check "canceled" eq "$(jbody .state)" canceled
    req DELETE "$D_URL/v1/jobs/$a"
    check "cancel running: 200" eq "$R_CODE" 200
    check "running job canceled" eq "$(state "$a")" canceled
    check "the other job still runs" eq "$(state "$c")" running
    req DELETE "$D_URL/v1/jobs/$c"
    sleep 0.3
    check "its worker is gone" sh -c "! kill -0 $pid 2>/dev/null"
    req DELETE "$D_URL/v1/jobs/$a"
    check "delete finished: 204" eq "$R_CODE" 204
    req GET "$D_URL/v1/jobs/$a"
    check "deleted: 404" eq "$R_CODE" 404
    check "its files are gone" test ! -e "$D_SPOOL/jobs/$a"
}

t_time_limit() {
    start_daemon limit --workers 1 --job-time-limit 1
    submit "$T_WORK/slow.json"; a=$S_ID
    check "over the time limit: failed" eq "$(wait_final "$a")" failed
    req GET "$D_URL/v1/jobs/$a"
    check "time-limit type" eq "$(jbody .error.type)" \
        urn:desliver:problem:time-limit
    check "time-limit detail" eq "$(jbody .error.detail)" \
        "time limit of 1 s exceeded"
    stop_daemon "$D_PID"
}

t_memory_limit() {
    start_daemon memory --workers 1 --job-memory-limit 20M
    submit "$T_WORK/slow.json"; a=$S_ID
    check "over the memory limit: failed" eq "$(wait_final "$a")" failed
    req GET "$D_URL/v1/jobs/$a"
    check "memory-limit type" eq "$(jbody .error.type)" \
        urn:desliver:problem:memory-limit
    check "memory-limit detail" contains "$(jbody .error.detail)" \
        "memory limit of 20971520 bytes exceeded"
    check "no spool path in the detail" lacks "$(jbody .error.detail)" \
        spool
    stop_daemon "$D_PID"
}

# ---- the queue limit ----
t_queue_full() {
    start_daemon full --workers 1 --queue 1
    submit "$T_WORK/slow.json"; a=$S_ID
    wait_running "$a" >/dev/null
    submit "$T_WORK/small.json"; b=$S_ID
    check "one queued" eq "$R_CODE" 202
    req POST "$D_URL/v1/jobs" --data-binary "@$T_WORK/small.json"
    check "queue full: 503" eq "$R_CODE" 503
    check "Retry-After" matches "$(hdr Retry-After)" '^[0-9]+$'
    req GET "$D_URL/readyz"
    check "not ready while full" eq "$R_CODE" 503
    req DELETE "$D_URL/v1/jobs/$a"
    check "queued job then runs" eq "$(wait_final "$b")" succeeded
    stop_daemon "$D_PID"
}

# ---- auth ----
t_auth() {
    printf 's3cret-token\n' >"$T_WORK/token"
    start_daemon auth --token-file "$T_WORK/token"
    req GET "$D_URL/v1/jobs"
    check "no token: 401" eq "$R_CODE" 401
    check "WWW-Authenticate" contains "$(hdr WWW-Authenticate)" Bearer
    req GET "$D_URL/v1/jobs" -H 'Authorization: Bearer s3cret-tokem'
    check "wrong token: 401" eq "$R_CODE" 401
    req GET "$D_URL/v1/jobs" -H 'Authorization: Bearer s3cret-token-and-more'
    check "longer token: 401" eq "$R_CODE" 401
    req POST "$D_URL/v1/jobs?wait=60" -H 'Authorization: Bearer s3cret-token' \
        --data-binary "@$T_WORK/small.json"
    check "right token: job done" eq "$R_CODE" 200
    req GET "$D_URL/v1/nope"
    check "unknown /v1/ route without token: 401 (no probing)" eq "$R_CODE" 401
    req GET "$D_URL/healthz"
    check "healthz open" eq "$R_CODE" 200
    req GET "$D_URL/metrics"
    check "metrics open" eq "$R_CODE" 200
    stop_daemon "$D_PID"
}

# ---- kill -9 with jobs queued and running, restart ----
t_kill9() {
    start_daemon durable --workers 1
    submit "$T_WORK/slow.json"; a=$S_ID
    ids=""
    for i in 1 2 3; do submit "$T_WORK/small.json"; ids="$ids $S_ID"; done
    wait_running "$a" >/dev/null
    check "queued behind it" eq "$(state "${ids##* }")" queued
    stop_daemon "$D_PID" KILL
    start_daemon durable --workers 1
    req GET "$D_URL/v1/jobs/$a"
    check "running job back" matches "$(jbody .state)" '^(queued|running)$'
    for id in $ids; do
        check "queued job completes after restart" eq "$(wait_final "$id")" \
            succeeded
    done
    check "running job completes after restart" eq "$(wait_final "$a")" \
        succeeded
    req GET "$D_URL/v1/jobs/$a"
    check "it ran twice" eq "$(jbody .attempts)" 2
    stop_daemon "$D_PID"
    check "SIGTERM: exit 0" eq "$T_RC" 0
}

# ---- 8 concurrent clients x JOBS jobs, none lost ----
t_concurrent() {
    per=${HTTP_JOBS_PER_CLIENT:-100}
    [ "${DL_TEST_FAST:-0}" = 1 ] && per=10
    start_daemon busy --workers 2 --queue 2000
    clients=""
    for c in 1 2 3 4 5 6 7 8; do
        (
            i=0
            while [ $i -lt "$per" ]; do
                code=$(curl -s -o "$T_WORK/c$c.b" -D "$T_WORK/c$c.h" \
                       -w '%{http_code}' -X POST --data-binary \
                       "@$T_WORK/quick.json" "$D_URL/v1/jobs")
                if [ "$code" = 503 ]; then sleep 1; continue; fi
                if [ "$code" != 202 ]; then
                    echo "client $c: HTTP $code $(head -c 300 "$T_WORK/c$c.b")" >&2
                fi
                echo "$code $(grep -i '^Location:' "$T_WORK/c$c.h" |
                             tr -d '\r' | sed 's|.*/||')"
                i=$((i + 1))
            done >"$T_WORK/client$c"
        ) &
        clients="$clients $!"
    done
    # (a plain `wait` would wait for the daemon too)
    for c in $clients; do wait "$c"; done
    total=$(cat "$T_WORK"/client? | wc -l)
    accepted=$(grep -c '^202 [0-9a-f]\{32\}$' "$T_WORK"/client? |
               awk -F: '{s += $2} END {print s}')
    check "all $((8 * per)) submissions answered" eq "$total" $((8 * per))
    check "every submission accepted (202)" eq "$accepted" $((8 * per))
    cut -d' ' -f2 "$T_WORK"/client? | sort -u >"$T_WORK/ids"
    check "distinct ids" eq "$(wc -l <"$T_WORK/ids")" $((8 * per))
    last=$(tail -n 1 "$T_WORK/client8" | cut -d' ' -f2)
    wait_final "$last" 120 >/dev/null
    t_i=0
    while [ $t_i -lt 600 ]; do
        q=$(curl -s "$D_URL/metrics" |
            sed -n 's/^desliver_jobs{state="\(queued\|running\)"} //p' |
            awk '{s += $1} END {print s}')
        [ "$q" = 0 ] && break
        sleep 0.2
        t_i=$((t_i + 1))
    done
    curl -s "$D_URL/metrics" >"$T_WORK/metrics"
    ok=$(sed -n 's/^desliver_jobs{state="succeeded"} //p' "$T_WORK/metrics")
    check "none lost: all succeeded" eq "$ok" $((8 * per))
    check "no 5xx answered" sh -c "! grep -q 'code=\"5' $T_WORK/metrics"
    check "metrics: submitted counter" contains "$(cat "$T_WORK/metrics")" \
        "desliver_jobs_submitted_total $((8 * per))"
    check "metrics: duration histogram" contains "$(cat "$T_WORK/metrics")" \
        "desliver_job_duration_seconds_count $((8 * per))"
    check "metrics: requests by route" contains "$(cat "$T_WORK/metrics")" \
        'requests_total{route="/v1/jobs",method="POST",code="202"}'
    stop_daemon "$D_PID"
}

# ---- SIGTERM drains: the running job finishes, then exit 0 ----
t_drain() {
    start_daemon drain --workers 1 --grace 60
    submit "$T_WORK/slow.json"; a=$S_ID
    wait_running "$a" >/dev/null
    stop_daemon "$D_PID" TERM
    check "drain: exit 0" eq "$T_RC" 0
    check "drain: the running job finished" eq \
        "$(jq -r .state "$D_SPOOL/jobs/$a/status.json")" succeeded
    check "drain: its result kept" test -s "$D_SPOOL/jobs/$a/result.json"
}


# ---- retention: finished jobs are removed after --retention ----
t_retention() {
    start_daemon retain --retention 1
    req POST "$D_URL/v1/jobs?wait=60" --data-binary "@$T_WORK/quick.json"
    check "retention: job done" eq "$R_CODE" 200
    id=$(hdr Location | sed 's|.*/||')
    t_i=0
    while [ $t_i -lt 50 ] && [ -e "$D_SPOOL/jobs/$id" ]; do
        sleep 0.1
        t_i=$((t_i + 1))
    done
    req GET "$D_URL/v1/jobs/$id"
    check "retention: gone after 1 s" eq "$R_CODE" 404
    check "retention: its files too" test ! -e "$D_SPOOL/jobs/$id"
    stop_daemon "$D_PID"
}

# ---- TLS (--tls-cert, --tls-key), when openssl can make a certificate ----
t_tls() {
    if ! command -v openssl >/dev/null 2>&1; then
        echo "$T_NAME: no openssl: TLS not tested" >&2
        return
    fi
    openssl req -x509 -newkey rsa:2048 -nodes -days 1 -subj /CN=127.0.0.1 \
        -keyout "$T_WORK/key.pem" -out "$T_WORK/cert.pem" >/dev/null 2>&1
    start_daemon tls --tls-cert "$T_WORK/cert.pem" --tls-key "$T_WORK/key.pem"
    t_url=$(printf '%s' "$D_URL" | sed 's|^http:|https:|')
    req GET "$t_url/healthz" --cacert "$T_WORK/cert.pem"
    check "TLS: healthz over https" eq "$R_CODE" 200
    req POST "$t_url/v1/jobs?wait=60" --cacert "$T_WORK/cert.pem" \
        --data-binary "@$T_WORK/quick.json"
    check "TLS: a job over https" eq "$R_CODE" 200
    req GET "$D_URL/healthz"
    check "TLS: plain http refused" test "$R_CODE" != 200
    stop_daemon "$D_PID"
}

# ---- workers run the daemon's own executable, even once it is replaced
# on disk (a rebuild while the service runs) ----
t_rebuilt() {
    cp "$T_DAEMON" "$T_WORK/desliver-copy"
    t_saved=$T_DAEMON
    T_DAEMON=$T_WORK/desliver-copy
    start_daemon rebuilt
    T_DAEMON=$t_saved
    rm -f "$T_WORK/desliver-copy"
    printf '#!/bin/sh\necho "desliver: not me" >&2\nexit 3\n' \
        >"$T_WORK/desliver-copy"
    chmod +x "$T_WORK/desliver-copy"
    req POST "$D_URL/v1/jobs?wait=60" --data-binary "@$T_WORK/quick.json"
    check "binary replaced: jobs still run the daemon's build" eq "$R_CODE" 200
    stop_daemon "$D_PID"
}
