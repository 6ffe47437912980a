#!/usr/bin/env bash
# `vsncal track --unsynchronized` through the real binaries (issue 22):
# vsnsim's free-running ring (phases over a frame, rates within +-50 ppm,
# clock offsets within +-2 s, the wand's markers at up to 2.7 m/s) as an
# edges' log, tracked with the true calibration plus the true clocks
# (time_offset_s, time_rate_ppm from truth/clocks.csv); the same scene and
# seed triggered, tracked as before. The CSV's positions against the truth at
# each row's t_realtime_us (the common time on camera 0's clock; the truth
# from a 1 kHz run of the same motion): the free-running error within 1.3x
# the triggered one. Live: the free-running edges published in a test-made
# network namespace, tracked there. Refusals: no clocks in the calibration,
# --bodies with --unsynchronized.
set -u
BIN=${VSN_BIN:-build/asan/bin}
. "${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}/tests/tap_lib.sh" track_unsync_cli
# check NAME "SHELL TEXT": the text evaluated (tap_lib.sh's check takes a command)
check() { if eval "$2"; then ok "$1"; else notok "$1"; fi; }

BASE="ring:cameras=4,radius=4,frames=300,speed=2,noise=0.2"
FREE="$BASE,unsync=1,rate_ppm=50,clock_offset=2"
"$BIN/vsnsim" --preset "$FREE" --seed 5 --out "$T/free" --log "$T/free.lcmlog" --quiet \
  >/dev/null 2>&1 || { notok "vsnsim makes the free-running ring"; exit 1; }
"$BIN/vsnsim" --preset "$BASE" --seed 5 --log "$T/trig.lcmlog" --quiet >/dev/null 2>&1 ||
  { notok "vsnsim makes the triggered ring"; exit 1; }
# The true calibration (the rigid-body mode writes it) and the true motion at 1 kHz.
"$BIN/vsnsim" --preset "$BASE" --seed 5 --rigid-body 3 --frames 2 --out "$T/cal" --quiet \
  >/dev/null 2>&1 || { notok "vsnsim writes the true calibration"; exit 1; }
"$BIN/vsnsim" --preset "$BASE,frames=3000,fps=1000,clean=1" --seed 5 --out "$T/hk" --quiet \
  >/dev/null 2>&1 || { notok "vsnsim writes the 1 kHz truth"; exit 1; }

# The calibration's clocks from truth/clocks.csv (board_c = (1 + k_c) tau +
# O_c; camera 0 the reference): rate = (1 + k_0) / (1 + k_c) - 1, offset =
# O_0 - (1 + rate) O_c.
cat >"$T/clk.py" <<'EOF'
import sys
cal, clocks, out = sys.argv[1:4]
clk = {}
for line in open(clocks).read().splitlines()[1:]:
    v = line.split(",")
    clk[int(v[0])] = (float(v[1]), float(v[2]) * 1e-6)
o0, k0 = clk[0]
res = []
for line in open(cal).read().splitlines():
    res.append(line)
    if line.startswith("cam") and line.endswith(":"):
        oc, kc = clk[int(line[3:-1])]
        rate = (1 + k0) / (1 + kc) - 1
        res += ["   time_offset_s: %.12f" % (o0 - (1 + rate) * oc), "   time_offset_std_s: 0.",
                "   time_rate_ppm: %.9f" % (rate * 1e6), "   time_rate_std_ppm: 0."]
open(out, "w").write("\n".join(res) + "\n")
EOF
python3 "$T/clk.py" "$T/cal/calibration.yaml" "$T/free/truth/clocks.csv" "$T/clocks.yaml"

# RMS 3-D error of a markers CSV against the truth (nearest true marker at
# the row's time): prints rms_mm, rows, largest_mm, the largest true speed.
cat >"$T/err.py" <<'EOF'
import sys, math
truth_path, csv_path, mode, arg = sys.argv[1:5]
tr = []
for line in open(truth_path).read().splitlines()[1:]:
    v = [float(x) for x in line.split(",")]
    tr.append([v[1:4], v[4:7], v[7:10]])
hz, epoch = 1000.0, 1767225600.0
if mode == "unsync":
    l = open(arg).read().splitlines()[1].split(",")
    o0, k0 = float(l[1]), float(l[2]) * 1e-6
def truth_at(tau):
    x = tau * hz
    i = min(max(int(math.floor(x)), 0), len(tr) - 2)
    a = x - i
    return [[(1 - a) * p + a * q for p, q in zip(tr[i][m], tr[i + 1][m])] for m in range(3)]
se, n, worst, speed = 0.0, 0, 0.0, 0.0
lines = open(csv_path).read().splitlines()
assert lines[0] == "trigger,t_realtime_us,id,x,y,z,rms_px,num_cameras,cameras", lines[0]
for line in lines[1:]:
    v = line.split(",")
    k, t_us = int(v[0]), int(v[1])
    p = [float(x) for x in v[3:6]]
    tau = k / float(arg) if mode == "trig" else ((t_us * 1e-6 - epoch) - o0) / (1 + k0)
    if tau < 0 or tau * hz > len(tr) - 2:
        continue
    e = min(math.dist(p, q) for q in truth_at(tau))
    se += e * e
    n += 1
    worst = max(worst, e)
