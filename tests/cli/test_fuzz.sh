#!/bin/sh
# test_fuzz.sh: a seeded mutation fuzz of the file readers
# (tests/fuzz/files.py): mutants of valid point, mesh, .vtu and .node/.ele
# files through validate, clean, stats and export must be read or refused
# with a message, never crash, hang or trip a sanitizer. The seed is fixed,
# so a failure replays; DL_FUZZ_SEED and DL_FUZZ_COUNT explore further.
# Prints "test_fuzz: N passed, N failed".
BIN=${DL_BIN:-build/bin/desliver}
tmp=$(mktemp -d)
if ! command -v python3 >/dev/null; then
    echo "python3 missing (make deps installs it)"
    echo "test_fuzz: 0 passed, 1 failed"; rm -rf "$tmp"; exit 1
fi
python3 -B "$(dirname "$0")/../fuzz/files.py" "$BIN" "$tmp" \
    "${DL_FUZZ_SEED:-20261219}" "${DL_FUZZ_COUNT:-300}" >"$tmp/log"
rc=$?
grep '^FAIL' "$tmp/log"
line=$(grep -E '^fuzz_files: [0-9]+ passed, [0-9]+ failed' "$tmp/log")
echo "test_fuzz: ${line#fuzz_files: }"
# failing mutants stay for a look
if [ $rc -eq 0 ]; then rm -rf "$tmp"; else echo "kept in $tmp"; fi
[ $rc -eq 0 ]
