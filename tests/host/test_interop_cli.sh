#!/usr/bin/env bash
# vsncal import dltdv / export end to end:
#  1. vsnsim's sparse recording written as DLTdv/easyWand files by an
#     independent script (dltdv_export.py), for both --origin conventions,
#     imported back: the same blobs and points (1e-6 px) and cameras;
#  2. the imported folder calibrates (every camera, centres within 15 mm);
#  3. bad input: one line naming the file and line, exit 1, nothing written;
#  4. every export format written; the ros files parsed as YAML;
#  5. anipose round trip against aniposelib's own code (build/venv, made by
#     tools/deps.sh): noise-free data, its triangulation within 1e-6 m of the
#     true markers, which vsncal's calibration reproduces; skipped with the
#     reason when the venv is missing.
set -u
BIN=${VSN_BIN:?VSN_BIN not set}
ROOT=${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}
. "${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}/tests/tap_lib.sh" interop
PY=/usr/bin/python3
VPY=$ROOT/build/venv/bin/python
H=$ROOT/tests/host

# ---- 1. sparse -> DLTdv files -> import ----
"$BIN/vsnsim" --preset sparse --seed 1 --out "$T/sp" --quiet
for o in top-left bottom-left; do
  $PY "$H/dltdv_export.py" "$T/sp" "$T/$o" "$o"
  "$BIN/vsncal" import dltdv --xypts "$T/${o}_wand_xypts.csv" --profile "$T/${o}_profile.txt" \
    --wand-length 0.2896 --background "$T/${o}_bkgd_xypts.csv" --origin "$o" -o "$T/imp_$o"
  check "import ($o) exits 0 with a dataset" [ -s "$T/imp_$o/blobs.csv" ]
  check "import ($o): the same blobs, points and cameras as the simulator's" $PY - "$T/sp" "$T/imp_$o" <<'EOF'
import csv, re, sys
a, b = sys.argv[1], sys.argv[2]
def rows(path, key):
    out = {}
    for r in csv.DictReader(open(path)):
        out.setdefault((int(r[key]), int(r["camera"])), []).append((float(r["u"]), float(r["v"])))
    return {k: sorted(v) for k, v in out.items()}
for name, key in (("blobs.csv", "frame"), ("points.csv", "point")):
    x, y = rows(a + "/" + name, key), rows(b + "/" + name, key)
    assert x.keys() == y.keys(), name + ": different (id, camera) sets"
    worst = max(abs(p - q) for k in x for u, w in zip(x[k], y[k]) for p, q in zip(u, w))
    assert worst < 1e-6, "%s: off by %g px" % (name, worst)
    print("# %s: %d rows equal within %.2g px" % (name, sum(map(len, x.values())), worst))
def mat(text, key):
    m = re.search(key + r":\s*!!opencv-matrix.*?data:\s*\[([^\]]*)\]", text, re.S)
    return [float(v) for v in m.group(1).replace("\n", " ").split(",")]
for i in range(4):
    s, t = (open("%s/cameras/cam%d.yaml" % (d, i)).read() for d in (a, b))
    Ks, Kt = mat(s, "camera_matrix"), mat(t, "camera_matrix")
    assert abs(Kt[0] - (Ks[0] + Ks[4]) / 2) < 1e-6 and Kt[0] == Kt[4], "focal"
    assert abs(Kt[2] - Ks[2]) < 1e-9 and abs(Kt[5] - Ks[5]) < 1e-9, "principal point"
    assert max(abs(p - q) for p, q in zip(mat(s, "distortion_coefficients"),
                                          mat(t, "distortion_coefficients"))) < 1e-12, "distortion"
assert "markers: 2" in open(b + "/wand.yaml").read()
EOF
done

# ---- 2. the imported folder calibrates ----
"$BIN/vsncal" calibrate "$T/imp_top-left" -o "$T/cal.yaml" --quiet
check "calibrate on the imported folder exits 0" [ -s "$T/cal.yaml" ]
"$BIN/vsncal" evaluate "$T/cal.yaml" "$T/sp/truth" --in-reference --max-error-mm 15 >"$T/eval.txt"
rc=$?
sed 's/^/# /' "$T/eval.txt" | tail -6
check "every camera calibrated, centres within 15 mm of the truth" [ $rc -eq 0 ]

