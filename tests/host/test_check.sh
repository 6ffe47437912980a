#!/usr/bin/env bash
# vsncal check through the binary (host/lib/calib/dataset_check.h): on a clean
# simulated chain (only neighbours overlap) its numbers equal those counted
# here from blobs.csv and those vsnsim prints from its truth; then one fault
# at a time: a duplicate row (a warning, the camera-frame loses its exact
# blob count), a stale camera file, a gap in the camera numbers and a stray
# file (warnings), a camera without a camera file and a blob outside its image
# (problems, counted), a wrong wand ratio (a problem); calibrate prints the
# check's warnings first.
set -u
BIN=${VSN_BIN:?VSN_BIN not set}
. "${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}/tests/tap_lib.sh" check

"$BIN/vsnsim" --preset "chain:cameras=4,frames=600,clean=1" --seed 5 --out "$T/ch" >"$T/sim.out"
check "vsnsim chain of 4" [ $? -eq 0 ]

# ---- a clean dataset: exit 0 and the expected numbers ----
"$BIN/vsncal" check "$T/ch" >"$T/out" 2>"$T/err"
rc=$?
cat "$T/out"
check "clean: exit 0" [ "$rc" -eq 0 ]
check "clean: ok, no warning" grep -q "^check: ok, 0 warning(s)$" "$T/out"
rows=$(($(wc -l <"$T/ch/blobs.csv") - 1))
check "clean: blobs.csv rows counted ($rows)" grep -q "^blobs.csv: $rows rows of 4 camera(s)$" "$T/out"
frames=$(awk -F, 'NR > 1 {f[$1] = 1} END {print length(f)}' "$T/ch/blobs.csv")
check "clean: frames counted ($frames)" grep -q "^frames: $frames numbered " "$T/out"
for c in 0 1 2 3; do
  three=$(awk -F, -v c=$c 'NR > 1 && $2 == c {n[$1]++} END {k = 0; for (f in n) k += n[f] == 3; print k}' \
    "$T/ch/blobs.csv")
  full=$(awk -v c=$c '$1 == "camera" && $2 == c ":" {print $3}' "$T/sim.out")
  check "clean: cam$c: $three frames with 3 blobs, $full whole wand (vsnsim's count)" \
    grep -q "^  cam$c: $three / $full$" "$T/out"
done
# Shared whole-wand frames per pair: vsnsim's list, 0 for the pairs it omits.
pairs=$(sed -n 's/^pairs (common full-wand frames): //p' "$T/sim.out")
for a in 0 1 2 3; do
  row="  cam$a:"
  for b in 0 1 2 3; do
    if [ $a -eq $b ]; then
      row="$row     -"
      continue
    fi
    lo=$((a < b ? a : b)) hi=$((a < b ? b : a))
    n=$(echo "$pairs" | tr ',' '\n' | awk -v p="$lo-$hi" '$1 == p {print $2}')
    row="$row $(printf '%5d' "${n:-0}")"
  done
  check "clean: cam$a's shared frames = vsnsim's" grep -qxF -- "$row" "$T/out"
done
check "clean: 3 of 6 pairs have enough" grep -q "^pairs: 3 of 6 share >= 30 whole-wand frames" "$T/out"
ratio=$(sed -n 's/.*observed AB:BC (short:long) = \([0-9.]*\) in the images.*/\1/p' "$T/out")
check "clean: observed ratio $ratio within 0.03 of wand.yaml's 0.50" \
  awk -v r="$ratio" 'BEGIN {exit !(r != "" && r > 0.47 && r < 0.53)}'

