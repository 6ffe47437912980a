#!/usr/bin/env bash
# Live capture: `vsnsim --publish` sends the paper's 8 cameras at 100 Hz over
# UDP multicast inside a network namespace this test makes and deletes (no
# traffic leaves loopback), `vsncal capture` receives them in the same
# namespace and stops on SIGINT. No frame may be lost: the captured blobs.csv
# must equal the simulator's, row for row; the kept raw log must give the
# same dataset again through `vsncal capture --log`. Meanwhile bad messages
# (wrong fingerprint, truncated, counts beyond the payload, NaN, outside the
# image, camera id out of range or against the channel, garbage status, a
# foreign channel) arrive on the same network: counted, skipped, harmless.
set -u
BIN=${VSN_BIN:?VSN_BIN not set}
BUILD=${VSN_BUILD:?VSN_BUILD not set}
BADPUB=$BUILD/tests/host/vsn_bad_publisher
. "${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}/tests/host/live_lib.sh" cap
# blobs.csv without its header, frames counted from the first row's, pixels
# to 1/1000 (the messages carry floats; the simulator's CSV may hold doubles).
normalize() { awk -F, 'NR == 1 { next } NR == 2 { f0 = $1 } { print ($1 - f0) "," $2 "," $3 "," $4 }' "$1"; }
# Same rows (frame, camera equal; u, v within 1e-3 px)?
same_rows() {
  [ "$(wc -l <"$1")" -eq "$(wc -l <"$2")" ] &&
    paste -d, "$1" "$2" | awk -F, '$1 != $5 || $2 != $6 || ($3 - $7) ^ 2 > 1e-6 || ($4 - $8) ^ 2 > 1e-6 { bad = 1 } END { exit bad }'
}

FRAMES=1000
PRESET="paper8:frames=$FRAMES"

# The truth: the simulator's own dataset (cameras, wand, blobs.csv).
if "$BIN/vsnsim" --preset "$PRESET" --out "$tmp/sim" --quiet >/dev/null 2>"$tmp/sim.err"; then
  ok "vsnsim writes the reference dataset"
else
  notok "vsnsim writes the reference dataset: $(cat "$tmp/sim.err")"
  exit 1
fi

live_netns_up "live capture" || exit $fail

ip netns exec "$ns" "$BIN/vsncal" capture --cameras "$tmp/sim/cameras" --wand "$tmp/sim/wand.yaml" \
  --lcm-url "$URL" -o "$tmp/live" --quiet >"$tmp/cap.out" 2>"$tmp/cap.err" &
cap_pid=$!
live_pid "$cap_pid"
# The kept log is created just before the subscription.
for _ in $(seq 200); do [ -e "$tmp/live/capture.lcmlog.partial" ] && break; sleep 0.05; done
sleep 0.5
start=$(date +%s.%N)
(sleep 3; ip netns exec "$ns" "$BADPUB" "$URL" 640 480 >"$tmp/bad.out" 2>"$tmp/bad.err") &
bad_pid=$!
live_pid "$bad_pid"
if ip netns exec "$ns" "$BIN/vsnsim" --preset "$PRESET" --publish "$URL" --quiet >/dev/null 2>"$tmp/pub.err"; then
  ok "vsnsim publishes $FRAMES frames of 8 cameras live"
else
  notok "vsnsim --publish: $(cat "$tmp/pub.err")"
fi
secs=$(echo "$(date +%s.%N) - $start" | bc)
wait "$bad_pid"
nbad=$(cat "$tmp/bad.out")
[ -n "$nbad" ] && ok "bad messages published ($nbad)" || notok "bad publisher: $(cat "$tmp/bad.err")"
echo "# published in $secs s"
sleep 1  # the reorder window and the last datagrams
kill -INT "$cap_pid"
wait "$cap_pid"
rc=$?
cap_pid=
[ "$rc" -eq 0 ] && ok "capture stops cleanly on SIGINT" || notok "capture exit $rc: $(cat "$tmp/cap.err")"
echo "# $(cat "$tmp/cap.out" | head -3 | tr '\n' ' ')"

for f in blobs.csv wand.yaml cameras/cam7.yaml capture.lcmlog; do
  [ -s "$tmp/live/$f" ] && ok "dataset has $f" || notok "dataset has $f"
done
[ -e "$tmp/live/capture.lcmlog.partial" ] && notok "partial log left behind"

want=$(($(wc -l <"$tmp/sim/blobs.csv") - 1))
got=$(($(wc -l <"$tmp/live/blobs.csv" 2>/dev/null || echo 1) - 1))
echo "# blob rows: simulator $want, captured $got"
if normalize "$tmp/sim/blobs.csv" >"$tmp/a" && normalize "$tmp/live/blobs.csv" >"$tmp/b" && same_rows "$tmp/a" "$tmp/b"; then
  ok "live capture lost no frame: blobs.csv equals the simulator's ($got rows)"
else
  notok "live capture differs from the simulator ($got rows vs $want): $(diff "$tmp/a" "$tmp/b" | head -5 | tr '\n' ' ')"
fi
grep -q "bad $nbad," "$tmp/cap.out" && ok "all $nbad bad messages counted and skipped" || notok "bad count: $(cat "$tmp/cap.out")"
grep -q "late 0" "$tmp/cap.out" && ok "no late messages" || notok "late messages: $(cat "$tmp/cap.out")"

# The kept raw log reproduces the dataset.
if "$BIN/vsncal" capture --cameras "$tmp/sim" --wand "$tmp/sim/wand.yaml" --log "$tmp/live/capture.lcmlog" \
  -o "$tmp/replay" --quiet >"$tmp/replay.out" 2>"$tmp/replay.err" &&
  normalize "$tmp/replay/blobs.csv" >"$tmp/c" && cmp -s "$tmp/b" "$tmp/c"; then
  ok "the kept log gives the same dataset"
else
  notok "replay of the kept log: $(cat "$tmp/replay.err") $(diff "$tmp/b" "$tmp/c" | head -3 | tr '\n' ' ')"
fi

# Bad invocations: a clear error, non-zero exit, nothing written.
if "$BIN/vsncal" capture --cameras "$tmp/sim/cameras" --wand "$tmp/sim/wand.yaml" \
  --log "$tmp/nonexistent.lcmlog" -o "$tmp/none" --quiet 2>"$tmp/e1"; then
  notok "a missing log is an error"
else
  grep -q "nonexistent.lcmlog" "$tmp/e1" && ok "a missing log is an error naming it" || notok "error text: $(cat "$tmp/e1")"
fi
[ -e "$tmp/none/blobs.csv" ] && notok "nothing written for a missing log"
"$BIN/vsncal" capture --cameras "$tmp/sim/cameras" -o "$tmp/none" 2>/dev/null
[ $? -eq 2 ] && ok "missing --wand is a usage error" || notok "missing --wand is a usage error"
exit $fail
