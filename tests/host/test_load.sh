#!/usr/bin/env bash
# Load (and, with VSN_LOAD_FRAMES large, soak) test of live capture:
# `vsnsim --publish` sends 32 cameras at 100 Hz with about 30 blobs each
# (the wand plus 27 spurious blobs per camera-frame) over UDP multicast inside
# a network namespace this test makes and deletes; `vsncal capture` receives
# them in the same namespace. It must lose no frame (the captured blobs.csv
# equals the simulator's), its resident memory is sampled every second and
# must stay bounded, and its CPU use is reported.
#   VSN_LOAD_FRAMES=300 (make test, 3 s)   VSN_LOAD_FRAMES=60000 (make soak, 10 min)
set -u
# A load test measures speed: the release binaries when they are built (make
# test builds them), else the build under test.
BIN=${VSN_BIN:?VSN_BIN not set}
[ -n "${VSN_RELEASE_BIN:-}" ] && [ -x "$VSN_RELEASE_BIN/vsncal" ] && [ -x "$VSN_RELEASE_BIN/vsnsim" ] &&
  BIN=$VSN_RELEASE_BIN
FRAMES=${VSN_LOAD_FRAMES:-300}
CAMERAS=${VSN_LOAD_CAMERAS:-32}
SPURIOUS=${VSN_LOAD_SPURIOUS:-27}
tmp=$(mktemp -d /tmp/vsn_load.XXXXXX)
ns=vsn$$
fail=0
cap_pid=
cleanup() {
  [ -n "$cap_pid" ] && kill "$cap_pid" 2>/dev/null
  ip netns del "$ns" 2>/dev/null
  if [ -n "${VSN_LOAD_KEEP:-}" ]; then echo "# kept $tmp"; else rm -rf "$tmp"; fi
}
trap cleanup EXIT
ok() { echo "ok - $1"; }
notok() {
  echo "not ok - $1"
  fail=1
}
normalize() { awk -F, 'NR == 1 { next } NR == 2 { f0 = $1 } { print ($1 - f0) "," $2 "," $3 "," $4 }' "$1"; }

PRESET="ring:cameras=$CAMERAS,frames=$FRAMES,spurious=$SPURIOUS,fps=100"
# A 4 MB socket buffer (the kernel default of 208 kB overflows in bursts of 32
# cameras when the machine is busy; a real host is configured the same way).
URL="udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"

if ! "$BIN/vsnsim" --preset "$PRESET" --out "$tmp/sim" --quiet >/dev/null 2>"$tmp/sim.err"; then
  notok "vsnsim writes the reference dataset: $(cat "$tmp/sim.err")"
  exit 1
fi
rows=$(($(wc -l <"$tmp/sim/blobs.csv") - 1))
echo "# $CAMERAS cameras, $FRAMES frames at 100 Hz, $rows blobs ($(echo "scale=1; $rows / $FRAMES / $CAMERAS" | bc) per camera-frame)"

if ! ip netns add "$ns" 2>/dev/null; then
  echo "ok - # SKIP load test: cannot create a network namespace (not root?)"
  exit 0
fi
ip netns exec "$ns" ip link set lo up
ip netns exec "$ns" ip route add 224.0.0.0/4 dev lo

ip netns exec "$ns" "$BIN/vsncal" capture --cameras "$tmp/sim/cameras" --wand "$tmp/sim/wand.yaml" \
  --lcm-url "$URL" -o "$tmp/live" --quiet --fps 100 ${VSN_LOAD_CAPTURE_ARGS:-} >"$tmp/cap.out" 2>"$tmp/cap.err" &
cap_pid=$!
for _ in $(seq 400); do [ -e "$tmp/live/capture.lcmlog.partial" ] && break; sleep 0.05; done
sleep 0.5

