#!/usr/bin/env bash
# vsncal calibrate --from FILE [--cameras LIST] through the real binaries:
# a camera moved by 10 cm and 1 degree in the given calibration (its pose no
# longer matches the wave) is re-solved with every other camera held at its
# pose: it comes back to the full calibration's pose within 3 standard
# deviations, the held cameras stay exactly where the file put them, the
# world frame is the file's; --from alone refines every camera from the
# file's poses; bad lists and mismatched files are refused.
set -u
BIN=${VSN_BIN:-build/asan/bin}
ROOT=${VSN_ROOT:-.}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fails=0
ok() { echo "ok - $1"; }
bad() { echo "not ok - $1"; fails=$((fails + 1)); }
check() { if eval "$2"; then ok "$1"; else bad "$1"; fi; }

"$BIN/vsnsim" --preset "paper8:frames=1500" --seed 2 --out "$T/ds" --quiet >/dev/null 2>&1 ||
  { bad "vsnsim makes the scene"; exit 1; }
"$BIN/vsncal" calibrate "$T/ds" -o "$T/full.yaml" --quiet >/dev/null 2>&1
check "full calibration" "[ -s '$T/full.yaml' ]"

# Camera poses (centre, rotation) of calibration files, and edits of them.
cat >"$T/poses.py" <<'EOF'
import math, re, sys

def cams(path):
    text = open(path).read()
    out = {}
    for m in re.finditer(r"^(cam\d+):\n((?:   .*\n|      .*\n)+)", text, re.M):
        block = m.group(2)
        def mat(key):
            b = re.search(r"^   %s: !!opencv-matrix\n(?:      .*\n)*?      data: \[([^\]]*)\]" % key, block, re.M)
            return [float(x) for x in b.group(1).replace("\n", " ").split(",")] if b else None
        R, t, s = mat("R"), mat("t"), mat("position_std")
        if R is None or t is None:
            continue
        c = [-(R[0 + i] * t[0] + R[3 + i] * t[1] + R[6 + i] * t[2]) for i in range(3)]
        out[m.group(1)] = (c, R, s or [0, 0, 0])
    return out

def rot_deg(R1, R2):  # angle of R1 R2^T
    tr = sum(R1[3 * i + k] * R2[3 * i + k] for i in range(3) for k in range(3))
    return math.degrees(math.acos(max(-1.0, min(1.0, (tr - 1) / 2))))

op = sys.argv[1]
if op == "move":  # move CAM of IN by (dx, dy, dz) m in its own frame and a rotation about x
    src, dst, cam = sys.argv[2:5]
    d = [float(x) for x in sys.argv[5:8]]
    ang = math.radians(float(sys.argv[8]))
    text = open(src).read()
    m = re.search(r"^%s:\n" % cam, text, re.M)
    def edit(key, fn):
        global text
        b = re.compile(r"(^   %s: !!opencv-matrix\n(?:      .*\n)*?      data: \[)([^\]]*)(\])" % key, re.M).search(text, m.end())
        vals = [float(x) for x in b.group(2).replace("\n", " ").split(",")]
        text = text[:b.start(2)] + ", ".join("%.17g" % v for v in fn(vals)) + text[b.end(2):]
    ca, sa = math.cos(ang), math.sin(ang)
    Rx = [1, 0, 0, 0, ca, -sa, 0, sa, ca]
    mul = lambda A, B: [sum(A[3 * i + k] * B[3 * k + j] for k in range(3)) for i in range(3) for j in range(3)]
    edit("R", lambda R: mul(Rx, R))
    edit("t", lambda t: [sum(Rx[3 * i + k] * t[k] for k in range(3)) + d[i] for i in range(3)])
    open(dst, "w").write(text)
elif op == "diff":  # largest centre (mm) and rotation (deg) difference of the cameras in LIST
    a, b = cams(sys.argv[2]), cams(sys.argv[3])
    names = sys.argv[4].split(",")
    dc = max(math.dist(a[n][0], b[n][0]) for n in names) * 1e3
    dr = max(rot_deg(a[n][1], b[n][1]) for n in names)
    print("%.6f %.6f" % (dc, dr))
