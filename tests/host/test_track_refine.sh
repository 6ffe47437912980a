#!/usr/bin/env bash
# vsncal track --refine-continuously from the command line (issue 18), end to
# end: a paper8 log (5-marker body, 0.2 px) of 40 s with cameras 2 and 5
# drifting at the issue's 0.05 deg/min (vsnsim --drift). Without the
# refinement the monitor flags a drifting camera (the drift outgrows its
# noise); with it the drift filter's corrections follow the two cameras, no
# camera is flagged, no camera that does not drift is corrected, and the
# poses taken are within 1.3x their bound: the rotation error of every
# correction (the calibration-NNNN.yaml it wrote against camera_poses.csv at
# that trigger), RMS, against the sd the summary prints (the drift filter's,
# given the other cameras).
set -u
BIN=${VSN_BIN:-build/asan/bin}
# The simulator and the run without the refinement (the control) on the
# release binaries when there are (ASan time goes to the run under test).
REL=${VSN_RELEASE_BIN:-$BIN}
[ -x "$REL/vsncal" ] && [ -x "$REL/vsnsim" ] || REL=$BIN
. "${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}/tests/tap_lib.sh" track_refine
# check NAME "SHELL TEXT": the text evaluated (tap_lib.sh's check takes a command)
check() { if eval "$2"; then ok "$1"; else notok "$1"; fi; }

"$REL/vsnsim" --preset paper8 --rigid-body 5 --frames 4000 --noise 0.2 --drift 2:0.05 --drift 5:0.05 \
  --log "$T/drift.lcmlog" --out "$T/ds" --quiet >"$T/sim.txt" 2>&1
check "vsnsim --drift writes the log and the true poses" \
  "[ -s '$T/drift.lcmlog' ] && [ -s '$T/ds/camera_poses.csv' ]"

mkdir -p "$T/plain"
"$REL/vsncal" track --calib "$T/ds/calibration.yaml" --log "$T/drift.lcmlog" \
  --calib-dir "$T/plain" >"$T/plain.txt" 2>&1
grep -E '^  cam[0-9]+ (ok|suspect|bumped|recovering) ->' "$T/plain.txt" | head -3 | sed 's/^/# without: /'
check "without the refinement the monitor flags a drifting camera" \
  "grep -Eq '^  cam[25] ok -> suspect' '$T/plain.txt'"

mkdir -p "$T/cd"
"$BIN/vsncal" track --calib "$T/ds/calibration.yaml" --log "$T/drift.lcmlog" --refine-continuously \
  --calib-dir "$T/cd" >"$T/out.txt" 2>&1
rc=$?
grep -v '^  *[0-9]\|calibration-0' "$T/out.txt" | sed 's/^/# /'
check "track --refine-continuously exits 0" "[ $rc -eq 0 ]"
n=$(sed -n 's/^refinement: \([0-9]*\) windows solved.*/\1/p' "$T/out.txt")
check "the summary counts the windows solved (${n:-none}, a job every 2 s of 40 s)" "[ '${n:-0}' -ge 15 ]"
check "no camera is flagged" "! grep -Eq '^  cam[0-9]+ ok -> suspect' '$T/out.txt'"
k=$(grep -Ec '^  cam[25] refined at trigger' "$T/out.txt")
check "the drifting cameras are corrected ($k corrections)" "[ '$k' -ge 3 ]"
check "no camera that does not drift is corrected" \
  "! grep -Eq '^  cam[013467] refined at trigger' '$T/out.txt'"

# Every correction's pose against the truth at its trigger.
cat >"$T/err.py" <<'EOF'
import glob, math, re, sys
out_txt, cd, truth_csv = sys.argv[1:4]
def rot(path, cam):
    text = open(path).read()
    m = re.search(r"^cam%d:\n((?:   .*\n|      .*\n)+)" % cam, text, re.M)
    b = re.search(r"^   R: !!opencv-matrix\n(?:      .*\n)*?      data: \[([^\]]*)\]", m.group(1), re.M)
    return [float(x) for x in b.group(1).replace("\n", " ").split(",")]
def quat_to_R(w, x, y, z):
    return [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w),
            2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
            2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]
truth = {}
for line in open(truth_csv).read().splitlines()[1:]:
    v = line.split(",")
    truth.setdefault(int(v[1]), []).append((int(v[0]), [float(a) for a in v[2:6]]))
def truth_R(cam, trigger):  # the quaternions interpolated (the drift is linear in the angle)
    rows = sorted(truth[cam])
    lo = max([r for r in rows if r[0] <= trigger] or [rows[0]])
    hi = min([r for r in rows if r[0] >= trigger] or [rows[-1]])
    f = 0 if hi[0] == lo[0] else (trigger - lo[0]) / (hi[0] - lo[0])
    s = 1 if sum(a * b for a, b in zip(lo[1], hi[1])) >= 0 else -1
    q = [a + f * (s * b - a) for a, b in zip(lo[1], hi[1])]
    n = math.sqrt(sum(a * a for a in q))
    return quat_to_R(*[a / n for a in q])
def angle(R1, R2):
    tr = sum(R1[3 * i + k] * R2[3 * i + k] for i in range(3) for k in range(3))
    return math.degrees(math.acos(max(-1.0, min(1.0, (tr - 1) / 2))))
events = [(int(m.group(1)), int(m.group(2)), float(m.group(3))) for m in re.finditer(
    r"^  cam(\d+) refined at trigger (\d+) .*\(rotation sd ([0-9.]+) deg\)", open(out_txt).read(), re.M)]
files = sorted(glob.glob(cd + "/calibration-*.yaml"))
changed = [[int(c) for c in re.findall(r"^   - (\d+)", open(f).read().split("changed_cameras:")[1], re.M)]
           for f in files]
e2 = b2 = 0
seen = {}
for cam, trigger, sd in events:
    k = seen.get(cam, 0)
    seen[cam] = k + 1
    mine = [f for f, ch in zip(files, changed) if cam in ch]
    e = angle(rot(mine[k], cam), truth_R(cam, trigger))
    e2 += e * e
    b2 += sd * sd
    print("# cam%d at trigger %d: rotation error %.4f deg, sd %.4f deg" % (cam, trigger, e, sd))
print("%.4f %.4f %d" % (math.sqrt(e2 / len(events)), math.sqrt(b2 / len(events)), len(events)))
EOF
python3 "$T/err.py" "$T/out.txt" "$T/cd" "$T/ds/camera_poses.csv" >"$T/err.txt" 2>&1
grep '^#' "$T/err.txt"
read -r err bound nev <<<"$(grep -v '^#' "$T/err.txt")"
echo "# the poses taken: rotation error RMS ${err:-?} deg over ${nev:-0} corrections, bound ${bound:-?} deg"
check "the corrections' error within 1.3x their bound (${err:-?} vs ${bound:-?} deg)" \
  "awk 'BEGIN{exit !(${nev:-0} >= 3 && ${err:-9} <= 1.3 * ${bound:-0})}'"

"$BIN/vsncal" track --calib "$T/ds/calibration.yaml" --log "$T/drift.lcmlog" --no-monitor \
  --refine-continuously >"$T/e.txt" 2>&1
check "--refine-continuously with --no-monitor: exit 2" "[ $? -eq 2 ] && grep -q 'refine-continuously' '$T/e.txt'"
exit $fail
