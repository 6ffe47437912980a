#!/usr/bin/env bash
# vsncal track live: the edges' messages of a simulated 5-marker body
# (vsnsim --rigid-body) replayed in real time by lcm-logplayer over UDP
# multicast inside a network namespace this test creates; vsncal track
# subscribes, publishes vsn.markers3d_t on VSN_MARKERS3D (recorded by
# lcm-logger) and writes the CSV; stopped by SIGINT.
set -u
# (--no-monitor: under ASan beside other tests the calibration monitor made
# track fall behind; it has its own live test, test_track_monitor_live.sh.)
BIN=${VSN_BIN:-build/asan/bin}
. "${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}/tests/host/live_lib.sh" trk

if "$BIN/vsnsim" --preset paper8 --rigid-body 5 --frames 300 --log "$tmp/body.lcmlog" \
  --out "$tmp/ds" --quiet >/dev/null 2>"$tmp/sim.err"; then
  ok "vsnsim writes the rigid body's log and calibration"
else
  notok "vsnsim --rigid-body: $(cat "$tmp/sim.err")"
  exit 1
fi
live_netns_up "live tracking" || exit $fail

ip netns exec "$ns" lcm-logger -q --lcm-url="$URL" --channel=VSN_MARKERS3D "$tmp/markers.lcmlog" \
  >"$tmp/logger.out" 2>&1 &
log_pid=$!
live_pid "$log_pid"
ip netns exec "$ns" "$BIN/vsncal" track --calib "$tmp/ds/calibration.yaml" --lcm-url "$URL" \
  --csv "$tmp/m.csv" --no-monitor >"$tmp/trk.out" 2>"$tmp/trk.err" &
trk_pid=$!
live_pid "$trk_pid"
for _ in $(seq 200); do [ -e "$tmp/m.csv.partial" ] && break; sleep 0.05; done
sleep 2  # both subscribed (ASan start-up on a loaded machine)
if ip netns exec "$ns" lcm-logplayer -l "$URL" "$tmp/body.lcmlog" >"$tmp/play.out" 2>&1; then
  ok "lcm-logplayer replays 3 s of 8 cameras live"
else
  notok "lcm-logplayer: $(cat "$tmp/play.out")"
fi
sleep 1.5  # the reorder window and the last datagrams
kill -INT "$trk_pid"
wait "$trk_pid"
rc=$?
trk_pid=
kill -INT "$log_pid" 2>/dev/null
wait "$log_pid" 2>/dev/null
log_pid=
[ $rc -eq 0 ] && ok "vsncal track stops cleanly on SIGINT" || notok "vsncal track exit $rc: $(cat "$tmp/trk.err")"
echo "# $(cat "$tmp/trk.out")"
rows=$(($(wc -l <"$tmp/m.csv" 2>/dev/null || echo 1) - 1))
[ "$rows" -ge 1400 ] && ok "CSV: $rows markers in 300 triggers" || notok "CSV: only $rows markers"
ids=$(tail -n +2 "$tmp/m.csv" | cut -d, -f3 | sort -u | tr '\n' ' ')
[ "$ids" = "0 1 2 3 4 " ] && ok "identities 0..4" || notok "identities: $ids"
n3d=$(grep -ao VSN_MARKERS3D "$tmp/markers.lcmlog" 2>/dev/null | wc -l)
[ "$n3d" -ge 290 ] && ok "$n3d vsn.markers3d_t received on VSN_MARKERS3D" || notok "nothing on VSN_MARKERS3D"
exit $fail
