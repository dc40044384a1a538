#!/bin/sh
# bench/bench_http.sh: the service under load (issue 3's figures).
#  1. Two workers busy with 100k-point jobs: latency of 1000 sequential
#     GET /healthz (curl's time_total, so the client's own process start is
#     not counted): p50, p99, max.
#  2. 200 jobs of 1k points from 8 concurrent clients (25 each) while the
#     queue is small: every answer is 202, or 503 with Retry-After (then the
#     client retries); at the end every accepted job must have succeeded.
# Usage: sh bench/bench_http.sh [DESLIVER]   (default build/bin/desliver)
set -u
BIN=${1:-build/bin/desliver}
tmp=$(mktemp -d)
trap 'kill $pid 2>/dev/null; cat "$tmp/log" >&2; rm -rf "$tmp"' EXIT
"$BIN" serve --listen 127.0.0.1:0 --workers 2 --queue 16 \
    --spool "$tmp/spool" >"$tmp/log" 2>&1 &
pid=$!
for _ in $(seq 50); do
    port=$(sed -n 's/^listening on 127.0.0.1:\([0-9]*\).*/\1/p' "$tmp/log")
    [ -n "$port" ] && break
    sleep 0.1
done
url=http://127.0.0.1:$port
"$BIN" gen jittered 100000 --periodic --seed 1 -o "$tmp/big.json"
"$BIN" gen poisson 1000 --periodic --seed 2 -o "$tmp/small.json"
# keep both workers busy: two big jobs with a generous target
for s in 1 2; do
    sed "s/^{/{\"options\": {\"seed\": $s, \"time_limit\": 120},/" \
        "$tmp/big.json" >"$tmp/big$s.json"
    curl -s -o /dev/null -H 'Content-Type: application/json' \
        --data-binary @"$tmp/big$s.json" "$url/v1/jobs"
done
sleep 2
running=$(curl -s "$url/metrics" | sed -n 's/^desliver_jobs{state="running"} //p')
echo "running jobs during the healthz probe: ${running:-?}"
: >"$tmp/lat"
for _ in $(seq 1000); do
    curl -s -o /dev/null -w '%{time_total}\n' "$url/healthz" >>"$tmp/lat"
done
sort -n "$tmp/lat" | awk '{ v[NR] = $1 } END {
    printf "healthz: %d requests, p50 %.2f ms, p99 %.2f ms, max %.2f ms\n",
        NR, 1000 * v[int(NR * 0.50)], 1000 * v[int(NR * 0.99)], 1000 * v[NR] }'
running=$(curl -s "$url/metrics" | sed -n 's/^desliver_jobs{state="running"} //p')
echo "running jobs after the probe: ${running:-?}"
# 200 small jobs from 8 clients
client() {
    trap - EXIT # a background subshell must not run the cleanup
    n=0
    while [ $n -lt 25 ]; do
        code=$(curl -s -o "$tmp/r.$1.$n" -D "$tmp/h.$1.$n" -w '%{http_code}' \
            -H 'Content-Type: application/json' \
            --data-binary @"$tmp/small.json" "$url/v1/jobs")
        echo "$code" >>"$tmp/codes.$1"
        if [ "$code" = 202 ]; then
            sed -n 's/.*"id": *"\([0-9a-f]*\)".*/\1/p' "$tmp/r.$1.$n" |
                head -n 1 >>"$tmp/ids.$1"
            n=$((n + 1))
        elif [ "$code" = 503 ] && grep -qi '^retry-after:' "$tmp/h.$1.$n"; then
            sleep 1
        else
            echo "client $1: unexpected $code"; n=$((n + 1))
        fi
    done
}
t0=$(date +%s)
pids=""
for c in 1 2 3 4 5 6 7 8; do client $c & pids="$pids $!"; done
wait $pids
cat "$tmp"/ids.* >"$tmp/ids"
accepted=$(wc -l <"$tmp/ids")
n503=$(cat "$tmp"/codes.* | grep -c '^503$')
other=$(cat "$tmp"/codes.* | grep -vc -e '^202$' -e '^503$')
# wait for every accepted job to finish
ok=0; failed=0
for id in $(cat "$tmp/ids"); do
    for _ in $(seq 600); do
        st=$(curl -s "$url/v1/jobs/$id" | sed -n 's/.*"state": *"\([a-z]*\)".*/\1/p' | head -n 1)
        case $st in succeeded|failed|canceled) break ;; esac
        sleep 0.5
    done
    if [ "$st" = succeeded ]; then ok=$((ok + 1)); else failed=$((failed + 1)); fi
done
t1=$(date +%s)
echo "small jobs: $accepted accepted (202), $n503 answers 503 with Retry-After (retried), $other other answers; $ok succeeded, $failed not; $((t1 - t0)) s"
