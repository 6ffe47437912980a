#!/usr/bin/env bash
# The calibration monitor's false alarms over a long run without a bump
# (issue 18; run by `make soak`, not by make test): SOAK_SECONDS (default 600)
# of paper8 tracking at 100 Hz, a 5-marker body, 0.2 px noise, SOAK_SPURIOUS (1)
# spurious blobs per camera-frame, the preset's lost observations (0.5 % of the
# markers) and lost camera frames (0.2 %), through the release vsnsim and
# vsncal track (the monitor on, and --refine-continuously). The threshold is
# set for 1e-3 false alarms per camera-hour (vsncal track's default): the
# expected count is printed beside the measured one, and the run fails on
# any alarm (at 8 cameras x 10 minutes the chance of one is ~1e-3).
set -u
BIN=${VSN_BIN:-build/bin}
SECONDS_SIM=${SOAK_SECONDS:-600}
SPURIOUS=${SOAK_SPURIOUS:-1}  # spurious blobs per camera-frame
. "${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}/tests/tap_lib.sh" soak_calib_monitor
frames=$((SECONDS_SIM * 100))
start=$(date +%s)
"$BIN/vsnsim" --preset paper8 --rigid-body 5 --frames "$frames" --noise 0.2 --spurious "$SPURIOUS" --seed 5 \
  --log "$T/soak.lcmlog" --out "$T/ds" --quiet >"$T/sim.txt" 2>&1
check "vsnsim writes $SECONDS_SIM s of tracking" test -s "$T/soak.lcmlog"
for mode in monitor refine; do
  extra=()
  [ "$mode" = refine ] && extra=(--refine-continuously)
  mkdir -p "$T/cd_$mode"
  "$BIN/vsncal" track --calib "$T/ds/calibration.yaml" --log "$T/soak.lcmlog" "${extra[@]}" \
    --calib-dir "$T/cd_$mode" --status-csv "$T/status_$mode.csv" >"$T/$mode.txt" 2>&1
  rc=$?
  grep -E '^(track|calibration|refinement):' "$T/$mode.txt" | sed "s/^/# $mode: /"
  alarms=$(grep -Ec '^  cam[0-9]+ ok -> suspect' "$T/$mode.txt")
  corrections=$(grep -Ec '^  cam[0-9]+ refined at' "$T/$mode.txt")
  cams=$(awk -F, 'NR > 1 {print $2}' "$T/status_$mode.csv" | sort -u | wc -l)
  expected=$(awk -v c="$cams" -v s="$SECONDS_SIM" 'BEGIN{printf "%.2g", 1e-3 * c * s / 3600}')
  echo "# $mode: $alarms false alarms (ok -> suspect) in $cams cameras x $SECONDS_SIM s;" \
    "designed 1e-3 per camera-hour, expected $expected; $corrections refinement corrections"
  check "$mode: track exits 0" test "$rc" -eq 0
  check "$mode: no false alarm ($alarms)" test "$alarms" -eq 0
done
echo "# soak: $(($(date +%s) - start)) s wall"
exit $fail
