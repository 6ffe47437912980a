#!/usr/bin/env bash
# Rigid bodies through the real binaries: vsnsim flies 3 bodies (crossing,
# 20 % occlusion, spurious blobs) and writes each one held still; `vsncal body
# define` makes the body files (a near-symmetric layout, a moving body and a
# body confusable with another are refused with their reasons); `vsncal track
# --bodies` writes the poses CSV and publishes vsn.rigid_body_t into an LCM
# log; the CSV against the truth; tools/examples/print_bodies.py reads the
# log back (with the venv's lcm package).
set -u
BIN=${VSN_BIN:-build/asan/bin}
ROOT=${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}
BUILD=${VSN_BUILD:-$ROOT/build}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fails=0
ok() { echo "ok - $1"; }
bad() { echo "not ok - $1"; fails=$((fails + 1)); }
check() { if eval "$2"; then ok "$1"; else bad "$1"; fi; }

SIM=("$BIN/vsnsim" --preset paper8 --noise 0.2 --quiet)
"${SIM[@]}" --bodies 3 --frames 200 --occlusion 0.2 --spurious 0.5 --log "$T/run.lcmlog" --out "$T/ds"
check "vsnsim --bodies writes the log, calibration.yaml and the true poses" \
  "[ -s '$T/run.lcmlog' ] && [ -s '$T/ds/calibration.yaml' ] && head -1 '$T/ds/bodies.csv' | grep -q '^trigger,body,x,y,z,qw,qx,qy,qz$'"

# ---- define each body from a log of it held still
for k in 0 1 2; do
  "${SIM[@]}" --bodies 3 --body-index $k --static --frames 40 --log "$T/still$k.lcmlog"
  "$BIN/vsncal" body define --calib "$T/ds/calibration.yaml" --log "$T/still$k.lcmlog" \
    --name drone$k -o "$T/drone$k.yaml" >"$T/define$k.txt" 2>&1
  rc=$?
  check "body define drone$k exits 0 ($(cat "$T/define$k.txt"))" "[ $rc -eq 0 ] && [ -s '$T/drone$k.yaml' ]"
done
check "body file keys: name, markers (5x3), quality figures" \
  "grep -q '^name: drone1' '$T/drone1.yaml' && grep -q 'rows: 5' '$T/drone1.yaml' && grep -q 'cols: 3' '$T/drone1.yaml' && grep -q '^min_distance_difference_mm:' '$T/drone1.yaml' && grep -q '^marker_std_mm:' '$T/drone1.yaml'"

# --forward I: the x axis toward marker I (perpendicular to z): its y is 0, its x > 0.
"$BIN/vsncal" body define --calib "$T/ds/calibration.yaml" --log "$T/still0.lcmlog" --name fwd \
  --forward 2 -o "$T/fwd.yaml" --quiet
