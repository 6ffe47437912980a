#!/usr/bin/env bash
# The calibration.yaml and truth readers against hostile files (issue 16,
# item 4): reference_camera out of range (read out of bounds in evaluate),
# num_cameras against the cam maps, non-finite values, a non-rotation R, a
# 100000 x 100000 matrix (80 GB asked), truth R/t stored as ints or floats
# (read as doubles: garbage). Each is refused by name, exit 1, or converted.
set -u
BIN=${VSN_BIN:-build/asan/bin}
ROOT=${VSN_ROOT:-.}
ED="python3 $ROOT/tests/host/yaml_edit.py"
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fails=0
ok() { echo "ok - $1"; }
bad() { echo "not ok - $1"; fails=$((fails + 1)); }
check() { if eval "$2"; then ok "$1"; else bad "$1"; fi; }

# paper8's true calibration (rigid-body mode writes it) and its truth folder.
"$BIN/vsnsim" --preset paper8 --rigid-body 5 --frames 20 --out "$T/ds" --quiet >/dev/null 2>&1
"$BIN/vsnsim" --preset paper8:frames=20 --out "$T/p8" --quiet >/dev/null 2>&1
CAL=$T/ds/calibration.yaml
TRUTH=$T/p8/truth
"$BIN/vsncal" evaluate "$CAL" "$TRUTH" >"$T/base.out" 2>&1
check "the true calibration evaluates against its truth (exit 0)" "[ $? -eq 0 ] && grep -q 'max 0.000 mm' '$T/base.out'"

refused() {  # refused NAME WHAT PATTERN EDIT-ARGS...: evaluate must exit 1 naming PATTERN
  local name=$1 what=$2 pat=$3
  shift 3
  $ED "$CAL" "$T/$name.yaml" "$@"
  "$BIN/vsncal" evaluate "$T/$name.yaml" "$TRUTH" >"$T/$name.out" 2>&1
  local rc=$?
  echo "# $what: $(head -c 200 "$T/$name.out" | head -2 | tr '\n' ' ')"
  check "$what: refused (exit $rc) naming $pat" \
    "[ $rc -eq 1 ] && grep -q '$name.yaml: .*$pat' '$T/$name.out' && ! grep -q Sanitizer '$T/$name.out'"
}
refused ref99 "reference_camera 99" reference_camera set reference_camera 99
refused refneg "reference_camera -1" reference_camera set reference_camera -1
refused fewer "num_cameras 3 with 8 camera maps" num_cameras set num_cameras 3
refused nanrms "reprojection_rms .nan" reprojection_rms set reprojection_rms .nan
refused notrot "R scaled by 2" "cam1.R: not a rotation" matrix cam1 R d "2, 0, 0, 0, 2, 0, 0, 0, 2"
refused infR "R with an inf" "cam1.R" matrix cam1 R d "1, 0, 0, 0, 1, 0, 0, 0, .inf"
refused huge "camera_matrix 100000 x 100000" "cam0.camera_matrix" shape cam0 camera_matrix 100000 100000
refused hugeK "distortion 100000 x 1" "cam0.distortion_coefficients" shape cam0 distortion_coefficients 100000 1

# Truth R and t as ints or floats: converted (cam0 at (3, 2, 2) exactly, cam1's error ~0).
$ED "$TRUTH/cameras.yaml" "$T/c1.yaml" matrix cam0 R i "1, 0, 0, 0, 1, 0, 0, 0, 1"
$ED "$T/c1.yaml" "$T/c2.yaml" matrix cam0 t i "3, 2, 2"
t1=$(sed -n '/^cam1:/,/^cam2:/p' "$TRUTH/cameras.yaml" | sed -n '/   t:/,/]/p' | tr -d '\n' | sed 's/.*\[\(.*\)\].*/\1/')
$ED "$T/c2.yaml" "$T/c3.yaml" matrix cam1 t f "$t1"
mkdir -p "$T/truth2" && cp -r "$TRUTH"/* "$T/truth2/" && cp "$T/c3.yaml" "$T/truth2/cameras.yaml"
"$BIN/vsncal" evaluate "$CAL" "$T/truth2" >"$T/conv.out" 2>&1
rc=$?
echo "# $(grep -E '^cam[01] ' "$T/conv.out" | tr -s ' ' | tr '\n' ';')"
check "truth with int R/t and float t: read (rc $rc), no sanitizer report" \
  "! grep -q Sanitizer '$T/conv.out' && grep -q '^cam0 ' '$T/conv.out'"
check "int truth t converted: cam0 true position from R=I, t=(3,2,2) is (-3, -2, -2)" \
  "grep -Eq '^cam0 +-3.0000 +-2.0000 +-2.0000 ' '$T/conv.out'"
check "float truth t converted: cam1 error below 0.01 mm" \
  "awk '\$1 == \"cam1\" { e = \$8 } END { exit !(e != \"\" && e < 0.01) }' '$T/conv.out'"
$ED "$TRUTH/cameras.yaml" "$T/truth2/cameras.yaml" shape cam2 R 100000 100000
"$BIN/vsncal" evaluate "$CAL" "$T/truth2" >"$T/th.out" 2>&1
check "truth R 100000 x 100000: refused naming cam2" "[ $? -eq 1 ] && grep -q 'cam2' '$T/th.out' && ! grep -q Sanitizer '$T/th.out'"

[ $fails -eq 0 ]
