#!/usr/bin/env bash
# vsncal calibrate / evaluate / crb from the command line: a small simulated
# scene end to end, calibration.yaml's keys, and bad input (missing and
# malformed files, unknown camera ids, NaN, impossible wand lengths, a
# disconnected vision graph): a clear error naming the file (and line), a
# non-zero exit, nothing written.
set -u
BIN=${VSN_BIN:-build/asan/bin}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fails=0
ok() { echo "ok - $1"; }
bad() { echo "not ok - $1"; fails=$((fails + 1)); }
check() { if eval "$2"; then ok "$1"; else bad "$1"; fi; }

"$BIN/vsnsim" --preset "ring:cameras=4,frames=300,noise=0.3,seed=5" --out "$T/ds" --quiet >/dev/null 2>&1 ||
  { bad "vsnsim makes the scene"; exit 1; }

# ---- end to end ----
"$BIN/vsncal" calibrate "$T/ds" -o "$T/cal.yaml" >"$T/out.txt" 2>&1
rc=$?
check "calibrate ring4 exits 0" "[ $rc -eq 0 ]"
for key in num_cameras reference_camera world_frame reprojection_rms wand_length_rms cam0 cam3 \
  image_width image_height distortion_model camera_matrix distortion_coefficients R t \
  observations position_std vision_graph dijkstra_parent; do
  check "calibration.yaml has $key" "grep -q '^ *$key:' '$T/cal.yaml'"
done
check "world frame from the triangle" "grep -q '^world_frame: triangle' '$T/cal.yaml'"
check "prints the per-camera table" "grep -q 'std x mm' '$T/out.txt'"
"$BIN/vsncal" evaluate "$T/cal.yaml" "$T/ds/truth" --in-reference --max-error-mm 50 >"$T/eval.txt" 2>&1
check "evaluate: relative centres within 50 mm" "[ $? -eq 0 ]"
"$BIN/vsncal" crb "$T/ds" --sigma 0.3 >"$T/crb.txt" 2>&1
check "crb runs" "[ $? -eq 0 ] && grep -q 'Cramer-Rao' '$T/crb.txt'"

# ---- --refine-intrinsics: a paper8 scene (1000 frames) with every camera's focal length
# 0.5 % off and its principal point 3 px off; refining brings the reprojection RMS back to
# that of the right intrinsics and the relative centres much closer to the truth ----
"$BIN/vsnsim" --preset "paper8:frames=1000" --seed 7 --out "$T/p8" --quiet >/dev/null 2>&1
"$BIN/vsncal" calibrate "$T/p8" -o "$T/p8.yaml" --quiet >/dev/null 2>"$T/quiet_err.txt"
check "--quiet: nothing on stderr" "[ ! -s '$T/quiet_err.txt' ]"
# progress: one line per stage once a run has taken 2 s (stages done before in one line)
"$BIN/vsncal" calibrate "$T/p8" -o "$T/p8b.yaml" >"$T/p8_out.txt" 2>"$T/p8_err.txt"
total=$(grep -o 'total [0-9.]* s' "$T/p8_out.txt" | awk '{print $2}')
if awk -v t="$total" 'BEGIN { exit !(t >= 2.5) }'; then
  check "progress lines on a run of ${total} s" \
    "grep -q '^calibrate: wand identification, pairwise.* done (' '$T/p8_err.txt' &&
     grep -q '^calibrate: metrics done (.* s in all)' '$T/p8_err.txt'"
else
  check "no progress lines on a run of ${total} s" "[ ! -s '$T/p8_err.txt' ]"
fi
cp -r "$T/p8" "$T/dsi"
for f in "$T"/dsi/cameras/cam*.yaml; do
  awk -v f=0.005 -v d=3 '
    /^camera_matrix:/ { inmat = 1 }
    inmat && /data: \[/ { collecting = 1; buf = "" }
    collecting {
      buf = buf " " $0
      if ($0 ~ /\]/) {
        sub(/.*data: \[/, "", buf); sub(/\].*/, "", buf)
        n = split(buf, v, ",")
        v[1] *= (1 + f); v[5] *= (1 + f); v[3] += d; v[6] += d
        line = "   data: [ "
        for (i = 1; i <= n; i++) line = line sprintf("%.10e", v[i]) (i < n ? ", " : " ]")
        print line
        collecting = 0; inmat = 0
      }
      next
    }
    { print }' "$f" >"$f.new" && mv "$f.new" "$f"
done
rms_of() { grep -m1 '^reprojection_rms:' "$1" | awk '{print $2}'; }
err_of() { "$BIN/vsncal" evaluate "$1" "$T/p8/truth" --in-reference 2>/dev/null | grep '^centre error' |
  sed 's/.*RMS \([0-9.]*\) mm.*/\1/'; }
