#!/usr/bin/env bash
# triangle.yaml `radius` / `height`: the marker centres sit that far above
# the floor, so the world origin moves down onto the floor: every calibrated
# camera's z grows by exactly that (x, y unchanged), against the same
# calibration without it; bad values are refused naming the file.
set -u
BIN=${VSN_BIN:?VSN_BIN not set}
. "${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}/tests/tap_lib.sh" triangle_height
# est x, y, z per camera from `vsncal evaluate`
centres() { "$BIN/vsncal" evaluate "$1" "$T/ds/truth" | awk '/^cam[0-9]/ { print $1, $5, $6, $7 }'; }

"$BIN/vsnsim" --preset "ring:cameras=4,frames=300,seed=5" --out "$T/ds" --quiet
"$BIN/vsncal" calibrate "$T/ds" -o "$T/c0.yaml" --quiet
check "calibrated without radius" [ -s "$T/c0.yaml" ]
cp "$T/ds/triangle.yaml" "$T/triangle0.yaml"
echo "radius: 0.05" >>"$T/ds/triangle.yaml"
"$BIN/vsncal" calibrate "$T/ds" -o "$T/c1.yaml" --quiet
check "calibrated with radius: 0.05" [ -s "$T/c1.yaml" ]
paste <(centres "$T/c0.yaml") <(centres "$T/c1.yaml") >"$T/both"
sed 's/^/# /' "$T/both"
check "every camera 0.05 m higher, x and y unchanged" awk '
  { dz = $8 - $4; if (($1 != $5) || (dz - 0.05) ^ 2 > 1e-8 || $2 != $6 || $3 != $7) bad = 1; n++ }
  END { exit (n == 4 && !bad) ? 0 : 1 }' "$T/both"
cp "$T/triangle0.yaml" "$T/ds/triangle.yaml" && echo "height: 0.05" >>"$T/ds/triangle.yaml"
"$BIN/vsncal" calibrate "$T/ds" -o "$T/c2.yaml" --quiet
check "height: 0.05 is the same as radius: 0.05" \
  bash -c "diff <(cd '$T' && '$BIN/vsncal' evaluate c1.yaml ds/truth | grep '^cam') <(cd '$T' && '$BIN/vsncal' evaluate c2.yaml ds/truth | grep '^cam') >/dev/null"
printf 'radius: 0.05\n' >>"$T/ds/triangle.yaml"
"$BIN/vsncal" calibrate "$T/ds" -o "$T/c3.yaml" --quiet 2>"$T/err"
rc=$?
cat "$T/err"
check "radius and height both: refused, naming the file" \
  bash -c "[ $rc -eq 1 ] && grep -q 'triangle.yaml: give radius or height, not both' '$T/err' && [ ! -e '$T/c3.yaml' ]"
cp "$T/triangle0.yaml" "$T/ds/triangle.yaml" && echo "radius: -0.02" >>"$T/ds/triangle.yaml"
"$BIN/vsncal" calibrate "$T/ds" -o "$T/c3.yaml" --quiet 2>"$T/err"
cat "$T/err"
check "a negative radius: refused" bash -c "grep -q 'triangle.yaml: radius must be 0..1 m' '$T/err' && [ ! -e '$T/c3.yaml' ]"
exit $fail