for i in range(len(tr) - 1):
    for m in range(3):
        speed = max(speed, math.dist(tr[i][m], tr[i + 1][m]) * hz)
print("%.4f %d %.4f %.2f" % (math.sqrt(se / max(n, 1)) * 1e3, n, worst * 1e3, speed))
EOF

"$BIN/vsncal" track --calib "$T/cal/calibration.yaml" --log "$T/trig.lcmlog" --csv "$T/trig.csv" \
  --no-monitor >"$T/trig.txt" 2>&1
rc=$?
check "track (triggered) exits 0" "[ $rc -eq 0 ]"
"$BIN/vsncal" track --calib "$T/clocks.yaml" --log "$T/free.lcmlog" --unsynchronized \
  --csv "$T/free.csv" >"$T/free.txt" 2>&1
rc=$?
check "track --unsynchronized exits 0" "[ $rc -eq 0 ]"
sed 's/^/# /' "$T/free.txt"
read -r t_rms t_n t_max speed <<<"$(python3 "$T/err.py" "$T/hk/truth/wand.csv" "$T/trig.csv" trig 100)"
read -r u_rms u_n u_max _ <<<"$(python3 "$T/err.py" "$T/hk/truth/wand.csv" "$T/free.csv" unsync \
  "$T/free/truth/clocks.csv")"
echo "# markers up to ${speed:-?} m/s: triggered ${t_rms:-?} mm RMS (${t_n:-?} markers, largest" \
  "${t_max:-?} mm); free-running ${u_rms:-?} mm (${u_n:-?}, largest ${u_max:-?} mm)"
check "the markers move faster than 2 m/s" "awk 'BEGIN{exit !(${speed:-0} > 2)}'"
check "as many markers as triggered" "awk 'BEGIN{exit !(${u_n:-0} >= 0.97 * ${t_n:-1e9} && ${t_n:-0} > 600)}'"
check "free-running 3-D error within 1.3x the triggered one" \
  "awk 'BEGIN{exit !(${u_rms:-1e9} < 1.3 * ${t_rms:-0})}'"

# ---- live: free-running edges published in a network namespace ----
ns=vsntrkunsync$$
if ip netns add "$ns" 2>/dev/null; then
  trap 'ip netns del "$ns" 2>/dev/null; rm -rf "$T"' EXIT
  ip netns exec "$ns" ip link set lo up
  ip netns exec "$ns" ip route add 224.0.0.0/4 dev lo
  URL="udpm://239.255.76.67:7667?ttl=0"
  ip netns exec "$ns" "$BIN/vsncal" track --calib "$T/clocks.yaml" --lcm-url "$URL" \
    --unsynchronized --no-publish --csv "$T/live.csv" >"$T/live.txt" 2>&1 &
  trk_pid=$!
  sleep 1.5
  ip netns exec "$ns" "$BIN/vsnsim" --preset "$FREE" --seed 5 --publish "$URL" --rate 50 --quiet \
    >/dev/null 2>"$T/pub.err"
  sleep 1
  kill -INT "$trk_pid"
  wait "$trk_pid"
  rc=$?
  ip netns del "$ns"
  check "live track --unsynchronized stops cleanly" "[ $rc -eq 0 ]"
  read -r l_rms l_n l_max _ <<<"$(python3 "$T/err.py" "$T/hk/truth/wand.csv" "$T/live.csv" \
    unsync "$T/free/truth/clocks.csv" 2>/dev/null)"
  echo "# live (free-running edges at half speed): ${l_rms:-?} mm RMS, ${l_n:-?} markers," \
    "largest ${l_max:-?} mm"
  check "live: at least 95 % of the log's markers, within 1.3x the triggered error" \
    "awk 'BEGIN{exit !(${l_n:-0} >= 0.95 * ${u_n:-1e9} && ${l_rms:-1e9} < 1.3 * ${t_rms:-0})}'"
else
  echo "ok - # SKIP live: cannot create a network namespace (not root?)"
fi

# ---- refusals ----
"$BIN/vsncal" track --calib "$T/cal/calibration.yaml" --log "$T/free.lcmlog" --unsynchronized \
  --csv "$T/e1.csv" >"$T/e1.txt" 2>&1
rc=$?
check "--unsynchronized with a calibration without clocks: exit 1" "[ $rc -eq 1 ]"
check "... saying so" "grep -q 'needs the cameras. time_offset_s' '$T/e1.txt'"
check "... and no CSV" "[ ! -e '$T/e1.csv' ]"
"$BIN/vsncal" track --calib "$T/clocks.yaml" --log "$T/free.lcmlog" --unsynchronized \
  --bodies "$T/x.yaml" >"$T/e2.txt" 2>&1
rc=$?
check "--unsynchronized --bodies: usage error (exit 2)" "[ $rc -eq 2 ]"
exit $fail
