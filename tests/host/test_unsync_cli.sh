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

# ---- capture --unsynchronized: from a log, and live in a network namespace ----
# The captured blobs.csv against the simulator's: rows matched by (camera,
# frame) with u, v equal and t shifted by one constant (the capture counts
# t from its first message); prints the matched fraction and the spread.
cat >"$T/rows.py" <<'PYEOF'
import sys
def rows(path):
    out = {}
    lines = open(path).read().splitlines()
    assert lines[0] == "frame,camera,u,v,t", lines[0]
    for line in lines[1:]:
        f, c, u, v, t = line.split(",")
        out.setdefault((int(c), int(f)), []).append((float(u), float(v), float(t)))
    return out
sim, cap = rows(sys.argv[1]), rows(sys.argv[2])
shift, spread, matched, total = None, 0.0, 0, sum(len(r) for r in sim.values())
for key, rs in cap.items():
    if key not in sim:
        continue
    for (u, v, t), (su, sv, st) in zip(rs, sim[key]):
        if abs(u - su) > 1e-3 or abs(v - sv) > 1e-3:
            continue
        d = t - st
        shift = d if shift is None else shift
        spread = max(spread, abs(d - shift))
        matched += 1
print("%.4f %.2e" % (matched / max(total, 1), spread))
PYEOF
"$BIN/vsnsim" --preset "$SPEC" --seed 7 --log "$T/free.lcmlog" --quiet >/dev/null 2>&1
"$BIN/vsncal" capture --cameras "$T/ds/cameras" --wand "$T/ds/wand.yaml" --log "$T/free.lcmlog" \
  --unsynchronized -o "$T/cap" --quiet >"$T/cap.txt" 2>&1
rc=$?
check "capture --log --unsynchronized exits 0" "[ $rc -eq 0 ]"
read -r frac spread <<<"$(python3 "$T/rows.py" "$T/ds/blobs.csv" "$T/cap/blobs.csv" 2>&1)"
echo "# from the log: ${frac:-?} of the simulator's rows, t spread ${spread:-?} s"
check "every row of the log, each camera's own frame and board time" \
  "awk 'BEGIN{exit !(${frac:-0} == 1 && ${spread:-1} < 2e-6)}'"
"$BIN/vsncal" calibrate "$T/cap" --unsynchronized -o "$T/cap.yaml" --quiet >/dev/null 2>&1
out=$(python3 "$T/cmp.py" "$T/ds" "$T/cap.yaml" "$T/crb.txt")
read -r nsig dstd <<<"$(echo "$out" | grep -v '^#')"
check "the captured dataset calibrates as well (offsets within 3.5 bounds: ${nsig:-?})" \
  "awk 'BEGIN{exit !(${nsig:-99} < 3.5)}'"
"$BIN/vsncal" capture --cameras "$T/ds/cameras" --wand "$T/ds/wand.yaml" --log "$T/free.lcmlog" \
  --unsynchronized --triangle "$T/ds/triangle.yaml" -o "$T/cap2" >"$T/e0.txt" 2>&1
rc=$?
check "capture --unsynchronized --triangle: usage error (exit 2)" "[ $rc -eq 2 ]"

ns=vsnunsync$$
if ip netns add "$ns" 2>/dev/null; then
  trap 'ip netns del "$ns" 2>/dev/null; rm -rf "$T"' EXIT
  ip netns exec "$ns" ip link set lo up
  ip netns exec "$ns" ip route add 224.0.0.0/4 dev lo
  URL="udpm://239.255.76.67:7667?ttl=0"
  ip netns exec "$ns" "$BIN/vsncal" capture --cameras "$T/ds/cameras" --wand "$T/ds/wand.yaml" \
    --lcm-url "$URL" --unsynchronized -o "$T/live" --quiet >"$T/live.txt" 2>&1 &
  cap_pid=$!
  for _ in $(seq 200); do [ -e "$T/live/capture.lcmlog.partial" ] && break; sleep 0.05; done
  sleep 0.5
  ip netns exec "$ns" "$BIN/vsnsim" --preset "$SPEC" --seed 7 --publish "$URL" --rate 50 --quiet \
    >/dev/null 2>"$T/pub.err"
  sleep 1
  kill -INT "$cap_pid"
  wait "$cap_pid"
  rc=$?
  check "live capture --unsynchronized stops cleanly" "[ $rc -eq 0 ]"
  read -r frac spread <<<"$(python3 "$T/rows.py" "$T/ds/blobs.csv" "$T/live/blobs.csv" 2>&1)"
  echo "# live (free-running edges at half speed): ${frac:-?} of the rows, t spread ${spread:-?} s"
  check "live: at least 98 % of the rows, t one constant from the boards' clocks" \
    "awk 'BEGIN{exit !(${frac:-0} >= 0.98 && ${spread:-1} < 2e-6)}'"
  ip netns del "$ns"
else
  echo "ok - # SKIP live capture: cannot create a network namespace (not root?)"
fi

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
