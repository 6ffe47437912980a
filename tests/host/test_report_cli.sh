#!/usr/bin/env bash
# vsncal report through the binary: a dataset of another network (camera
# count or an image size differs) is refused (exit 1, a message naming both,
# nothing written); each camera's coverage is that of `vsncal capture` on the
# same data (wand markers only, capture's 8x6 grid; the scene has spurious
# blobs); developer panels only with --developer.
set -u
BIN=${VSN_BIN:?VSN_BIN not set}
. "${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}/tests/tap_lib.sh" report_cli

"$BIN/vsnsim" --preset "ring:cameras=5,frames=300,seed=7,spurious=0.3" --out "$T/r5" \
  --log "$T/r5.lcm" --quiet &&
  "$BIN/vsnsim" --preset "ring:cameras=4,frames=100,seed=7" --out "$T/r4" --quiet
check "two simulated networks" [ $? -eq 0 ]
"$BIN/vsncal" calibrate "$T/r5" -o "$T/cal5.yaml" --quiet
check "the 5-camera ring calibrates" [ $? -eq 0 ]

# ---- a dataset of another network ----
"$BIN/vsncal" report "$T/cal5.yaml" "$T/r4" -o "$T/foreign.html" >"$T/out" 2>"$T/err"
rc=$?
cat "$T/err"
check "4-camera dataset with a 5-camera calibration: exit 1" [ "$rc" -eq 1 ]
check "... says so" grep -q "r4: 4 cameras, $T/cal5.yaml has 5: a dataset of another network" "$T/err"
check "... writes nothing" [ ! -e "$T/foreign.html" ]
cp -r "$T/r5" "$T/r5big"
sed -i 's/^image_width: .*/image_width: 1280/; s/^image_height: .*/image_height: 960/' \
  "$T/r5big/cameras/cam2.yaml"
"$BIN/vsncal" report "$T/cal5.yaml" "$T/r5big" -o "$T/foreign.html" >"$T/out" 2>"$T/err"
rc=$?
cat "$T/err"
check "another image size: exit 1" [ "$rc" -eq 1 ]
check "... names the camera and both sizes" grep -q "cam2 is 1280x960, $T/cal5.yaml says 640x480" "$T/err"
check "... writes nothing" [ ! -e "$T/foreign.html" ]

# ---- coverage: the report's equals capture's ----
"$BIN/vsncal" report "$T/cal5.yaml" "$T/r5" -o "$T/r5.html" >/dev/null 2>"$T/err"
check "report of its own dataset: exit 0" [ $? -eq 0 ]
"$BIN/vsncal" capture --log "$T/r5.lcm" --cameras "$T/r5" --wand "$T/r5/wand.yaml" \
  -o "$T/cap" >"$T/cap.out" 2>&1
check "capture of the same log: exit 0" [ $? -eq 0 ]
cap=$(awk '/^ cam +frames/ {t = 1; next} t && /^ +[0-9]+ +[0-9]+ +[0-9]+ +[0-9]+%/ {printf "%s ", $4} t && /^$/ {t = 0}' "$T/cap.out")
rep=$(grep -o 'coverage [0-9]*% of 48 cells' "$T/r5.html" | awk '{printf "%s ", $2}')
echo "# coverage per camera: capture $cap, report $rep"
check "report coverage = capture coverage, per camera" [ -n "$cap" ] && [ "$cap" = "$rep" ]
check "report counts the spurious blobs apart" grep -q "blobs, [0-9]* of them wand markers in" "$T/r5.html"

# ---- developer material only on request ----
check "no noise sweep or k-means++ rings by default" bash -c "! grep -qE 'k-means|id=\"sweep\"' '$T/r5.html'"
"$BIN/vsncal" report "$T/cal5.yaml" "$T/r5" -o "$T/dev.html" --developer >/dev/null 2>&1
check "--developer: both" bash -c "grep -q 'k-means++' '$T/dev.html' && grep -q 'id=\"sweep\"' '$T/dev.html'"
exit $fail
