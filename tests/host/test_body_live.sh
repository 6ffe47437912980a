#!/usr/bin/env bash
# vsncal track --bodies live: the edges' messages of 3 simulated bodies
# (vsnsim --bodies, whose true layouts are the body files) replayed in real
# time by lcm-logplayer (at 0.15x, 15 Hz, with a 1 s reorder window: the ASan build keeps up
# beside other tests; at 30 Hz it lost a third of the poses) over UDP
# multicast inside a network namespace this test creates; vsncal track publishes vsn.rigid_body_t on VSN_BODIES,
# recorded by lcm-logger, read back by tools/examples/print_bodies.py (the
# venv's lcm package); stopped by SIGINT.
set -u
# (--no-monitor: the calibration monitor doubles the per-frame work, and under
# ASan beside other tests track then fell behind and lost poses; the monitor
# has its own live test, test_track_monitor_live.sh.)
BIN=${VSN_BIN:-build/asan/bin}
ROOT=${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}
BUILD=${VSN_BUILD:-$ROOT/build}
. "${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}/tests/host/live_lib.sh" body
URL="udpm://239.255.76.68:7668?ttl=0"

if "$BIN/vsnsim" --preset paper8 --bodies 3 --frames 150 --noise 0.2 --log "$tmp/run.lcmlog" \
  --out "$tmp/ds" --quiet >/dev/null 2>"$tmp/sim.err"; then
  ok "vsnsim writes the bodies' log, calibration and layouts"
else
  notok "vsnsim --bodies: $(cat "$tmp/sim.err")"
  exit 1
fi
live_netns_up "live bodies" || exit $fail

ip netns exec "$ns" lcm-logger -q --lcm-url="$URL" --channel=VSN_BODIES "$tmp/bodies.lcmlog" \
  >"$tmp/logger.out" 2>&1 &
log_pid=$!
live_pid "$log_pid"
ip netns exec "$ns" "$BIN/vsncal" track --calib "$tmp/ds/calibration.yaml" --lcm-url "$URL" \
  --bodies "$tmp/ds/body0.yaml,$tmp/ds/body1.yaml,$tmp/ds/body2.yaml" \
  --bodies-csv "$tmp/poses.csv" --window-ms 1000 --no-monitor >"$tmp/trk.out" 2>"$tmp/trk.err" &
trk_pid=$!
live_pid "$trk_pid"
for _ in $(seq 200); do [ -n "$(ls -A "$tmp" | grep partial)" ] && break; sleep 0.05; done
sleep 2  # both subscribed (ASan start-up on a loaded machine)
if ip netns exec "$ns" lcm-logplayer -s 0.15 -l "$URL" "$tmp/run.lcmlog" >"$tmp/play.out" 2>&1; then
  ok "lcm-logplayer replays 150 triggers of 8 cameras live at 15 Hz"
else
  notok "lcm-logplayer: $(cat "$tmp/play.out")"
fi
sleep 2.5  # the reorder window (1 s: ASan beside other tests) and the last datagrams
kill -INT "$trk_pid"
wait "$trk_pid"
rc=$?
trk_pid=
kill -INT "$log_pid" 2>/dev/null
wait "$log_pid" 2>/dev/null
log_pid=
[ $rc -eq 0 ] && ok "vsncal track --bodies stops cleanly on SIGINT" || notok "vsncal track exit $rc: $(cat "$tmp/trk.err")"
sed 's/^/# /' "$tmp/trk.out"
rows=$(($(wc -l <"$tmp/poses.csv" 2>/dev/null || echo 1) - 1))
[ "$rows" -ge 380 ] && ok "poses CSV: $rows poses of 3 bodies in 150 triggers" || notok "poses CSV: only $rows"
n=$(grep -ao VSN_BODIES "$tmp/bodies.lcmlog" 2>/dev/null | wc -l)
[ "$n" -ge 145 ] && ok "$n vsn.rigid_body_t recorded on VSN_BODIES" || notok "only $n messages on VSN_BODIES"
PY="$BUILD/venv/bin/python"
[ -x "$PY" ] || PY="$ROOT/build/venv/bin/python"
if [ -x "$PY" ] && "$PY" -c 'import lcm' 2>/dev/null && [ -f "$ROOT/build/gen/python/vsn/rigid_body_t.py" ]; then
  PYTHONPATH="$ROOT/build/gen/python" "$PY" "$ROOT/tools/examples/print_bodies.py" \
    --url "file://$tmp/bodies.lcmlog?speed=0" >"$tmp/py.txt" 2>"$tmp/py.err"
  good=$(grep -c ' ok pos ' "$tmp/py.txt")
  echo "# print_bodies.py: $(grep -c ' body ' "$tmp/py.txt") body lines, $good measured; $(cat "$tmp/py.err")"
  [ "$good" -ge 380 ] && ok "print_bodies.py reads the recorded poses back" || notok "print_bodies.py: $good poses"
else
  echo "ok - # skip print_bodies.py: no venv with lcm (make deps) or no build/gen/python"
fi
exit $fail
