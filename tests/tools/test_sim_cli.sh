#!/usr/bin/env bash
# vsnsim command line: help and argument errors, outputs, byte-identical
# outputs for a seed, scene file errors naming the file, rendered frames run
# through vsn-edge (centroids within 0.05 px of the truth; skipped when
# vsn-edge is not built), and live publishing over UDP multicast inside a
# network namespace this test makes and deletes.
set -u
BIN=${VSN_BIN:?VSN_BIN not set}
BUILD=${VSN_BUILD:?VSN_BUILD not set}
SIM=$BIN/vsnsim
tmp=$(mktemp -d /tmp/vsn_simcli.XXXXXX)
ns=vsnsim$$
fail=0
cleanup() {
  ip netns del "$ns" 2>/dev/null
  rm -rf "$tmp"
}
trap cleanup EXIT
ok() { echo "ok - $1"; }
notok() {
  echo "not ok - $1"
  fail=1
}
check() { # check NAME CMD...: ok when CMD succeeds
  local name=$1
  shift
  if "$@"; then ok "$name"; else notok "$name"; fi
}

[ -x "$SIM" ] || { echo "not ok - $SIM not built"; exit 1; }

# ---- help and argument errors ----
check "--help exits 0 and documents --preset" bash -c "'$SIM' --help | grep -q -- --preset"
"$SIM" --bogus >/dev/null 2>"$tmp/err"
rc=$?
check "unknown argument exits 2" [ "$rc" -eq 2 ]
check "unknown argument is named" grep -q "bogus" "$tmp/err"
"$SIM" --preset nosuch --out "$tmp/none" >/dev/null 2>"$tmp/err"
check "unknown preset fails" [ $? -ne 0 ]
check "unknown preset writes nothing" [ ! -e "$tmp/none" ]

# ---- scene file errors name the file ----
printf '%%YAML:1.0\nframes: 10\nvolume_min: [0,0,0]\nvolume_max: [1,1,1]\nwand: { L_AB: 0.2, L_BC: 0.3 }\ncameras:\n  - { model: kb9, width: 640, height: 480, params: [1,2], position: [0,0,0], look_at: [1,0,0] }\n' >"$tmp/bad.yaml"
"$SIM" --scene "$tmp/bad.yaml" --out "$tmp/bad_out" >/dev/null 2>"$tmp/err"
rc=$?
check "bad scene file exits non-zero" [ "$rc" -ne 0 ]
check "bad scene error names the file and key" grep -q "$tmp/bad.yaml: cameras\[0\].params" "$tmp/err"
check "bad scene writes nothing" [ ! -e "$tmp/bad_out" ]
[ "$fail" -eq 0 ] || cat "$tmp/err"

# ---- outputs and determinism ----
spec="paper8:frames=400,frame_drop=0.02,jitter=0.0001"
"$SIM" --preset "$spec" --seed 4 --out "$tmp/a" --log "$tmp/a.lcm" --quiet &&
  "$SIM" --preset "$spec" --seed 4 --out "$tmp/b" --log "$tmp/b.lcm" --quiet &&
  "$SIM" --preset "$spec" --seed 5 --out "$tmp/c" --log "$tmp/c.lcm" --quiet
check "three runs succeed" [ $? -eq 0 ]
for f in blobs.csv triangle.csv triangle.yaml wand.yaml cameras/cam0.yaml cameras/cam7.yaml \
  truth/cameras.yaml truth/wand.csv truth/blobs_labelled.csv truth/scene.yaml; do
  [ -s "$tmp/a/$f" ] || notok "dataset has $f"
done
check "same seed: identical dataset" diff -r -q "$tmp/a" "$tmp/b"
check "same seed: identical log" cmp -s "$tmp/a.lcm" "$tmp/b.lcm"
check "other seed: other blobs" bash -c "! cmp -s '$tmp/a/blobs.csv' '$tmp/c/blobs.csv'"
check "blobs.csv header" bash -c "head -1 '$tmp/a/blobs.csv' | grep -qx 'frame,camera,u,v'"
check "camera files are FileStorage YAML" bash -c "head -1 '$tmp/a/cameras/cam0.yaml' | grep -qx '%YAML:1.0'"