fwd=$(python3 -c '
import re, sys
d = [float(v) for v in re.search(r"data: \[([^\]]*)\]", open(sys.argv[1]).read()).group(1).split(",")]
print("%.6f %.6f" % (d[6], d[7]))' "$T/fwd.yaml")
check "--forward 2: marker 2 on the +x axis (x y: $fwd)" \
  "echo '$fwd' | awk '{ exit !(\$1 > 0.01 && \$2 < 1e-9 && \$2 > -1e-9) }'"

"${SIM[@]}" --bodies 1 --symmetric --static --frames 40 --log "$T/sym.lcmlog"
"$BIN/vsncal" body define --calib "$T/ds/calibration.yaml" --log "$T/sym.lcmlog" --name sym \
  -o "$T/sym.yaml" >"$T/e.txt" 2>&1
rc=$?
echo "# $(cat "$T/e.txt")"
check "near-symmetric layout refused: exit 1, the reason with the distance difference and the swap's pose error, no file" \
  "[ $rc -eq 1 ] && grep -q 'near-symmetric' '$T/e.txt' && grep -q 'differ by only .* mm' '$T/e.txt' && grep -q 'pose off by .* mm and .* deg' '$T/e.txt' && [ ! -e '$T/sym.yaml' ]"
"$BIN/vsncal" body define --calib "$T/ds/calibration.yaml" --log "$T/still1.lcmlog" --name again \
  -o "$T/again.yaml" --others "$T/drone0.yaml,$T/drone1.yaml" >"$T/e.txt" 2>&1
rc=$?
check "a body confusable with one of --others refused ($(cat "$T/e.txt"))" \
  "[ $rc -eq 1 ] && grep -q 'can be confused' '$T/e.txt' && [ ! -e '$T/again.yaml' ]"
"$BIN/vsnsim" --preset paper8 --rigid-body 4 --frames 40 --quiet --log "$T/moving.lcmlog"
"$BIN/vsncal" body define --calib "$T/ds/calibration.yaml" --log "$T/moving.lcmlog" --name m \
  -o "$T/m.yaml" >"$T/e.txt" 2>&1
rc=$?
check "a moving body refused ($(cat "$T/e.txt"))" "[ $rc -eq 1 ] && grep -q 'hold the body still' '$T/e.txt' && [ ! -e '$T/m.yaml' ]"
"$BIN/vsncal" body check "$T/drone0.yaml" "$T/drone1.yaml" "$T/drone2.yaml" >"$T/c.txt" 2>&1
check "body check accepts the three" "[ $? -eq 0 ]"
sed 's/^name: drone1/name: copy/' "$T/drone1.yaml" >"$T/copy.yaml"
"$BIN/vsncal" body check "$T/drone1.yaml" "$T/copy.yaml" >"$T/c.txt" 2>&1
check "body check refuses two confusable bodies" "[ $? -eq 1 ] && grep -q 'can be confused' '$T/c.txt'"

# ---- track the three
"$BIN/vsncal" track --calib "$T/ds/calibration.yaml" --log "$T/run.lcmlog" \
  --bodies "$T/drone0.yaml,$T/drone1.yaml,$T/drone2.yaml" --bodies-csv "$T/poses.csv" \
  --csv "$T/markers.csv" --publish-url "file://$T/out.lcmlog?mode=w" >"$T/out.txt" 2>&1
rc=$?
cat "$T/out.txt" | sed 's/^/# /'
check "track --bodies exits 0" "[ $rc -eq 0 ]"
check "poses CSV header" \
  "head -1 '$T/poses.csv' | grep -q '^trigger,t_realtime_us,body,x,y,z,qw,qx,qy,qz,std_pos_mm,std_rot_deg,markers$'"
check "markers CSV still written" "[ \$(wc -l <'$T/markers.csv') -gt 1000 ]"
read -r n rms worst spread maxspread swaps < <(python3 "$ROOT/tests/host/body_pose_check.py" "$T/ds/bodies.csv" \
  "$T/poses.csv" drone0=body0 drone1=body1 drone2=body2)
echo "# $n poses: position RMS $rms mm, largest $worst mm, rotation RMS $spread deg, largest $maxspread deg, $swaps swaps"
check "poses in most frames ($n of 600 body-frames)" "[ $n -ge 450 ]"
check "no identity swap ($swaps)" "[ $swaps -eq 0 ]"
check "position RMS below 2 mm ($rms)" "awk 'BEGIN { exit !($rms < 2) }'"
check "rotation RMS below 1 deg, largest below 10 deg ($spread, $maxspread)" \
  "awk 'BEGIN { exit !($spread < 1 && $maxspread < 10) }'"
check "vsn.rigid_body_t published on VSN_BODIES" "grep -qa VSN_BODIES '$T/out.lcmlog'"

# ---- bad input
"$BIN/vsncal" track --calib "$T/ds/calibration.yaml" --log "$T/run.lcmlog" --bodies-csv "$T/x.csv" >"$T/e.txt" 2>&1
check "--bodies-csv without --bodies: exit 2" "[ $? -eq 2 ] && [ ! -e '$T/x.csv' ]"
printf 'name: x\nmarkers: [1, 2\n' >"$T/bad.yaml"
"$BIN/vsncal" track --calib "$T/ds/calibration.yaml" --log "$T/run.lcmlog" --bodies "$T/drone0.yaml,$T/bad.yaml" \
  --bodies-csv "$T/x.csv" >"$T/e.txt" 2>&1
check "malformed body file: exit 1, one line naming it, no CSV" \
  "[ $? -eq 1 ] && grep -q 'bad.yaml' '$T/e.txt' && [ \$(wc -l <'$T/e.txt') -eq 1 ] && [ ! -e '$T/x.csv' ]"
"$BIN/vsncal" track --calib "$T/ds/calibration.yaml" --log "$T/run.lcmlog" --bodies "$T/drone0.yaml,$T/drone0.yaml" >"$T/e.txt" 2>&1
check "the same body twice: exit 1" "[ $? -eq 1 ] && grep -q 'given twice' '$T/e.txt'"

# ---- Python: the generated types and the example, on the published log
PY="$BUILD/venv/bin/python"
[ -x "$PY" ] || PY="$ROOT/build/venv/bin/python"
if [ -x "$PY" ] && "$PY" -c 'import lcm' 2>/dev/null && [ -f "$ROOT/build/gen/python/vsn/rigid_body_t.py" ]; then
  PYTHONPATH="$ROOT/build/gen/python" "$PY" "$ROOT/tools/examples/print_bodies.py" \
    --url "file://$T/out.lcmlog?speed=0" >"$T/py.txt" 2>"$T/py.err"
  lines=$(grep -c ' body ' "$T/py.txt")
  good=$(grep -c ' ok pos ' "$T/py.txt")
  echo "# print_bodies.py: $lines body lines, $good measured; $(cat "$T/py.err")"
  check "print_bodies.py prints 3 bodies for each of the 200 frames" "[ $lines -eq 600 ]"
  check "print_bodies.py prints measured poses" "[ $good -ge 400 ]"
else
  echo "ok - # skip print_bodies.py: no venv with lcm (make deps) or no build/gen/python"
fi
[ $fails -eq 0 ]