elif op == "sigmas":  # |centre A - centre B| / (B's position std) of CAM, per axis, the largest
    a, b, cam = cams(sys.argv[2]), cams(sys.argv[3]), sys.argv[4]
    print("%.3f" % max(abs(a[cam][0][i] - b[cam][0][i]) / max(b[cam][2][i], 1e-9) for i in range(3)))
EOF
PY=python3

$PY "$T/poses.py" move "$T/full.yaml" "$T/moved.yaml" cam3 0.06 -0.05 0.06 1.0
check "cam3 moved in the given file" \
  "[ \"\$($PY '$T/poses.py' diff '$T/full.yaml' '$T/moved.yaml' cam3 | awk '{print (\$1 > 90)}')\" = 1 ]"

# ---- --cameras 3: cam3 re-solved, the others held ----
start=$(date +%s.%N)
"$BIN/vsncal" calibrate "$T/ds" -o "$T/part.yaml" --from "$T/moved.yaml" --cameras 3 \
  >"$T/part.txt" 2>&1
rc=$?
end=$(date +%s.%N)
check "partial recalibration exits 0" "[ $rc -eq 0 ]"
check "its output says which cameras were held" "grep -q 'cam1: held at its pose in' '$T/part.txt'"
check "and how cam3 was found" "grep -q 'cam3: incremental: resection' '$T/part.txt'"
held=cam0,cam1,cam2,cam4,cam5,cam6,cam7
read -r dc dr <<<"$($PY "$T/poses.py" diff "$T/part.yaml" "$T/moved.yaml" "$held")"
echo "# held cameras moved by at most $dc mm, $dr deg"
check "the held cameras stay at the file's poses" "awk 'BEGIN{exit !($dc < 1e-6 && $dr < 1e-4)}'"
read -r dc dr <<<"$($PY "$T/poses.py" diff "$T/part.yaml" "$T/full.yaml" cam3)"
ns=$($PY "$T/poses.py" sigmas "$T/part.yaml" "$T/full.yaml" cam3)
echo "# cam3 re-solved: $dc mm, $dr deg from the full calibration ($ns of its standard deviations)"
check "cam3 back at the full calibration's pose (within 3 sigma)" "awk 'BEGIN{exit !($ns < 3)}'"

# ---- --from alone: every camera refined from the file's poses ----
"$BIN/vsncal" calibrate "$T/ds" -o "$T/refined.yaml" --from "$T/moved.yaml" >"$T/refined.txt" 2>&1
rc=$?
check "refinement exits 0" "[ $rc -eq 0 ]"
read -r dc dr <<<"$($PY "$T/poses.py" diff "$T/refined.yaml" "$T/full.yaml" cam0,cam1,cam2,cam3,cam4,cam5,cam6,cam7)"
echo "# refined from the moved file: at most $dc mm, $dr deg from the full calibration"
check "refinement reaches the full calibration's poses (within 1 mm, 0.05 deg)" \
  "awk 'BEGIN{exit !($dc < 1 && $dr < 0.05)}'"
check "the world frame is the file's" "grep -q '^world_frame: triangle' '$T/refined.yaml'"

# ---- refusals ----
"$BIN/vsncal" calibrate "$T/ds" -o "$T/x.yaml" --from "$T/moved.yaml" --cameras 3,12 \
  >"$T/bad.txt" 2>&1
rc=$?
check "--cameras 12 on 8 cameras: usage error (exit 2)" "[ $rc -eq 2 ]"
check "... naming the camera" "grep -q \"'12' is not a camera\" '$T/bad.txt'"
check "... nothing written" "[ ! -e '$T/x.yaml' ]"
"$BIN/vsnsim" --preset "ring:cameras=6,frames=200" --out "$T/ring" --quiet >/dev/null 2>&1
"$BIN/vsncal" calibrate "$T/ring" -o "$T/x.yaml" --from "$T/full.yaml" >"$T/bad2.txt" 2>&1
rc=$?
check "--from with another camera count: exit 1" "[ $rc -eq 1 ]"
check "... saying so" "grep -q 'has 8 cameras, the dataset 6' '$T/bad2.txt'"
echo "# partial recalibration took $(awk "BEGIN{printf \"%.2f\", $end - $start}") s"

[ "$fails" -eq 0 ] && echo "PASS test_calibrate_from" || echo "FAIL test_calibrate_from ($fails)"
exit "$fails"
