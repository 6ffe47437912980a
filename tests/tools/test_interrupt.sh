#!/usr/bin/env bash
# Ctrl-C and reused folders: vsnsim and vsncal calibrate interrupted (SIGINT)
# mid-run print "interrupted, nothing written", exit 130 and leave nothing
# (no dataset folder, no log, no staging folder, no calibration file);
# vsnsim --out onto a non-empty folder is refused without --force, and with
# it replaces the dataset's files (a stale camera file goes) and keeps others.
set -u
BIN=${VSN_BIN:?VSN_BIN not set}
. "${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}/tests/tap_lib.sh" interrupt
# interrupt SECONDS CMD...: runs CMD, sends SIGINT after SECONDS; its status.
# (A background job starts with SIGINT ignored until the program installs its
# handler: SECONDS must cover the start-up, loading the shared libraries.)
interrupt() {
  local after=$1
  shift
  "$@" >"$T/out" 2>"$T/err" &
  local pid=$!
  sleep "$after"
  kill -INT "$pid" 2>/dev/null
  wait "$pid"
}

# ---- vsnsim: a long simulation interrupted ----
interrupt 1.5 "$BIN/vsnsim" --preset "paper8:frames=400000" --out "$T/big" --log "$T/big.lcm" --quiet
rc=$?
cat "$T/err"
check "vsnsim interrupted: exit 130" [ "$rc" -eq 130 ]
check "... says so" grep -q "^vsnsim: interrupted, nothing written$" "$T/err"
check "... leaves nothing (no folder, log or staging)" bash -c "[ -z \"\$(ls -A '$T' | grep -v -e '^out$' -e '^err$')\" ]"

# ---- vsnsim --out onto a non-empty folder ----
"$BIN/vsnsim" --preset "ring:cameras=4,frames=100" --out "$T/ds" --quiet
check "vsnsim writes a dataset" [ -s "$T/ds/blobs.csv" ]
touch "$T/ds/cameras/cam6.yaml" "$T/ds/notes.txt"
"$BIN/vsnsim" --preset "ring:cameras=5,frames=100" --out "$T/ds" --quiet 2>"$T/err"
rc=$?
cat "$T/err"
check "onto a non-empty folder: exit 1, says so" \
  bash -c "[ $rc -eq 1 ] && grep -q 'ds is not empty (blobs.csv, cameras, notes.txt, triangle.csv, triangle.yaml, truth, ...): give --force' '$T/err'"
check "... the old dataset untouched" bash -c "[ -e '$T/ds/cameras/cam6.yaml' ] && [ ! -e '$T/ds/cameras/cam4.yaml' ]"
"$BIN/vsnsim" --preset "ring:cameras=5,frames=100" --out "$T/ds" --quiet --force
check "--force: exit 0" [ $? -eq 0 ]
check "--force: the new cameras, no stale cam6.yaml, notes.txt kept, no staging" \
  bash -c "[ -s '$T/ds/cameras/cam4.yaml' ] && [ ! -e '$T/ds/cameras/cam6.yaml' ] && [ -e '$T/ds/notes.txt' ] && ! ls -d '$T'/*.partial.* 2>/dev/null"

# ---- vsncal calibrate interrupted ----
"$BIN/vsnsim" --preset "paper8:frames=6000" --out "$T/p8" --quiet
interrupt 1.5 "$BIN/vsncal" calibrate "$T/p8" -o "$T/p8/calibration.yaml"
rc=$?
cat "$T/err"
check "calibrate interrupted: exit 130" [ "$rc" -eq 130 ]
check "... says so" grep -q "^vsncal calibrate: interrupted, nothing written$" "$T/err"
check "... no calibration file" bash -c "! ls '$T/p8' | grep -q calibration"
exit $fail
