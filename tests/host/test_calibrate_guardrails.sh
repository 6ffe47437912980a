#!/usr/bin/env bash
# vsncal calibrate refuses or flags what the user typed wrong, through the
# real binaries: a wand.yaml whose AB:BC ratio the data contradict (stop,
# nothing written), a camera file with a mistyped focal length (that camera
# FAILs with the file named, exit 3), a clean scene (exit 0, no warning).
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

echo "tests: $fails failed"
[ $fails -eq 0 ]