# ---- a duplicate row: a warning naming the camera; its frame loses the exact count ----
cp -r "$T/ch" "$T/dup"
# a row of a cam1 frame with exactly the wand's 3 blobs
dup=$(awk -F, 'NR == FNR {if (FNR > 1 && $2 == 1) n[$1]++; next}
  FNR > 1 && $2 == 1 && n[$1] == 3 {print; exit}' "$T/ch/blobs.csv" "$T/ch/blobs.csv")
echo "$dup" >>"$T/dup/blobs.csv"
"$BIN/vsncal" check "$T/dup" >"$T/out" 2>&1
rc=$?
cat "$T/out"
check "duplicate row: exit 0 (a warning)" [ "$rc" -eq 0 ]
check "... named with its camera" \
  grep -q "^warning: blobs.csv: 1 duplicate row(s) (the same frame, camera, u, v twice: cam1 1)" "$T/out"
three=$(awk -F, 'NR > 1 && $2 == 1 {n[$1]++} END {k = 0; for (f in n) k += n[f] == 3; print k}' \
  "$T/ch/blobs.csv")
check "... cam1 has one frame with exactly 3 blobs less" grep -q "^  cam1: $((three - 1)) / " "$T/out"

# ---- stale files: a camera file of no camera in blobs.csv, a gap, a stray file ----
cp -r "$T/ch" "$T/stale"
cp "$T/ch/cameras/cam0.yaml" "$T/stale/cameras/cam4.yaml"
cp "$T/ch/cameras/cam0.yaml" "$T/stale/cameras/cam6.yaml"
echo old >"$T/stale/old_triangle.csv"
"$BIN/vsncal" check "$T/stale" >"$T/out" 2>&1
rc=$?
cat "$T/out"
check "stale files: exit 0 (warnings)" [ "$rc" -eq 0 ]
check "... cam4.yaml: no row in blobs.csv" \
  grep -q "^warning: cameras/cam4.yaml: camera 4 has no row in blobs.csv" "$T/out"
check "... cam6.yaml: not read (cam5.yaml missing)" \
  grep -q "^warning: cameras/cam6.yaml is not read: the camera files stop at cam4.yaml (cam5.yaml is missing" "$T/out"
check "... the stray file named" grep -q "^warning: stale files (.*): old_triangle.csv$" "$T/out"
check "... 3 warnings" grep -q "^check: ok, 3 warning(s)$" "$T/out"

# ---- a camera without a camera file: a problem, its rows counted ----
cp -r "$T/ch" "$T/nocam"
rm "$T/nocam/cameras/cam3.yaml"
n3=$(awk -F, 'NR > 1 && $2 == 3' "$T/ch/blobs.csv" | wc -l)
"$BIN/vsncal" check "$T/nocam" >"$T/out" 2>&1
rc=$?
cat "$T/out"
check "camera without a camera file: exit 1" [ "$rc" -eq 1 ]
check "... PROBLEM with its $n3 rows" grep -q "^PROBLEM: blobs.csv: $n3 rows of camera 3, which has no camera file (cameras/cam3.yaml)" "$T/out"
check "... 1 problem" grep -q "^check: 1 problem(s) stop a calibration" "$T/out"

# ---- an unreadable camera file: the problem names it, no numbering warnings ----
cp -r "$T/ch" "$T/badcam"
echo "garbage: [" >"$T/badcam/cameras/cam1.yaml"
"$BIN/vsncal" check "$T/badcam" >"$T/out" 2>&1
rc=$?
cat "$T/out"
check "unreadable cam1.yaml: exit 1" [ "$rc" -eq 1 ]
check "... PROBLEM naming cameras/cam1.yaml" grep -q "^PROBLEM: .*/cameras/cam1.yaml: " "$T/out"
check "... no camera file called missing or not read" bash -c "! grep -q 'is not read\|is missing' '$T/out'"

# ---- a blob outside its image ----
cp -r "$T/ch" "$T/outside"
awk -F, -v OFS=, 'NR > 1 && $2 == 2 && !done {$3 = 700.5; done = 1} {print}' "$T/ch/blobs.csv" \
  >"$T/outside/blobs.csv"
"$BIN/vsncal" check "$T/outside" >"$T/out" 2>&1
rc=$?
cat "$T/out"
check "a blob outside the image: exit 1" [ "$rc" -eq 1 ]
check "... PROBLEM naming the camera and its image" \
  grep -q "^PROBLEM: cam2: 1 blobs outside its 640x480 image (first: frame [0-9]* at (700.5, " "$T/out"

# ---- a wrong wand ratio (the demo's 0.20/0.40 wand typed as 0.25/0.40) ----
cp -r "$T/ch" "$T/wand"
printf '%%YAML:1.0\n---\nL_AB: 0.25\nL_BC: 0.40\n' >"$T/wand/wand.yaml"
"$BIN/vsncal" check "$T/wand" --quiet >"$T/out" 2>&1
rc=$?
cat "$T/out"
check "wrong wand ratio: exit 1" [ "$rc" -eq 1 ]
check "... observed against wand.yaml" \
  grep -q "^PROBLEM: observed AB:BC (short:long) = 0.5[0-9] in the images (median of [0-9]* views), wand.yaml says 0.62: check wand.yaml" "$T/out"
check "... --quiet prints only problems, warnings and the closing line" \
  [ "$(grep -cv '^PROBLEM: \|^warning: \|^check: ' "$T/out")" -eq 0 ]

# ---- usage ----
"$BIN/vsncal" check >/dev/null 2>&1
check "no folder: exit 2" [ $? -eq 2 ]
"$BIN/vsncal" check "$T/none" >"$T/out" 2>&1
check "a missing folder: exit 1" [ $? -eq 1 ]
check "... names the camera folder" grep -q "^PROBLEM: $T/none/cameras: no camera files" "$T/out"

# ---- calibrate runs the check first and prints its warnings ----
"$BIN/vsncal" calibrate "$T/dup" -o "$T/dup.yaml" --quiet >"$T/out" 2>"$T/err"
rc=$?
cat "$T/err"
check "calibrate of the duplicate-row dataset: exit 0" [ "$rc" -eq 0 ]
check "... prints the check's warning" \
  grep -q "^vsncal check: warning: blobs.csv: 1 duplicate row(s)" "$T/err"

exit $fail