# The written scene reloads and reproduces the dataset.
"$SIM" --scene "$tmp/a/truth/scene.yaml" --out "$tmp/d" --quiet
check "truth/scene.yaml reproduces blobs.csv" cmp -s "$tmp/a/blobs.csv" "$tmp/d/blobs.csv"

# The coverage summary of paper8.
"$SIM" --preset paper8 --out "$tmp/p8" >"$tmp/p8.txt"
check "paper8 pair graph connected" grep -q "pair graph.*: connected" "$tmp/p8.txt"
sed 's/^/# /' "$tmp/p8.txt"

# ---- rendered frames through vsn-edge ----
EDGE=$BIN/vsn-edge
"$SIM" --preset "paper8:frames=60,clean=1,merge=12" --frames-dir "$tmp/frames" --render-count 20 \
  --out "$tmp/r" --quiet
n=$(ls "$tmp/frames/cam0" | wc -l)
check "20 frames rendered per camera" [ "$n" -eq 20 ]
if [ ! -x "$EDGE" ]; then
  echo "ok - skipped rendered frames through vsn-edge: $EDGE not built"
else
  all=0
  for cam in 0 1 2 3 4 5 6 7; do
    "$EDGE" --images "$tmp/frames/cam$cam" --camera-id "$cam" --threshold 20 --no-lcm --quiet \
      --csv "$tmp/edge$cam.csv" || notok "vsn-edge on cam$cam frames"
    tail -n +2 "$tmp/edge$cam.csv" >>"$tmp/edge_all.csv"
  done
  # For every rendered marker (frames < 20) at least 4 px inside the image
  # (spots cut by the border are biased by nature), the nearest detection.
  LC_ALL=C awk -F, '
    NR == FNR { k = $1 "," $2; n[k]++; eu[k, n[k]] = $3; ev[k, n[k]] = $4; next }
    FNR == 1 || $1 >= 20 || $6 < 4 || $6 > 635 || $7 < 4 || $7 > 475 { next }
    { k = $1 "," $2; best = 1e9
      for (i = 1; i <= n[k]; i++) { d = sqrt(($6 - eu[k, i])^2 + ($7 - ev[k, i])^2); if (d < best) best = d }
      m++; if (best > worst) worst = best; s2 += best * best }
    END { printf "%d %.4f %.4f\n", m, worst, sqrt(s2 / (m ? m : 1)) }' \
    "$tmp/edge_all.csv" "$tmp/r/truth/blobs_labelled.csv" >"$tmp/cmp.txt"
  read -r m worst rms <"$tmp/cmp.txt"
  echo "# vsn-edge on rendered frames: $m interior markers, worst $worst px, rms $rms px"
  check "vsn-edge sees rendered markers" [ "$m" -ge 100 ]
  check "vsn-edge centroids within 0.05 px of the truth (worst $worst)" \
    awk -v w="$worst" 'BEGIN { exit !(w < 0.05) }'
fi

# ---- real-recording-like data: sparse preset, points, vsncal crb extensions ----
"$SIM" --preset sparse --out "$tmp/sp" >"$tmp/sp.txt" 2>&1
check "sparse preset simulates" [ $? -eq 0 ]
grep '^pairs' "$tmp/sp.txt" | sed 's/^/# sparse /'
check "sparse pairs share 1..16 whole-wand frames" awk '/^pairs/ {
    n = 0; for (i = 5; i <= NF; i += 2) { v = $(i + 1) + 0; if (v < 1 || v > 16) exit 1; n++ }
    exit n != 6 }' "$tmp/sp.txt"
for f in points.csv truth/points.csv truth/cameras/cam3.yaml; do
  check "sparse dataset has $f" [ -s "$tmp/sp/$f" ]
