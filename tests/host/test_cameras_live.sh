#!/usr/bin/env bash
# The config path end to end, over UDP multicast inside a network namespace
# this test makes and deletes (no traffic leaves loopback): vsn-edge replays
# --images frames with a dim (100 DN) and a bright (200 DN) marker;
# `vsncal cameras` lists it; `vsncal cameras set 3 --threshold 150` is
# confirmed by its status and the dim marker leaves the blobs it publishes;
# an old or repeated sequence is ignored; an exposure request on the file
# source is refused (exit 1, with the edge's reason); hostile configs are
# counted as malformed and never applied; `set all` brings the dim marker back.
set -u
BIN=${VSN_BIN:?VSN_BIN not set}
BUILD=${VSN_BUILD:?VSN_BUILD not set}
SENDER=$BUILD/tests/host/vsn_config_sender
DUMP=$BUILD/tests/edge/vsn_blobs_dump
. "${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}/tests/host/live_lib.sh" cams

# Frames: 64x48, background 10, a 3x3 marker of 100 DN and one of 200 DN.
live_frames "$tmp/frames"

live_netns_up "live cameras" || exit 0

ip netns exec "$ns" "$DUMP" --url "$URL" --timeout-ms 1500 --ready "$tmp/ready" >"$tmp/pub.csv" 2>"$tmp/dump.err" &
dump_pid=$!
live_pid "$dump_pid"
for _ in $(seq 100); do [ -e "$tmp/ready" ] && break; sleep 0.05; done
ip netns exec "$ns" "$BIN/vsn-edge" --images "$tmp/frames" --fps 50 --camera-id 3 --threshold 40 \
  --status-interval 0.2 --lcm-url "$URL" >"$tmp/edge.out" 2>"$tmp/edge.err" &
edge_pid=$!
live_pid "$edge_pid"
sleep 0.5

# 1. The listing.
if nsx "$BIN/vsncal" cameras --lcm-url "$URL" --duration 1 >"$tmp/list1" 2>"$tmp/list1.err"; then
  ok "cameras lists the edges it hears"
else
  notok "cameras: $(cat "$tmp/list1.err")"
fi
grep -q "^camera 3: streaming" "$tmp/list1" && grep -q "threshold 40," "$tmp/list1" &&
  grep -q "vsn-edge" "$tmp/list1" && grep -q "source images:" "$tmp/list1" &&
  ok "camera 3 listed: streaming, threshold 40, source, version" || notok "listing: $(cat "$tmp/list1")"

# 2. A threshold raise, confirmed by the status.
if nsx "$BIN/vsncal" cameras set 3 --threshold 150 --lcm-url "$URL" >"$tmp/set1" 2>"$tmp/set1.err"; then
  ok "cameras set 3 --threshold 150 is confirmed"
else
  notok "cameras set 3 --threshold 150: $(cat "$tmp/set1.err")"
fi
grep -q "camera 3: applied threshold; threshold 150," "$tmp/set1" && ok "the reply names the new threshold" ||
  notok "set reply: $(cat "$tmp/set1")"
nsx "$BIN/vsncal" cameras --lcm-url "$URL" --duration 0.6 >"$tmp/list2" 2>&1
grep -q "threshold 150," "$tmp/list2" && ok "the status shows threshold 150" || notok "status after set: $(cat "$tmp/list2")"
seq=$(sed -n 's/.*last sequence \([0-9]*\).*/\1/p' "$tmp/list2" | head -1)
applied=$(sed -n 's/.*configs: \([0-9]*\) applied.*/\1/p' "$tmp/list2" | head -1)
echo "# config sequence $seq, $applied applied"

# 3. The same sequence again, and an older one, asking threshold 20: ignored.
nsx "$SENDER" "$URL" 3 --replay "$seq" 20 >/dev/null
nsx "$SENDER" "$URL" 3 --replay 1 20 >/dev/null
sleep 0.4
nsx "$BIN/vsncal" cameras --lcm-url "$URL" --duration 0.6 >"$tmp/list3" 2>&1
grep -q "threshold 150," "$tmp/list3" && grep -q "configs: $applied applied, 0 refused, 0 malformed, last sequence $seq" "$tmp/list3" &&
  ok "a repeated or older sequence is ignored" || notok "repeat: $(cat "$tmp/list3")"

# 4. Exposure on the file source: refused, exit 1, the edge's reason printed.
nsx "$BIN/vsncal" cameras set 3 --exposure-us 400 --lcm-url "$URL" >"$tmp/set2" 2>"$tmp/set2.err"
rc=$?
[ "$rc" -eq 1 ] && ok "an exposure request on the file source exits 1" || notok "exposure set exit $rc"
grep -q "camera 3 refused exposure: exposure: the image-file source has no exposure control" "$tmp/set2.err" &&
  ok "the refusal is explained: $(head -1 "$tmp/set2.err")" || notok "refusal text: $(cat "$tmp/set2.err")"

# 5. Hostile configs: counted as malformed, none applied.
nbad=$(nsx "$SENDER" "$URL" 3)
sleep 0.4
nsx "$BIN/vsncal" cameras --lcm-url "$URL" --duration 0.6 >"$tmp/list4" 2>&1
grep -q "refused, $nbad malformed" "$tmp/list4" && grep -q "threshold 150," "$tmp/list4" &&
  ok "all $nbad hostile configs counted as malformed, none applied" || notok "hostile ($nbad): $(cat "$tmp/list4")"

# 6. To every edge: the threshold back down; a later sequence still applies.
if nsx "$BIN/vsncal" cameras set all --threshold 60 --lcm-url "$URL" >"$tmp/set3" 2>"$tmp/set3.err" &&
  grep -q "camera 3: applied threshold; threshold 60," "$tmp/set3"; then
  ok "cameras set all --threshold 60 is confirmed"
else
  notok "set all: $(cat "$tmp/set3") $(cat "$tmp/set3.err")"
fi
sleep 0.5
kill -TERM "$edge_pid"
wait "$edge_pid"
rc=$?
edge_pid=
[ "$rc" -eq 0 ] && ok "vsn-edge stops cleanly" || { notok "vsn-edge exit $rc"; cat "$tmp/edge.err"; }
wait "$dump_pid"  # it stops 4 s after the last message
dump_pid=

# The blobs published: 2 per frame (threshold 40), then only the bright one
# (150), then 2 again (60); the dim marker is the one that goes and comes.
runs=$(awk -F, '{ n[$1]++; if ($3 < 20) dim[$1] = 1 } END { for (f in n) print f, n[f], (f in dim) }' "$tmp/pub.csv" |
  sort -n | awk '{ k = $2 ":" $3; if (k != last) { printf "%s ", k; last = k } }')
echo "# blobs per frame over the run (count:dim marker present): $runs"
[ "$runs" = "2:1 1:0 2:1 " ] && ok "the published blobs follow the threshold (dim marker gone at 150, back at 60)" ||
  notok "blob runs '$runs'"
frames=$(cut -d, -f1 "$tmp/pub.csv" | sort -u | wc -l)
echo "# $frames frames published"
exit $fail
