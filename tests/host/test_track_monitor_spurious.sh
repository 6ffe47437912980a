#!/usr/bin/env bash
# vsncal track's calibration monitor with spurious blobs (issue 18): 11 s of
# paper8 (5-marker body, 0.2 px) at 1 spurious blob per camera-frame, the
# preset's lost observations, camera 3 bumped by 0.5 deg and 5 mm at trigger
# 1000. Spurious blobs associated to markers (beyond the 4-sigma gate) went
# into the Gaussian CUSUMs clipped at 4 sigma and fired them: cam7 went
# suspect at trigger 899 and was "recovered" by 3.5 mm. Now they go to the
# outlier test, whose H0 rate is bounded from the measured stray-blob density
# (host/lib/track/calib_monitor.h): no camera leaves ok before the bump, and
# the bump is still flagged within 10 triggers and confirmed (suspect ->
# bumped; the recovery is test_track_monitor.sh's).
set -u
BIN=${VSN_BIN:-build/asan/bin}
REL=${VSN_RELEASE_BIN:-$BIN}  # the simulator on the release binary when there is one
[ -x "$REL/vsnsim" ] || REL=$BIN
. "${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}/tests/tap_lib.sh" track_monitor_spurious
# check NAME "SHELL TEXT": the text evaluated (tap_lib.sh's check takes a command)
check() { if eval "$2"; then ok "$1"; else notok "$1"; fi; }

"$REL/vsnsim" --preset paper8 --rigid-body 5 --frames 1100 --noise 0.2 --spurious 1 --seed 5 \
  --bump 3:1000:0.5:5 --log "$T/sp.lcmlog" --out "$T/ds" --quiet >"$T/sim.txt" 2>&1
check "vsnsim writes 11 s with 1 spurious blob per camera-frame" "[ -s '$T/sp.lcmlog' ]"

mkdir -p "$T/cd"
"$BIN/vsncal" track --calib "$T/ds/calibration.yaml" --log "$T/sp.lcmlog" --calib-dir "$T/cd" \
  >"$T/out.txt" 2>&1
rc=$?
grep -E '^calibration:|^  cam[0-9]+ ' "$T/out.txt" | sed 's/^/# /'
check "track exits 0" "[ $rc -eq 0 ]"
# Alarms before the bump (trigger < 1000), and of other cameras at any time.
early=$(awk '/^  cam[0-9]+ ok -> suspect at trigger/ && $7 < 1000' "$T/out.txt" | wc -l)
others=$(grep -Ec '^  cam[0-24-7] ok -> suspect' "$T/out.txt")
echo "# false alarms: $early before the bump, $others of cameras not bumped" \
  "(designed 1e-3 per camera-hour)"
check "no camera leaves ok before the bump" "[ $early -eq 0 ]"
check "no camera but cam3 flagged" "[ $others -eq 0 ]"
delay=$(awk '/^  cam3 ok -> suspect at trigger/ { print $7 - 1000; exit }' "$T/out.txt")
echo "# cam3 detected +${delay:-none} triggers after the bump"
check "cam3 flagged within 10 triggers of the bump" "[ -n '$delay' ] && [ $delay -ge 0 ] && [ $delay -le 10 ]"
check "cam3 confirmed (suspect -> bumped)" "grep -q '^  cam3 suspect -> bumped' '$T/out.txt'"
exit $fail
