#!/usr/bin/env bash
# vsncal track --refine-continuously from the command line (issue 18): on a
# paper8 log with cameras 2 and 5 drifting at 0.05 deg/min (vsnsim --drift),
# the sliding-window bundle adjustment runs (its windows in the summary), no
# camera that does not drift is flagged, and the flag needs the monitor.
set -u
BIN=${VSN_BIN:-build/asan/bin}
. "${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}/tests/tap_lib.sh" track_refine
# check NAME "SHELL TEXT": the text evaluated (tap_lib.sh's check takes a command)
check() { if eval "$2"; then ok "$1"; else notok "$1"; fi; }

"$BIN/vsnsim" --preset paper8 --rigid-body 5 --frames 1000 --noise 0.2 --drift 2:0.05 --drift 5:0.05 \
  --log "$T/drift.lcmlog" --out "$T/ds" --quiet >"$T/sim.txt" 2>&1
check "vsnsim --drift writes the log" "[ -s '$T/drift.lcmlog' ]"
"$BIN/vsncal" track --calib "$T/ds/calibration.yaml" --log "$T/drift.lcmlog" --refine-continuously \
  --calib-dir "$T/cd" >"$T/out.txt" 2>&1
rc=$?
sed 's/^/# /' "$T/out.txt"
check "track --refine-continuously exits 0" "[ $rc -eq 0 ]"
n=$(sed -n 's/^refinement: \([0-9]*\) windows solved.*/\1/p' "$T/out.txt")
check "the summary counts the windows solved (${n:-none}, a job every 2 s of 10 s)" "[ '${n:-0}' -ge 3 ]"
check "no camera that does not drift is flagged" "! grep -q 'cam[013467] ok -> suspect' '$T/out.txt'"
"$BIN/vsncal" track --calib "$T/ds/calibration.yaml" --log "$T/drift.lcmlog" --no-monitor \
  --refine-continuously >"$T/e.txt" 2>&1
check "--refine-continuously with --no-monitor: exit 2" "[ $? -eq 2 ] && grep -q 'refine-continuously' '$T/e.txt'"
exit $fail
