#!/usr/bin/env bash
# vsncal capture / calibrate through the binary, on a simulated log: cameras
# publishing without a camera file are named (display, summary, hints) and
# the capture is not called ready; a reused dataset folder is refused without
# --force and cleared of the capture's own files with it; an output that is
# an input is refused (capture -o onto its --cameras folder, calibrate -o onto
# the dataset's blobs.csv); the floor triangle needs no --wand; a live capture
# that received nothing leaves no empty log or folder.
set -u
BIN=${VSN_BIN:?VSN_BIN not set}
. "${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}/tests/tap_lib.sh" capture_cli
CAP=("$BIN/vsncal" capture --log "$T/sim.lcm" --wand "$T/sim/wand.yaml" --min-frames 10
  --min-coverage 0.02)

"$BIN/vsnsim" --preset "ring:cameras=5,frames=120,seed=3" --out "$T/sim" --log "$T/sim.lcm" --quiet
check "simulated 5-camera ring with its log" [ $? -eq 0 ]

# ---- all camera files: ready (the control) ----
"${CAP[@]}" --cameras "$T/sim" -o "$T/all" >"$T/out" 2>&1
check "5 of 5 camera files: exit 0, READY TO CALIBRATE" grep -q "READY TO CALIBRATE" "$T/out"

# ---- camera files for 3 of 5 publishing cameras ----
mkdir -p "$T/three/cameras" && cp "$T/sim/cameras/cam"[0-2].yaml "$T/three/cameras/"
"${CAP[@]}" --cameras "$T/three" -o "$T/part" >"$T/out" 2>&1
rc=$?
grep -E "CAMERA FILE|camera file|READY|not enough" "$T/out" | sort -u | sed 's/^/# /'
check "3 of 5 camera files: exit 0 (the 3 are captured)" [ "$rc" -eq 0 ]
check "... the display names cam3, cam4" grep -q "PUBLISHING WITHOUT A CAMERA FILE: cam3, cam4" "$T/out"
check "... the summary line names them" grep -q "; publishing without a camera file: cam3, cam4" "$T/out"
check "... not READY TO CALIBRATE" bash -c "! grep -q 'READY TO CALIBRATE' '$T/out'"
check "... the hint says what to do" grep -q "cam3, cam4 publish without a camera file: add their cam<i>.yaml to --cameras" "$T/out"

# ---- a reused output folder ----
"${CAP[@]}" --cameras "$T/sim" -o "$T/part" >"$T/out" 2>"$T/err"
rc=$?
cat "$T/err"
check "capture into a non-empty folder: exit 1" [ "$rc" -eq 1 ]
check "... says why and what to do" grep -q "part is not empty (blobs.csv, cameras, wand.yaml): give --force" "$T/err"
cp "$T/sim/triangle.csv" "$T/part/" && touch "$T/part/cameras/cam6.yaml"
"${CAP[@]}" --cameras "$T/sim" -o "$T/part" --force >"$T/out" 2>&1
check "--force: exit 0" [ $? -eq 0 ]
check "--force: the stale triangle.csv and cam6.yaml are gone, cam4.yaml written" \
  bash -c "[ ! -e '$T/part/triangle.csv' ] && [ ! -e '$T/part/cameras/cam6.yaml' ] && [ -s '$T/part/cameras/cam4.yaml' ]"

# ---- output = input ----
"${CAP[@]}" --cameras "$T/part" -o "$T/part/" --force >"$T/out" 2>"$T/err"
rc=$?
cat "$T/err"
check "capture -o onto its --cameras folder: exit 1, said" \
  bash -c "[ $rc -eq 1 ] && grep -q 'is the --cameras folder' '$T/err'"
before=$(md5sum <"$T/sim/blobs.csv")
"$BIN/vsncal" calibrate "$T/sim" -o "$T/sim/./blobs.csv" >"$T/out" 2>"$T/err"
rc=$?
cat "$T/err"
check "calibrate -o DS/blobs.csv: exit 1, said, the input intact" \
  bash -c "[ $rc -eq 1 ] && grep -q 'is an input' '$T/err' && [ \"\$(md5sum <'$T/sim/blobs.csv')\" = '$before' ]"

# ---- the floor triangle without --wand ----
"$BIN/vsncal" capture --log "$T/sim.lcm" --cameras "$T/part" --triangle "$T/sim/triangle.yaml" \
  -o "$T/part" --quiet >"$T/out" 2>&1
check "triangle into the wand dataset, no --wand: exit 0" [ $? -eq 0 ]
check "... triangle.csv written, blobs.csv kept" bash -c "[ -s '$T/part/triangle.csv' ] && [ -s '$T/part/blobs.csv' ]"
"$BIN/vsncal" capture --log "$T/sim.lcm" --cameras "$T/sim" --triangle "$T/sim/triangle.yaml" \
  -o "$T/tri" --quiet >"$T/out" 2>&1
check "triangle into a new folder, no --wand: exit 0, triangle files and cameras only" \
  bash -c "[ $? -eq 0 ] && [ -s '$T/tri/triangle.csv' ] && [ -s '$T/tri/cameras/cam0.yaml' ] && [ ! -e '$T/tri/blobs.csv' ]"
"$BIN/vsncal" capture --log "$T/sim.lcm" --cameras "$T/part" --triangle "$T/sim/triangle.yaml" \
  -o "$T/part" --quiet >"$T/out" 2>"$T/err"
check "a second triangle capture without --force: exit 1" \
  bash -c "[ $? -eq 1 ] && grep -q 'already holds a triangle capture' '$T/err'"

# ---- nothing received: no empty log ----
"$BIN/vsncal" capture --lcm-url memq:// --cameras "$T/sim" --wand "$T/sim/wand.yaml" \
  -o "$T/live" --duration 0.3 --quiet >"$T/out" 2>"$T/err"
rc=$?
cat "$T/err"
check "live capture that received nothing: exit 1, no folder, no log" \
  bash -c "[ $rc -eq 1 ] && [ ! -e '$T/live' ]"
exit $fail