# ---- 3. bad input: one line with file and line, nothing written ----
W=$T/top-left_wand_xypts.csv
P=$T/top-left_profile.txt
bad() { # bad NAME EXPECTED_STDERR_REGEX ARGS...: exit 1, one matching line, no -o folder
  local name=$1 want=$2
  shift 2
  "$BIN/vsncal" import dltdv --wand-length 0.2896 -o "$T/nothing" "$@" 2>"$T/err"
  local rc=$?
  sed 's/^/# /' "$T/err"
  check "$name: refused with the file and line, nothing written" \
    bash -c "[ $rc -eq 1 ] && [ \$(wc -l <'$T/err') -eq 1 ] && grep -Eq -- '$want' '$T/err' && [ ! -e '$T/nothing' ]"
}
head -3 "$W" >"$T/w_cols.csv" && echo "1,2,3" >>"$T/w_cols.csv"
bad "wrong column count" "w_cols.csv:4: 3 columns, expected 16" --xypts "$T/w_cols.csv" --profile "$P"
head -3 "$P" >"$T/p3.txt"
bad "a profile with fewer cameras" "p3.txt:3: 3 cameras, but .*has 4" --xypts "$W" --profile "$T/p3.txt"
(head -1 "$W" && sed -n '2,5p' "$W" | sed 's/[0-9.][0-9.]*/NaN/g') >"$T/w_nan.csv"
bad "NaN everywhere" "w_nan.csv:5: no wand point in any of the 4 rows" --xypts "$T/w_nan.csv" --profile "$P"
(head -2 "$W" && sed -n 3p "$W" | sed 's/^[^,]*,/oops,/') >"$T/w_text.csv"
bad "a non-numeric cell" "w_text.csv:3: column 1: .oops. is not a number" --xypts "$T/w_text.csv" --profile "$P"
"$BIN/vsncal" import dltdv --xypts "$W" --profile "$P" --wand-length 0.2896 -o "$T/imp_top-left" 2>"$T/err"
rc=$?
check "a non-empty -o is refused without --force" bash -c "[ $rc -eq 1 ] && grep -q 'is not empty' '$T/err'"

# ---- 4. every export format ----
"$BIN/vsncal" export "$T/cal.yaml" --to dlt -o "$T/dlt.csv" --quiet 2>"$T/err"
check "dlt of a reference-camera world is refused (origin in cam0's focal plane)" \
  bash -c "grep -q 'world origin lies in the camera' '$T/err' && [ ! -e '$T/dlt.csv' ]"
"$BIN/vsncal" export "$T/cal.yaml" --to dlt --world-origin 0,0,1.3 -o "$T/dlt.csv" --quiet
check "dlt: 11 rows x 4 cameras" bash -c "[ \$(wc -l <'$T/dlt.csv') -eq 11 ] && awk -F, 'NF != 4 { exit 1 }' '$T/dlt.csv'"
"$BIN/vsncal" export "$T/cal.yaml" --to ros -o "$T/ros" --quiet
check "ros: camera_info and extrinsics parse as YAML" $PY - "$T/ros" <<'EOF'
import sys, yaml
d = sys.argv[1]
for i in range(4):
    c = yaml.safe_load(open("%s/cam%d.yaml" % (d, i)))
    assert c["camera_name"] == "cam%d" % i and c["image_width"] == 2560
    assert c["distortion_model"] == "plumb_bob" and len(c["distortion_coefficients"]["data"]) == 5
    K, P = c["camera_matrix"]["data"], c["projection_matrix"]["data"]
    assert len(K) == 9 and P[0] == K[0] and P[2] == K[2] and P[6] == K[5]
tf = yaml.safe_load(open(d + "/extrinsics.yaml"))["transforms"]
assert [t["child_frame_id"] for t in tf] == ["cam%d_optical_frame" % i for i in range(4)]
for t in tf:
    q = t["transform"]["rotation"]
    assert abs(q["x"] ** 2 + q["y"] ** 2 + q["z"] ** 2 + q["w"] ** 2 - 1) < 1e-12
    assert t["header"]["frame_id"] == "world"
EOF
"$BIN/vsncal" export "$T/cal.yaml" --to opencv-stereo --pair 1,2 -o "$T/stereo.yaml" --quiet
check "opencv-stereo written" grep -q '^F: !!opencv-matrix' "$T/stereo.yaml"

# ---- 5. anipose round trip with aniposelib ----
if [ -x "$VPY" ] && "$VPY" -c "import aniposelib, toml, cv2" 2>/dev/null; then
  "$BIN/vsnsim" --preset sparse:clean=1 --seed 2 --out "$T/clean" --quiet
  "$BIN/vsncal" calibrate "$T/clean" -o "$T/clean.yaml" --quiet
  "$BIN/vsncal" export "$T/clean.yaml" --to anipose -o "$T/calibration.toml" --quiet
  "$BIN/vsncal" export "$T/clean.yaml" --to pose2sim -o "$T/Calib.toml" --quiet
  check "aniposelib triangulates the exported calibration within 1e-6 m" \
    "$VPY" "$H/anipose_roundtrip.py" "$T/clean" "$T/calibration.toml" "$T/Calib.toml" 1e-6
else
  echo "# SKIP anipose round trip: $VPY has no aniposelib (tools/deps.sh makes build/venv from PyPI)"
fi
exit $fail
