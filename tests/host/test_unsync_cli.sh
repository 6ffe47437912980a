#!/usr/bin/env bash
# Free-running cameras through the real binaries (issue 22): vsnsim's
# unsynchronized ring, `vsncal calibrate --unsynchronized` writing every
# camera's time_offset_s and time_offset_std_s, `vsncal crb --unsynchronized`
# printing the bound of the same problem (offsets among the parameters): the
# calibration's offsets are within 3.5 bounds of the truth (truth/clocks.csv)
# and its reported stds within 20 % of the bound; refusals: no t column, a
# flag of the other path.
set -u
BIN=${VSN_BIN:-build/asan/bin}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fails=0
ok() { echo "ok - $1"; }
bad() { echo "not ok - $1"; fails=$((fails + 1)); }
check() { if eval "$2"; then ok "$1"; else bad "$1"; fi; }

SPEC="ring:cameras=3,frames=400,unsync=1,rate_ppm=50,clock_offset=2,speed=1.6,noise=0.3"
"$BIN/vsnsim" --preset "$SPEC" --seed 7 --out "$T/ds" --quiet >/dev/null 2>&1 ||
  { bad "vsnsim makes the free-running ring"; exit 1; }
check "blobs.csv has the t column" "head -1 '$T/ds/blobs.csv' | grep -qx 'frame,camera,u,v,t'"
check "the truth has the clocks" "[ -s '$T/ds/truth/clocks.csv' ]"

"$BIN/vsncal" calibrate "$T/ds" --unsynchronized -o "$T/c.yaml" >"$T/cal.txt" 2>&1
rc=$?
check "calibrate --unsynchronized exits 0" "[ $rc -eq 0 ]"
check "it prints the clocks" "grep -q '^clocks (t_ref = (1 + rate) t + offset' '$T/cal.txt'"
for c in 1 2; do
  check "cam$c has time_offset_s and time_offset_std_s" \
    "awk '/^cam$c:/{f=1;next} /^cam[0-9]+:/{f=0} f && /time_offset_s:/{a=1} f && /time_offset_std_s:/{b=1} END{exit !(a&&b)}' '$T/c.yaml'"
done

"$BIN/vsncal" crb "$T/ds" --sigma 0.3 --unsynchronized >"$T/crb.txt" 2>&1
rc=$?
check "crb --unsynchronized exits 0" "[ $rc -eq 0 ]"
sed 's/^/# /' "$T/crb.txt"
check "it says the linearisation point is the truth" "grep -q 'noise-free solution .* mm from the truth' '$T/crb.txt'"

# The offsets against the truth and the bound. truth/clocks.csv: camera,
# offset_s, rate_ppm, phase_s (board time = (1 + rate) tau + offset); the
# calibration's map t_ref = (1 + r) t + o, compared at each camera's middle.
cat >"$T/cmp.py" <<'EOF'
import re, sys
ds, cal, crb = sys.argv[1:4]
clk = {}
for line in open(ds + "/truth/clocks.csv").read().splitlines()[1:]:
    v = line.split(",")
    clk[int(v[0])] = (float(v[1]), float(v[2]) * 1e-6)
times = {}
for line in open(ds + "/blobs.csv").read().splitlines()[1:]:
    v = line.split(",")
    c, t = int(v[1]), float(v[4])
    lo, hi = times.get(c, (t, t))
    times[c] = (min(lo, t), max(hi, t))
text = open(cal).read()
def val(cam, key):
    m = re.search(r"^cam%d:\n(?:   .*\n)*?   %s: ([-+0-9.eE]+)" % (cam, key), text, re.M)
    return float(m.group(1)) if m else 0.0
bound, period = {}, None
for line in open(crb):
    m = re.match(r"cam(\d+)\s+(\S+)\s+(\S+)\s+(\S+)\s+(\S+)\s+(\S+)\s+(\S+)", line)
    if m:
        bound[int(m.group(1))] = float(m.group(6))
    m = re.search(r"period ([0-9.]+) s", line)
    if m:
        period = float(m.group(1))
o0, r0 = clk[0]
worst_sig, worst_std = 0.0, 0.0
for c in sorted(clk):
    if c == 0:
        continue
    oc, rc = clk[c]
    rate = (1 + r0) / (1 + rc) - 1
    off = o0 - (1 + rate) * oc
    tm = 0.5 * sum(times[c])
    o, r = val(c, "time_offset_s"), val(c, "time_rate_ppm") * 1e-6
    e = (1 + r) * tm + o - ((1 + rate) * tm + off)
    std = val(c, "time_offset_std_s")
    print("# cam%d: offset error %.4f periods, std %.4f, bound %.4f" % (c, e / period, std / period, bound[c] / period))
    worst_sig = max(worst_sig, abs(e) / bound[c])
    worst_std = max(worst_std, abs(std / bound[c] - 1))
print("%.3f %.3f" % (worst_sig, worst_std))
EOF
out=$(python3 "$T/cmp.py" "$T/ds" "$T/c.yaml" "$T/crb.txt")
echo "$out" | grep '^#'
read -r nsig dstd <<<"$(echo "$out" | grep -v '^#')"
check "offsets within 3.5 bounds of the truth (worst ${nsig:-?})" "awk 'BEGIN{exit !(${nsig:-99} < 3.5)}'"
check "reported stds within 20 % of the bound (worst ${dstd:-?})" "awk 'BEGIN{exit !(${dstd:-99} < 0.2)}'"

# ---- refusals ----
"$BIN/vsnsim" --preset "ring:cameras=3,frames=100" --out "$T/trig" --quiet >/dev/null 2>&1
"$BIN/vsncal" crb "$T/trig" --sigma 0.3 --unsynchronized >"$T/e1.txt" 2>&1
rc=$?
check "crb --unsynchronized without t: exit 1" "[ $rc -eq 1 ]"
check "... saying so" "grep -q 'blobs.csv has no t column' '$T/e1.txt'"
"$BIN/vsncal" crb "$T/ds" --sigma 0.3 --time-rates >"$T/e2.txt" 2>&1
rc=$?
check "crb --time-rates alone: usage error (exit 2)" "[ $rc -eq 2 ]"
check "... naming the flag" "grep -q -- '--time-rates needs --unsynchronized' '$T/e2.txt'"
"$BIN/vsncal" crb "$T/ds" --sigma 0.3 --unsynchronized --frames any >"$T/e3.txt" 2>&1
rc=$?
check "crb --unsynchronized --frames any: usage error (exit 2)" "[ $rc -eq 2 ]"
exit $((fails > 0))
