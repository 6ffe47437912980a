#!/usr/bin/env bash
# Benchmark of the live page (--http): does serving it slow capture or
# tracking? (release binaries in $VSN_BIN, JSON in $VSN_BENCH_DIR/console.json)
#   1. capture throughput: `vsncal capture --log` of a simulated paper8 wand log
#      (30000 frames x 8 cameras) as fast as it goes, without --http, with
#      --http and no client, and with 5 Server-Sent-Events clients (curl -N)
#      connected; frames per second of wall time from the start to the end of the
#      input (the summary line), best of 3 interleaved runs.
#   2. tracking latency: `vsncal track --bodies --http` on a live replay
#      (lcm-logplayer, real time, 100 Hz x 8 cameras) inside a network
#      namespace this bench makes and deletes; the host latency (last message
#      of a frame received -> its markers and body out) as the page reports it,
#      read from /state once a second, with no event client and with 5.
# The server binds 127.0.0.1 only (and the namespace's own loopback).
set -u
BIN=${VSN_BIN:-build/bin}
OUT=${VSN_BENCH_DIR:-build/bench}
mkdir -p "$OUT"
T=$(mktemp -d /tmp/vsn_console_bench.XXXXXX)
ns=vsnbench$$
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done
  ip netns del "$ns" 2>/dev/null
  rm -rf "$T"
}
trap cleanup EXIT
FRAMES=${VSN_CONSOLE_BENCH_FRAMES:-30000}

# ---- 1. capture throughput ----
"$BIN/vsnsim" --preset "paper8:frames=$FRAMES" --log "$T/wand.lcmlog" --out "$T/sim" --quiet >/dev/null
# Prints the frames per second of one capture run; $1 = clients (-1: no --http).
capture_fps() {
  local clients=$1 flags=() t0 t1 url i
  [ "$clients" -ge 0 ] && flags=(--http 0)
  rm -rf "$T/out" "$T/cap.err"
  t0=$(date +%s.%N)
  # Line-buffered stdout: the summary line marks the end of the input (the
  # dataset write and the server's stop, up to 2 s in civetweb, come after).
  stdbuf -oL "$BIN/vsncal" capture --cameras "$T/sim/cameras" --wand "$T/sim/wand.yaml" --log "$T/wand.lcmlog" \
    -o "$T/out" --quiet "${flags[@]}" >"$T/cap.out" 2>"$T/cap.err" &
  local cap=$!
  if [ "$clients" -gt 0 ]; then
    for _ in $(seq 400); do
      url=$(sed -n 's/^vsncal capture: live page at //p' "$T/cap.err")
      [ -n "$url" ] && break
      sleep 0.005
    done
    for i in $(seq "$clients"); do
      curl -s -N --max-time 60 "${url%%/\?*}/events" >"$T/ev$i.txt" 2>/dev/null &
      pids+=($!)
    done
  fi
  for _ in $(seq 12000); do grep -q '^frames ' "$T/cap.out" && break; sleep 0.005; done
  t1=$(date +%s.%N)
  wait "$cap"
  local frames
  frames=$(sed -n 's/^frames \([0-9]*\) .*/\1/p' "$T/cap.out")
  if [ "$clients" -gt 0 ]; then
    sleep 0.2
    for i in $(seq "$clients"); do
      [ "$(grep -c '^data: ' "$T/ev$i.txt")" -gt 0 ] || echo "console_bench: client $i got no event" >&2
    done
  fi
  echo "$frames $t0 $t1" | awk '{ printf "%.0f", $1 / ($3 - $2) }'
}
# Interleaved rounds (the machine's load drifts), the best of each.
cap_off=0 cap_0=0 cap_5=0
for _ in 1 2 3; do
  v=$(capture_fps -1); [ "$v" -gt "$cap_off" ] && cap_off=$v
  v=$(capture_fps 0); [ "$v" -gt "$cap_0" ] && cap_0=$v
  v=$(capture_fps 5); [ "$v" -gt "$cap_5" ] && cap_5=$v
