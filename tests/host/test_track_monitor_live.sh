#!/usr/bin/env bash
# The calibration monitor live (issue 18): a log of paper8 with camera 3
# bumped by 0.5 deg and 5 mm at trigger 300 (vsnsim --bump) replayed in real
# time by lcm-logplayer over UDP multicast inside a network namespace this
# test creates (and deletes); vsncal track publishes vsn.calib_status_t on
# VSN_CALIB_STATUS, recorded by lcm-logger: camera 3 goes suspect -> bumped
# -> recovering -> ok, no other camera leaves ok.
set -u
BIN=${VSN_BIN:-build/asan/bin}
ROOT=${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}
. "${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}/tests/host/live_lib.sh" mon

# 8 s at 100 Hz, replayed at a quarter speed (under ASan beside other tests track
# fell behind at 100 Hz, and at half speed it handled 461 of 800 frames once).
if "$BIN/vsnsim" --preset paper8 --rigid-body 5 --frames 800 --noise 0.2 --bump 3:300:0.5:5 \
  --log "$tmp/bump.lcmlog" --out "$tmp/ds" --quiet >/dev/null 2>"$tmp/sim.err"; then
  ok "vsnsim writes the log with camera 3 bumped at trigger 300"
else
  notok "vsnsim --bump: $(cat "$tmp/sim.err")"
  exit 1
fi
live_netns_up "live monitoring" || exit $fail

ip netns exec "$ns" lcm-logger -q --lcm-url="$URL" --channel=VSN_CALIB_STATUS "$tmp/status.lcmlog" \
  >"$tmp/logger.out" 2>&1 &
log_pid=$!
live_pid "$log_pid"
ip netns exec "$ns" "$BIN/vsncal" track --calib "$tmp/ds/calibration.yaml" --lcm-url "$URL" \
  --window-ms 1000 --status-csv "$tmp/status.csv" >"$tmp/trk.out" 2>"$tmp/trk.err" &
trk_pid=$!
live_pid "$trk_pid"
for _ in $(seq 200); do ls -a "$tmp" | grep -q '^\.status\.csv\..*\.partial$' && break; sleep 0.05; done
sleep 2  # both subscribed (ASan start-up on a loaded machine)
if ip netns exec "$ns" lcm-logplayer -s 0.25 -l "$URL" "$tmp/bump.lcmlog" >"$tmp/play.out" 2>&1; then
  ok "lcm-logplayer replays 8 s of 8 cameras live (at a quarter speed)"
else
  notok "lcm-logplayer: $(cat "$tmp/play.out")"
fi
sleep 2  # the reorder window and the last datagrams
kill -INT "$trk_pid"
wait "$trk_pid"
rc=$?
trk_pid=
kill -INT "$log_pid" 2>/dev/null
wait "$log_pid" 2>/dev/null
log_pid=
[ $rc -eq 0 ] && ok "vsncal track stops cleanly on SIGINT" || notok "vsncal track exit $rc: $(cat "$tmp/trk.err")"
sed 's/^/# /' "$tmp/trk.out"
states=$(python3 "$ROOT/tests/host/calib_status_states.py" "$tmp/status.lcmlog" 3)
echo "# cam3 in vsn.calib_status_t: $states"
[ "$states" = "ok suspect bumped recovering ok" ] && ok "cam3: ok -> suspect -> bumped -> recovering -> ok" \
  || notok "cam3's states: '$states'"
others=1
for c in 0 1 2 4 5 6 7; do
  s=$(python3 "$ROOT/tests/host/calib_status_states.py" "$tmp/status.lcmlog" $c)
  [ "$s" = "ok" ] || { others=0; echo "# cam$c: $s"; }
done
[ $others -eq 1 ] && ok "the other cameras stay ok" || notok "another camera left ok"
n=$(grep -ao VSN_CALIB_STATUS "$tmp/status.lcmlog" 2>/dev/null | wc -l)
[ "$n" -ge 8 ] && ok "$n vsn.calib_status_t received (about once a second and at changes)" \
  || notok "only $n vsn.calib_status_t"
[ -s "$tmp/ds/calibration-0001.yaml" ] && ok "calibration-0001.yaml written beside the calibration" \
  || notok "no calibration-0001.yaml"
exit $fail
