#!/usr/bin/env bash
# vsncal calibrate refuses or flags what the user typed wrong, through the
# real binaries: a wand.yaml whose AB:BC ratio the data contradict (stop,
# nothing written), a camera file with a mistyped focal length (that camera
# FAILs with the file named, exit 3), one 3 % off (calibrated, that camera
# warned: exit 0, verdict usable), a clean scene (exit 0, no warning, good).
set -u
BIN=${VSN_BIN:-build/asan/bin}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fails=0
ok() { echo "ok - $1"; }
bad() { echo "not ok - $1"; fails=$((fails + 1)); }
check() { if eval "$2"; then ok "$1"; else bad "$1"; fi; }

"$BIN/vsnsim" --preset "paper8:frames=1500" --seed 2 --out "$T/ds" --quiet >/dev/null 2>&1 ||
  { bad "vsnsim makes the scene"; exit 1; }

# ---- clean: exit 0, no warning ----
"$BIN/vsncal" calibrate "$T/ds" -o "$T/cal.yaml" >"$T/clean.txt" 2>&1
rc=$?
check "clean scene exits 0" "[ $rc -eq 0 ]"
check "clean scene: no warning, no FAIL" "! grep -q 'warning\|FAIL' '$T/clean.txt'"

# ---- wand.yaml says 0.25 + 0.40 where the wand is 0.20 + 0.40 ----
cp -r "$T/ds" "$T/wand"
printf '%%YAML:1.0\n---\nL_AB: 0.25\nL_BC: 0.4\n' >"$T/wand/wand.yaml"
"$BIN/vsncal" calibrate "$T/wand" -o "$T/wand.yaml" >"$T/wand.txt" 2>&1
rc=$?
check "wrong wand ratio exits 1" "[ $rc -eq 1 ]"
check "wrong wand ratio names the observed and the typed ratio" \
  "grep -q 'observed AB:BC = 0.5[0-9], wand.yaml says 0.6[0-9]: check wand.yaml' '$T/wand.txt'"
check "wrong wand ratio writes nothing" "[ ! -e '$T/wand.yaml' ]"

# ---- cam2's focal length typed 830 instead of 756 ----
cp -r "$T/ds" "$T/focal"
sed -i 's/data: \[ 7.5610875199999998e+02/data: [ 8.3e+02/; s/       7.5586523999999997e+02/       8.3e+02/' \
  "$T/focal/cameras/cam2.yaml"
check "the camera file was changed" "grep -q '8.3e+02' '$T/focal/cameras/cam2.yaml'"
"$BIN/vsncal" calibrate "$T/focal" -o "$T/focal.yaml" >"$T/focal.txt" 2>&1
rc=$?
check "mistyped focal length exits 3" "[ $rc -eq 3 ]"
check "mistyped focal length: cam2 FAILs and its file is named" \
  "grep -q 'cam2 FAIL: .*cameras/cam2.yaml' '$T/focal.txt'"
check "mistyped focal length: no other camera flagged" \
  "[ \$(grep -c 'FAIL\|warning' '$T/focal.txt') -eq 1 ]"

# ---- cam2's focal length 3 % off (778.8 instead of 756.1): calibrated, but warned ----
cp -r "$T/ds" "$T/focal3"
sed -i 's/data: \[ 7.5610875199999998e+02/data: [ 7.788e+02/; s/       7.5586523999999997e+02/       7.785e+02/' \
  "$T/focal3/cameras/cam2.yaml"
check "the camera file was changed (3 %)" "grep -q '7.788e+02' '$T/focal3/cameras/cam2.yaml'"
"$BIN/vsncal" calibrate "$T/focal3" -o "$T/focal3.yaml" >"$T/focal3.txt" 2>&1
rc=$?
check "focal length 3 % off: exit 0 (usable)" "[ $rc -eq 0 ]"
check "focal length 3 % off: cam2 warned, its file named" \
  "grep -q 'cam2 warning: RMS .*re-check its intrinsics (cameras/cam2.yaml)' '$T/focal3.txt'"
check "focal length 3 % off: no other camera flagged" \
  "[ \$(grep -c 'FAIL\|warning' '$T/focal3.txt') -eq 1 ]"
check "focal length 3 % off: verdict usable" "grep -q '^verdict: usable (7 of 8 cameras pass)' '$T/focal3.txt'"
check "clean scene: verdict good" "grep -q '^verdict: good (8 of 8 cameras pass)' '$T/clean.txt'"

echo "tests: $fails failed"
[ $fails -eq 0 ]