"$BIN/vsncal" calibrate "$T/dsi" -o "$T/fixed.yaml" --quiet >/dev/null 2>&1
"$BIN/vsncal" calibrate "$T/dsi" -o "$T/refined.yaml" --refine-intrinsics --quiet >/dev/null 2>&1
check "--refine-intrinsics exits 0" "[ $? -eq 0 ] && [ -s '$T/refined.yaml' ]"
r_clean=$(rms_of "$T/p8.yaml")
r_fixed=$(rms_of "$T/fixed.yaml")
r_ref=$(rms_of "$T/refined.yaml")
e_fixed=$(err_of "$T/fixed.yaml")
e_ref=$(err_of "$T/refined.yaml")
echo "# wrong intrinsics: rms $r_fixed px, centres $e_fixed mm; refined: rms $r_ref px," \
  "centres $e_ref mm; right intrinsics: rms $r_clean px"
check "wrong intrinsics raise the reprojection RMS" \
  "awk -v a='$r_fixed' -v b='$r_clean' 'BEGIN {exit !(a > 1.05 * b)}'"
check "--refine-intrinsics brings it back (within 2 %)" \
  "awk -v a='$r_ref' -v b='$r_clean' 'BEGIN {exit !(a < 1.02 * b)}'"
check "--refine-intrinsics lowers the centre error (at least 3 times)" \
  "awk -v a='$e_ref' -v b='$e_fixed' 'BEGIN {exit !(3 * a < b)}'"
check "refined intrinsics are written" \
  "! cmp -s <(sed -n '/^cam1:/,/^cam2:/p' '$T/refined.yaml' | grep -A4 camera_matrix) <(sed -n '/^cam1:/,/^cam2:/p' '$T/fixed.yaml' | grep -A4 camera_matrix)"

# ---- bad input: error names the file, exit non-zero, nothing written ----
bad_case() {  # name, dataset dir, expected text in the error
  rm -f "$T/o.yaml"
  "$BIN/vsncal" calibrate "$2" -o "$T/o.yaml" >"$T/err.txt" 2>&1
  local rc=$?
  if [ $rc -ne 0 ] && [ ! -e "$T/o.yaml" ] && grep -q -- "$3" "$T/err.txt"; then
    ok "$1"
  else
    bad "$1 (rc $rc; $(head -c 300 "$T/err.txt"))"
  fi
}
copy() { rm -rf "$T/$1" && cp -r "$T/ds" "$T/$1"; }
bad_case "missing dataset folder" "$T/nope" "nope"
copy m1 && rm "$T/m1/blobs.csv"
bad_case "missing blobs.csv" "$T/m1" "blobs.csv"
copy m2 && echo "12,1,abc,4" >>"$T/m2/blobs.csv"
bad_case "malformed blobs.csv row names file:line" "$T/m2" "blobs.csv:[0-9]"
copy m3 && echo "12,9,100,100" >>"$T/m3/blobs.csv"
bad_case "camera id without a camera file" "$T/m3" "blobs.csv:[0-9]"
copy m4 && echo "12,1,nan,100" >>"$T/m4/blobs.csv"
bad_case "NaN coordinates" "$T/m4" "blobs.csv:[0-9]"
copy m5 && echo "12,1,100000,100" >>"$T/m5/blobs.csv"
bad_case "out-of-image coordinates" "$T/m5" "blobs.csv:[0-9]"
copy m6 && sed -i 's/^L_AB:.*/L_AB: -0.25/' "$T/m6/wand.yaml"
bad_case "impossible wand length" "$T/m6" "wand.yaml"
copy m7 && printf 'not yaml at all {{{\n' >"$T/m7/cameras/cam1.yaml"
bad_case "malformed camera file" "$T/m7" "cam1.yaml"
rm -f "$T/o.yaml"
"$BIN/vsncal" calibrate "$T/ds" >"$T/err.txt" 2>&1
check "no -o: error" "[ $? -ne 0 ] && grep -q -- '-o' '$T/err.txt'"
"$BIN/vsncal" calibrate "$T/ds" -o "$T/no/such/dir/c.yaml" >"$T/err.txt" 2>&1
check "unwritable output: error" "[ $? -ne 0 ] && [ ! -e '$T/no/such/dir/c.yaml' ]"

# ---- a disconnected vision graph: cameras 0,1 see the first half, 2,3 the second ----
copy dis
awk -F, 'NR == 1 || ($2 < 2 && $1 < 150) || ($2 >= 2 && $1 >= 150)' "$T/ds/blobs.csv" >"$T/dis/blobs.csv"
"$BIN/vsncal" calibrate "$T/dis" -o "$T/dis.yaml" >"$T/dis.txt" 2>&1
rc=$?
check "disconnected graph: non-zero exit" "[ $rc -ne 0 ]"
check "disconnected graph: components named" "grep -q '{0, 1} and {2, 3}' '$T/dis.txt'"
check "disconnected graph: calibrated: 0 with a reason" \
  "grep -q 'calibrated: 0' '$T/dis.yaml' && grep -q 'reason:' '$T/dis.yaml'"

echo "tests: $fails failed"
[ $fails -eq 0 ]
