#!/usr/bin/env bash
# vsncal report's history section (issue 18): the calibration-NNNN.yaml that
# vsncal track wrote (camera 3 of paper8 bumped by 0.5 deg and 5 mm at
# trigger 100, recovered: two generations) are shown beside the calibration
# they started from (one row each: generation, t_realtime_us, the changed
# cameras and their move), or from the folder --calib-dir names; a report of
# a generation marks its row; a calibration alone has no history section.
set -u
BIN=${VSN_BIN:-build/asan/bin}
REL=${VSN_RELEASE_BIN:-$BIN}  # simulator and tracker on the release binaries when there are
[ -x "$REL/vsnsim" ] && [ -x "$REL/vsncal" ] || REL=$BIN
. "${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}/tests/tap_lib.sh" report_history
# check NAME "SHELL TEXT": the text evaluated (tap_lib.sh's check takes a command)
check() { if eval "$2"; then ok "$1"; else notok "$1"; fi; }
# The history section's text, tags removed, one table row per line.
history() { sed -n '/<section id="history">/,/<\/section>/p' "$1" | sed 's/<\/tr>/\n/g; s/<[^>]*>/ /g' | tr -s " "; }

"$REL/vsnsim" --preset paper8 --rigid-body 5 --frames 900 --noise 0.2 --bump 3:100:0.5:5 \
  --log "$T/bump.lcmlog" --out "$T/ds" --quiet >"$T/sim.txt" 2>&1
mkdir -p "$T/gen" "$T/alone"
cp "$T/ds/calibration.yaml" "$T/alone/"
"$REL/vsncal" track --calib "$T/ds/calibration.yaml" --log "$T/bump.lcmlog" --quiet &&
  "$REL/vsncal" track --calib "$T/ds/calibration.yaml" --log "$T/bump.lcmlog" --calib-dir "$T/gen" \
    --quiet
n=$(ls "$T/ds" | grep -c '^calibration-[0-9]*\.yaml$')
check "vsncal track wrote $n generations beside the calibration and in --calib-dir" \
  "[ $n -ge 2 ] && [ -s '$T/gen/calibration-0002.yaml' ]"

"$BIN/vsncal" report "$T/ds/calibration.yaml" -o "$T/beside.html" --quiet
check "report exits 0" "[ $? -eq 0 ]"
history "$T/beside.html" | grep 'calibration-0' | tr -s ' ' | sed 's/^/# /'
check "history section, linked from the top" \
  "grep -q '<section id=\"history\">' '$T/beside.html' && grep -q 'href=\"#history\"' '$T/beside.html'"
check "one row per generation ($n)" "[ \$(history '$T/beside.html' | grep -c 'calibration-0') -eq $n ]"
g1=$(grep '^t_realtime_us:' "$T/ds/calibration-0001.yaml" | awk '{printf "%.0f", $2}')
check "row 1: generation 1, its t_realtime_us ($g1), cam3 changed" \
  "history '$T/beside.html' | grep 'calibration-0001.yaml' | grep -q ' 1 $g1 .* cam3 cam3 '"
# The first move is against calibration.yaml: about the bump's 0.5 deg.
deg=$(history "$T/beside.html" | grep 'calibration-0001.yaml' | sed 's/.*cam3 cam3 \([0-9.]*\).*/\1/')
check "row 1: cam3 moved ${deg:-?} deg against calibration.yaml (bump 0.5)" \
  "awk -v d='${deg:-0}' 'BEGIN { exit !(d > 0.4 && d < 0.6) }'"
check "a calibration alone: no history section" \
  "'$BIN/vsncal' report '$T/alone/calibration.yaml' -o '$T/alone.html' --quiet &&
   ! grep -q 'id=\"history\"' '$T/alone.html'"
"$BIN/vsncal" report "$T/alone/calibration.yaml" --calib-dir "$T/gen" -o "$T/dir.html" --quiet
check "--calib-dir: the generations there" \
  "[ \$(history '$T/dir.html' | grep -c 'calibration-0') -eq 2 ]"
"$BIN/vsncal" report "$T/ds/calibration-0002.yaml" -o "$T/g2.html" --quiet
check "a report of a generation marks its row" \
  "history '$T/g2.html' | grep 'calibration-0002.yaml' | grep -q 'this report'"
"$BIN/vsncal" report "$T/alone/calibration.yaml" --calib-dir "$T/none" -o "$T/x.html" 2>"$T/err"
rc=$?
check "--calib-dir of no folder: exit 2, one line naming it, nothing written" \
  "[ $rc -eq 2 ] && grep -q -- '--calib-dir $T/none: not a folder' '$T/err' && [ ! -e '$T/x.html' ]"
exit $fail
