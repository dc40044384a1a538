#!/bin/sh
# tests/http/test_http_fuzz.sh: a seeded fuzz of the HTTP surface
# (tests/fuzz/http.py) against the AddressSanitizer daemon
# (DL_BIN_ASAN, default build-asan/bin/desliver, made by `make test`; the
# plain one when it is missing). Every reply must be well formed, a 4xx
# problem+json, no 5xx but 503; the daemon must stay up, and its log must
# hold no sanitizer report. DL_FUZZ_SEED and DL_FUZZ_COUNT explore further.
T_NAME=test_http_fuzz
. tests/http/lib.inc
need python3
: "${DL_BIN_ASAN:=build-asan/bin/desliver}"
case $DL_BIN_ASAN in /*) ;; *) DL_BIN_ASAN=$(pwd)/$DL_BIN_ASAN ;; esac
[ -x "$DL_BIN_ASAN" ] && T_DAEMON=$DL_BIN_ASAN
T_EXTRA="--worker-bin $DL_BIN"

start_daemon fuzz --workers 1 --threads 1 --max-body 1M --job-time-limit 30
section fuzz
python3 -B tests/fuzz/http.py "$D_URL" "${DL_FUZZ_SEED:-20261219}" \
    "${DL_FUZZ_COUNT:-2000}" >"$T_WORK/fuzz.log" 2>&1
grep '^FAIL' "$T_WORK/fuzz.log" | head -n 20 >&2
t_line=$(grep -E '^fuzz_http: [0-9]+ passed' "$T_WORK/fuzz.log")
t_p=$(echo "$t_line" | sed -nE 's/.* ([0-9]+) passed, ([0-9]+) failed/\1/p')
t_f=$(echo "$t_line" | sed -nE 's/.* ([0-9]+) passed, ([0-9]+) failed/\2/p')
if [ -z "$t_p" ]; then
    fail "the fuzzer did not finish: $(tail -n 3 "$T_WORK/fuzz.log")"
else
    T_PASS=$((T_PASS + t_p))
    T_FAIL=$((T_FAIL + t_f))
fi
check "daemon alive after the fuzz" kill -0 "$D_PID"
check "no sanitizer report in the daemon's log" \
    sh -c "! grep -E 'Sanitizer|runtime error' '$D_LOG'"
finish
