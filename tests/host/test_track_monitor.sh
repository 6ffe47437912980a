#!/usr/bin/env bash
# vsncal track's calibration monitor from the command line (issue 18):
# vsnsim --bump moves camera 3 of paper8 by 0.5 deg and 5 mm at trigger 300;
# track flags it (ok -> suspect -> bumped -> recovering -> ok), writes the
# status CSV and calibration-NNNN.yaml (never over an old one), publishes
# vsn.calib_status_t; the new calibration is right: on a log where camera 3
# is moved from the start it tracks with no alarm, the old one flags cam3.
set -u
BIN=${VSN_BIN:-build/asan/bin}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fails=0
ok() { echo "ok - $1"; }
bad() { echo "not ok - $1"; fails=$((fails + 1)); }
check() { if eval "$2"; then ok "$1"; else bad "$1"; fi; }

"$BIN/vsnsim" --preset paper8 --rigid-body 5 --frames 1000 --noise 0.2 --bump 3:300:0.5:5 \
  --log "$T/bump.lcmlog" --out "$T/ds" --quiet >"$T/sim.txt" 2>&1
check "vsnsim --bump writes the log and the moved camera's true pose" \
  "[ -s '$T/bump.lcmlog' ] && grep -q '^300,3,' '$T/ds/camera_poses.csv'"

"$BIN/vsncal" track --calib "$T/ds/calibration.yaml" --log "$T/bump.lcmlog" \
  --status-csv "$T/status.csv" --publish-url "file://$T/out.lcmlog?mode=w" >"$T/out.txt" 2>&1
rc=$?
cat "$T/out.txt" | sed 's/^/# /'
check "track exits 0" "[ $rc -eq 0 ]"
check "status CSV header" \
  "head -1 '$T/status.csv' | grep -qx 't_realtime_us,camera,state,rms_px,offset_px,correction_deg,correction_mm'"
secs=$(tail -n +2 "$T/status.csv" | cut -d, -f1 | sort -u | wc -l)
rows=$(($(wc -l <"$T/status.csv") - 1))
check "one row per camera and second ($rows rows, $secs seconds)" "[ $rows -eq $((8 * secs)) ] && [ $secs -ge 8 ]"
for s in 'ok -> suspect' 'suspect -> bumped' 'bumped -> recovering' 'recovering -> ok'; do
  check "summary history: cam3 $s" "grep -q 'cam3 $s' '$T/out.txt'"
done
check "no other camera flagged" "! grep -q 'cam[0-24-7] ok -> suspect' '$T/out.txt'"
check "status CSV: cam3 leaves ok and ends ok" \
  "grep ',3,' '$T/status.csv' | grep -qv ',3,ok,' && tail -8 '$T/status.csv' | grep -q ',3,ok,'"
check "status CSV: the correction is about 0.5 deg and 5 mm" \
  "tail -8 '$T/status.csv' | awk -F, '\$2 == 3 && \$6 > 0.4 && \$6 < 0.6 && \$7 > 3 && \$7 < 7 { f = 1 } END { exit !f }'"
check "calibration-0001.yaml written with generation, t_realtime_us, changed_cameras" \
  "grep -q '^generation: 1' '$T/ds/calibration-0001.yaml' && grep -q '^t_realtime_us:' '$T/ds/calibration-0001.yaml' &&
   awk '/^changed_cameras:/ { f = 1; next } f && /^ *- *3 *$/ { ok = 1 } f && /^[a-z]/ { f = 0 }
        END { exit !ok }' '$T/ds/calibration-0001.yaml'"
check "vsn.calib_status_t published on VSN_CALIB_STATUS" "grep -qa VSN_CALIB_STATUS '$T/out.lcmlog'"
last=$(ls "$T/ds" | grep '^calibration-[0-9]*\.yaml$' | sort | tail -1)
echo "# newest: $last"

# The new calibration against a log with camera 3 moved from the start.
"$BIN/vsnsim" --preset paper8 --rigid-body 5 --frames 600 --noise 0.2 --bump 3:0:0.5:5 \
  --log "$T/moved.lcmlog" --quiet >/dev/null 2>&1
"$BIN/vsncal" track --calib "$T/ds/$last" --log "$T/moved.lcmlog" --calib-dir "$T/new" >"$T/o2.txt" 2>&1
check "track reads $last (exit 0)" "[ $? -eq 0 ]"
check "... and with it nothing is flagged" "grep -q ' 0 state changes, 0 new calibration files' '$T/o2.txt'"
mkdir -p "$T/old"
"$BIN/vsncal" track --calib "$T/ds/calibration.yaml" --log "$T/moved.lcmlog" --calib-dir "$T/old" \
  >"$T/o3.txt" 2>&1
check "the old calibration on that log: cam3 flagged, written to --calib-dir" \
  "grep -q 'cam3 ok -> suspect' '$T/o3.txt' && [ -s '$T/old/calibration-0001.yaml' ]"

# Never over an old file: a second run goes on numbering.
cp "$T/ds/calibration-0001.yaml" "$T/keep.yaml"
n0=$(ls "$T/ds" | grep -c '^calibration-[0-9]*\.yaml$')
"$BIN/vsncal" track --calib "$T/ds/calibration.yaml" --log "$T/bump.lcmlog" --quiet >/dev/null 2>&1
n1=$(ls "$T/ds" | grep -c '^calibration-[0-9]*\.yaml$')
check "a second run adds files ($n0 -> $n1), calibration-0001.yaml unchanged" \
  "[ $n1 -gt $n0 ] && cmp -s '$T/keep.yaml' '$T/ds/calibration-0001.yaml'"

# ---- bad input ----
"$BIN/vsncal" track --calib "$T/ds/calibration.yaml" --log "$T/bump.lcmlog" --no-monitor \
  --status-csv "$T/x.csv" >"$T/e.txt" 2>&1
check "--no-monitor with --status-csv: exit 2, no CSV" "[ $? -eq 2 ] && [ ! -e '$T/x.csv' ]"
: >"$T/plain_file"
"$BIN/vsncal" track --calib "$T/ds/calibration.yaml" --log "$T/bump.lcmlog" \
  --calib-dir "$T/plain_file/sub" >"$T/e.txt" 2>&1
check "--calib-dir under a plain file: exit 1 at start, names the folder" \
  "[ $? -eq 1 ] && grep -q 'calib-dir .*plain_file' '$T/e.txt' && ! grep -q 'frames' '$T/e.txt'"
check "... a missing --calib-dir was created ($T/new)" "[ -d '$T/new' ]"
"$BIN/vsnsim" --preset paper8 --rigid-body 5 --frames 10 --bump 3:x:0.5:5 --log "$T/x.lcmlog" \
  >"$T/e.txt" 2>&1
check "bad --bump: exit 2, names the value, no log" \
  "[ $? -eq 2 ] && grep -q \"3:x:0.5:5\" '$T/e.txt' && [ ! -e '$T/x.lcmlog' ]"
"$BIN/vsnsim" --preset paper8 --rigid-body 5 --frames 10 --drift 9:0.05 --log "$T/x.lcmlog" \
  >"$T/e.txt" 2>&1
check "--drift of a camera the scene lacks: exit 2" "[ $? -eq 2 ] && [ ! -e '$T/x.lcmlog' ]"

[ $fails -eq 0 ]