# Resident memory and CPU time of the capture process, once a second.
clk=$(getconf CLK_TCK)
sample() {
  local rss cpu
  rss=$(awk '/^VmRSS:/ { print $2 }' "/proc/$cap_pid/status" 2>/dev/null)
  cpu=$(awk -v c="$clk" '{ print ($14 + $15) / c }' "/proc/$cap_pid/stat" 2>/dev/null)
  [ -n "$rss" ] && echo "$(date +%s.%N) $rss $cpu" >>"$tmp/rss.txt"
}
(while kill -0 "$cap_pid" 2>/dev/null; do sample; sleep 1; done) &
sampler=$!

start=$(date +%s.%N)
if ip netns exec "$ns" "$BIN/vsnsim" --preset "$PRESET" --publish "$URL" --quiet >/dev/null 2>"$tmp/pub.err"; then
  ok "vsnsim publishes $FRAMES frames of $CAMERAS cameras at 100 Hz"
else
  notok "vsnsim --publish: $(cat "$tmp/pub.err")"
fi
secs=$(echo "$(date +%s.%N) - $start" | bc)
# A busy host lags behind: stop once the kept log has not grown for a second.
prev=-1
for _ in $(seq 60); do
  size=$(stat -c %s "$tmp/live/capture.lcmlog.partial" 2>/dev/null || echo 0)
  [ "$size" = "$prev" ] && break
  prev=$size
  sleep 1
done
sample
kill -INT "$cap_pid"
wait "$cap_pid"
rc=$?
cap_pid=
kill "$sampler" 2>/dev/null
wait "$sampler" 2>/dev/null
[ "$rc" -eq 0 ] && ok "capture stops cleanly" || notok "capture exit $rc: $(cat "$tmp/cap.err")"
echo "# published in $secs s; capture: $(head -2 "$tmp/cap.out" | tr '\n' ' ')"

got=$(($(wc -l <"$tmp/live/blobs.csv" 2>/dev/null || echo 1) - 1))
# Same rows in the same order; u, v equal to the float32 the messages carry.
same_blobs() {
  paste -d, "$1" "$2" | awk -F, '$1 != $5 || $2 != $6 || ($3 - $7) ^ 2 > 1e-6 || ($4 - $8) ^ 2 > 1e-6 { bad++ }
    END { exit bad > 0 }' && [ "$(wc -l <"$1")" -eq "$(wc -l <"$2")" ]
}
if normalize "$tmp/sim/blobs.csv" >"$tmp/a" && normalize "$tmp/live/blobs.csv" >"$tmp/b" && same_blobs "$tmp/a" "$tmp/b"; then
  ok "capture kept up: no frame lost ($got of $rows blobs)"
else
  notok "capture lost data: $got of $rows blobs: $(diff "$tmp/a" "$tmp/b" | head -4 | tr '\n' ' ')"
fi

# Memory and CPU over the run.
if [ -s "$tmp/rss.txt" ]; then
  awk -v frames="$FRAMES" -v rows="$rows" '
    NR == 1 { t0 = $1; c0 = $3 }
    { t = $1 - t0; printf "# rss t=%6.1f s  %8d kB  cpu %6.2f s\n", t, $2, $3; last = $2; tl = t; cl = $3
      if (NR == 1 || $2 < min) min = $2; if ($2 > max) max = $2; n++ }
    END { printf "# rss min %d kB, max %d kB over %d samples; capture CPU %.0f %% of one core\n",
                 min, max, n, (tl > 0 ? 100 * (cl - c0) / tl : 0) }' "$tmp/rss.txt" | tee "$tmp/rss.sum" |
    if [ "$FRAMES" -le 2000 ]; then tail -n 1; else cat; fi
  grep -q "capture CPU .* of one core" "$tmp/rss.sum" && ok "soak summary printed" ||
    notok "soak summary printed (awk)"
  max=$(awk '{ if ($2 > m) m = $2 } END { print m + 0 }' "$tmp/rss.txt")
  # Bounded: the process plus at most ~64 bytes per kept blob (the dataset it
  # holds until it writes blobs.csv), whatever the run length.
  limit=$((400 * 1024 + rows * 64 / 1024))
  [ "$max" -le "$limit" ] && ok "capture memory bounded (max $max kB <= $limit kB)" ||
    notok "capture memory $max kB above $limit kB"
else
  notok "no memory samples"
fi
exit $fail