done
check "points.csv header" bash -c "head -1 '$tmp/sp/points.csv' | grep -qx 'point,camera,u,v'"
VSNCAL=$BIN/vsncal
if [ -x "$VSNCAL" ]; then
  "$VSNCAL" crb "$tmp/sp" --sigma 1.5 >"$tmp/crb_p.txt" 2>&1 &&
    "$VSNCAL" crb "$tmp/sp" --sigma 1.5 --no-points >"$tmp/crb_n.txt" 2>&1 &&
    "$VSNCAL" crb "$tmp/sp" --sigma 1.5 --frames any --free-intrinsics focal >"$tmp/crb_f.txt" 2>&1
  check "crb with points, without, free focal run" [ $? -eq 0 ]
  check "crb uses the 300 points" grep -q ' 300 points' "$tmp/crb_p.txt"
  rms() { awk '/^RMS over/ { print $5 }' "$1"; }
  echo "# crb sparse sigma 1.5: $(rms "$tmp/crb_n.txt") mm without points, $(rms "$tmp/crb_p.txt")" \
    "mm with, $(rms "$tmp/crb_f.txt") mm any frames + focal free"
  check "points lower the bound" awk -v a="$(rms "$tmp/crb_p.txt")" -v b="$(rms "$tmp/crb_n.txt")" \
    'BEGIN { exit !(a < b) }'
  check "free focal prints fx bounds" grep -q 'cam3 .*fx .* +- ' "$tmp/crb_f.txt"
  "$VSNCAL" crb "$tmp/sp" --sigma 1 --frames some >/dev/null 2>"$tmp/err"
  check "crb --frames some is an error" grep -q 'expected full or any' "$tmp/err"
  "$VSNCAL" calibrate "$tmp/sp" -o "$tmp/sp/calib.yaml" >/dev/null 2>&1
  echo "# vsncal calibrate on the sparse preset: exit $? (issue 14: 3 until few-frame pairs work)"
fi
"$SIM" --preset sparse --frames 200 --out "$tmp/sp2" >/dev/null 2>"$tmp/err"
check "--frames beyond an explicit wand path is an error" grep -q 'wand_path has 100 frames' "$tmp/err"

# ---- live publishing inside a network namespace ----
DUMP=$BUILD/tests/edge/vsn_blobs_dump
if [ ! -x "$DUMP" ]; then
  echo "ok - skipped live publishing: $DUMP not built"
elif ! ip netns add "$ns" 2>/dev/null; then
  echo "ok - skipped live publishing: cannot create a network namespace"
else
  ip netns exec "$ns" ip link set lo up
  ip netns exec "$ns" ip route add 224.0.0.0/4 dev lo
  live="ring:cameras=3,frames=100,clean=1,noise=0.3"
  "$SIM" --preset "$live" --out "$tmp/live" --quiet
  ip netns exec "$ns" "$DUMP" --count 300 --timeout-ms 8000 --ready "$tmp/ready" \
    >"$tmp/sub.csv" 2>"$tmp/sub.err" &
  pid=$!
  for _ in $(seq 100); do [ -e "$tmp/ready" ] && break; sleep 0.05; done
  ip netns exec "$ns" "$SIM" --preset "$live" --publish "udpm://239.255.76.67:7667?ttl=0" \
    --rate 200 --quiet
  prc=$?
  wait "$pid"
  rc=$?
  check "live publishing succeeds" [ "$prc" -eq 0 ]
  check "subscriber got 300 blob lists ($(cat "$tmp/sub.err"))" [ "$rc" -eq 0 ]
  # Same blobs as blobs.csv (to the 4 decimals vsn_blobs_dump prints).
  LC_ALL=C awk -F, 'NR > 1 { printf "%d,%d,%.4f,%.4f\n", $1, $2, $3, $4 }' "$tmp/live/blobs.csv" |
    sort >"$tmp/want.csv"
  LC_ALL=C awk -F, '{ printf "%d,%d,%.4f,%.4f\n", $1, $2, $3, $4 }' "$tmp/sub.csv" | sort >"$tmp/got.csv"
  LC_ALL=C paste -d, "$tmp/want.csv" "$tmp/got.csv" | awk -F, '
    NF != 8 || $1 != $5 || $2 != $6 || ($3 - $7)^2 > 1e-7 || ($4 - $8)^2 > 1e-7 { bad++ }
    END { exit bad > 0 }'
  same=$?
  nw=$(wc -l <"$tmp/want.csv")
  ng=$(wc -l <"$tmp/got.csv")
  check "live blobs equal blobs.csv ($ng of $nw rows)" [ "$same" -eq 0 -a "$nw" -eq "$ng" ]
fi
exit $fail