done
printf 'capture throughput (%d frames x 8 cameras from a log, best of 3 interleaved runs):\n' "$FRAMES"
printf '  without --http           %8d frames/s\n' "$cap_off"
printf '  --http, no client        %8d frames/s\n' "$cap_0"
printf '  --http, 5 SSE clients    %8d frames/s  (%.1f %% of without)\n' "$cap_5" \
  "$(echo "$cap_5 $cap_off" | awk '{ print 100 * $1 / $2 }')"

# ---- 2. tracking latency ----
trk_none="null"
trk_5="null"
if ip netns add "$ns" 2>/dev/null; then
  ip netns exec "$ns" ip link set lo up
  ip netns exec "$ns" ip route add 224.0.0.0/4 dev lo
  URL="udpm://239.255.76.67:7667?ttl=0"
  SIM=("$BIN/vsnsim" --preset paper8 --noise 0.2 --quiet)
  "${SIM[@]}" --bodies 1 --frames 1000 --log "$T/run.lcmlog" --out "$T/ds" >/dev/null
  "${SIM[@]}" --bodies 1 --body-index 0 --static --frames 40 --log "$T/still.lcmlog" >/dev/null
  "$BIN/vsncal" body define --calib "$T/ds/calibration.yaml" --log "$T/still.lcmlog" --name b0 \
    -o "$T/b0.yaml" --quiet >/dev/null
  # Prints "mean_ms max_ms samples" of one live run with $1 event clients.
  track_latency() {
    local clients=$1 i port=$((8100 + $1))
    ip netns exec "$ns" "$BIN/vsncal" track --calib "$T/ds/calibration.yaml" --lcm-url "$URL" \
      --no-publish --bodies "$T/b0.yaml" --http "$port" --quiet >/dev/null 2>"$T/trk.err" &
    local trk=$!
    for _ in $(seq 200); do grep -q 'live page' "$T/trk.err" && break; sleep 0.05; done
    sleep 1
    for i in $(seq "$clients"); do
      ip netns exec "$ns" curl -s -N --max-time 60 "http://127.0.0.1:$port/events" >/dev/null 2>&1 &
      pids+=($!)
    done
    sleep 0.5
    ip netns exec "$ns" lcm-logplayer -l "$URL" "$T/run.lcmlog" >/dev/null 2>&1 &
    local play=$!
    : >"$T/states.jsonl"
    while kill -0 "$play" 2>/dev/null; do
      sleep 1
      ip netns exec "$ns" curl -s --max-time 2 "http://127.0.0.1:$port/state" >>"$T/states.jsonl"
      echo >>"$T/states.jsonl"
    done
    sleep 0.5
    kill -INT "$trk"
    wait "$trk"
    python3 - "$T/states.jsonl" <<'EOF'
import json, sys
m, x = [], []
for line in open(sys.argv[1]):
    if line.startswith("{") and '"latency_ms"' in line:
        s = json.loads(line)
        if s["latency_ms"] is not None and s["markers"]:
            m.append(s["latency_ms"]); x.append(s["latency_max_ms"])
print("%.3f %.3f %d" % (sum(m) / max(1, len(m)), max(x or [0]), len(m)))
EOF
  }
  read -r n_mean n_max n_samples < <(track_latency 0)
  read -r f_mean f_max f_samples < <(track_latency 5)
  printf 'tracking latency, live 100 Hz x 8 cameras, 1 body (message received -> markers and pose out):\n'
  printf '  no event client          mean %7.3f ms, worst window max %7.3f ms (%d samples)\n' "$n_mean" "$n_max" "$n_samples"
  printf '  5 SSE clients            mean %7.3f ms, worst window max %7.3f ms (%d samples)\n' "$f_mean" "$f_max" "$f_samples"
  trk_none="{\"mean_ms\": $n_mean, \"max_ms\": $n_max, \"samples\": $n_samples}"
  trk_5="{\"mean_ms\": $f_mean, \"max_ms\": $f_max, \"samples\": $f_samples}"
else
  echo "tracking latency: skipped (cannot create a network namespace: not root?)"
fi

cat >"$OUT/console.json" <<EOF
{"capture_frames": $FRAMES,
 "capture_fps": {"without_http": $cap_off, "http_no_client": $cap_0, "http_5_sse_clients": $cap_5},
 "track_latency": {"no_client": $trk_none, "5_sse_clients": $trk_5}}
EOF
echo "wrote $OUT/console.json"
