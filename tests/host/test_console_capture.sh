#!/usr/bin/env bash
# The live page of `vsncal capture --http` in headless Chromium, inside a
# network namespace this test makes and deletes (no traffic leaves it):
# lcm-logplayer replays a simulated paper8 wand log at half speed over UDP
# multicast, capture (--auto-stop) serves the page on 10.200.0.1 (an extra
# address of the namespace's lo, so not loopback: the token is required).
# Checked: 403 without the token, 200 with it; in the browser the coverage
# grid of cam 0 fills as the log plays, "keep waving" first, READY TO
# CALIBRATE once the data is enough, no console error, every request to the
# server itself; --auto-stop then ends the capture before the log ends, with
# the dataset written and the page's last snapshot saying what to run next.
# A second capture on loopback: the page without the token, but POST /stop
# refused (403) without it and obeyed with it.
set -u
BIN=${VSN_BIN:?VSN_BIN not set}
. "${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}/tests/host/console_lib.sh" con
ADDR=10.200.0.1
FRAMES=500

if "$BIN/vsnsim" --preset "paper8:frames=$FRAMES" --log "$tmp/wand.lcmlog" --out "$tmp/sim" \
  --quiet >/dev/null 2>"$tmp/sim.err"; then
  ok "vsnsim writes a $FRAMES-frame wand log"
else
  notok "vsnsim: $(cat "$tmp/sim.err")"
  exit 1
fi
live_netns_up "live page" || exit $fail
nsx ip addr add "$ADDR/32" dev lo

# ---- capture A: non-loopback, --auto-stop, the browser ------------------------
ip netns exec "$ns" "$BIN/vsncal" capture --cameras "$tmp/sim/cameras" --wand "$tmp/sim/wand.yaml" \
  --lcm-url "$URL" -o "$tmp/a" --quiet --http "$ADDR:8080" --auto-stop \
  --min-frames 60 --min-coverage 0.08 --window-ms 1000 >"$tmp/a.out" 2>"$tmp/a.err" &
a_pid=$!
live_pid "$a_pid"
url=$(page_url "$tmp/a.err") || url=
case "$url" in
  "http://$ADDR:8080/?token="????????????????????????????????*) ok "capture prints the page's URL with a token" ;;
  *) notok "capture prints the page's URL: '$url' $(cat "$tmp/a.err")" ;;
esac
token=${url##*token=}
base="http://$ADDR:8080"
for _ in $(seq 100); do [ "$(code "$base/?token=$token")" = 200 ] && break; sleep 0.1; done
[ "$(code "$base/")" = 403 ] && ok "non-loopback: the page without the token is 403" || notok "page without token: $(code "$base/")"
[ "$(code "$base/state")" = 403 ] && ok "non-loopback: /state without the token is 403" || notok "/state without token"
[ "$(code "$base/events")" = 403 ] && ok "non-loopback: /events without the token is 403" || notok "/events without token"
[ "$(code "$base/?token=${token%?}x")" = 403 ] && ok "a wrong token is 403" || notok "a wrong token"
[ "$(code "$base/?token=$token")" = 200 ] && ok "with the token the page is 200" || notok "page with token"
[ "$(code "$base/state?token=$token")" = 200 ] && ok "with the token /state is 200" || notok "/state with token"
ip netns exec "$ns" curl -s -N --max-time 30 "$base/events?token=$token" >"$tmp/events.txt" 2>/dev/null &
live_pid "$!"

if [ -z "$CHROMIUM" ]; then
  notok "chromium not installed (make deps)"
else
  # The log plays once the page is up (Chromium may take seconds to start).
  (for _ in $(seq 300); do [ -e "$tmp/page.up" ] && break; sleep 0.1; done
   sleep 0.5; nsx lcm-logplayer -s 0.5 -l "$URL" "$tmp/wand.lcmlog" >"$tmp/play.out" 2>&1) &
  play_pid=$!
  live_pid "$play_pid"
  # Every 0.25 s: cam 0's covered cells, the verdict, the hints; done once the
  # page says the capture ended.
  expr='(() => { const c = document.getElementById("cam0"); const v = document.getElementById("verdict");
    if (!v || document.getElementById("conn").textContent === "connecting…") return null;
    return {covered: c ? Number(c.dataset.covered) : -1, verdict: v.textContent,
            hints: document.getElementById("hints").children.length,
            done: document.getElementById("conn").textContent === "ended"}; })()'
  nsx python3 "$DRIVER" "$CHROMIUM" "$url" "$expr" 40 0.25 "$tmp/page.up" >"$tmp/browser.json" 2>"$tmp/browser.err"
  wait "$play_pid"
  python3 - "$tmp/browser.json" "$base" >"$tmp/checks.txt" 2>&1 <<'EOF'
import json, sys
r = json.load(open(sys.argv[1]))
base = sys.argv[2]
s = [x for x in r["samples"] if isinstance(x, dict)]
cov = [x["covered"] for x in s if x["covered"] >= 0]
def check(name, cond, detail=""):
    print(("ok - " if cond else "not ok - ") + name + ("" if cond else ": " + detail))
check("the page was sampled", len(s) >= 4, str(r["samples"][:3]))
check("cam 0's coverage grid fills as the log plays (%s)" % sorted(set(cov)),
      len(set(cov)) >= 3 and cov == sorted(cov) and cov[0] < cov[-1], str(cov))
first_ready = next((i for i, x in enumerate(s) if x["verdict"].startswith("READY TO CALIBRATE")), None)
check("READY TO CALIBRATE appears", first_ready is not None, str([x["verdict"] for x in s][-3:]))
check("'keep waving' with hints before it", first_ready is not None and first_ready > 0 and
      any(x["verdict"] == "keep waving" and x["hints"] > 0 for x in s[:first_ready]),
      str([x["verdict"] for x in s][:3]))
check("the page shows the capture ended (--auto-stop)", s and s[-1]["done"], str(s[-1:]))
check("no console error or exception", not r["errors"], "; ".join(r["errors"])[:600])
foreign = [u for u in r["requests"] if not u.startswith(base + "/")]
check("every request is the server's own (%d)" % len(r["requests"]), r["requests"] and not foreign,
      str(foreign or r["requests"]))
EOF
  cat "$tmp/checks.txt"
  grep -qE '^not ok|Traceback|Error' "$tmp/checks.txt" && { fail=1; sed 's/^/# /' "$tmp/browser.err" | tail -5; }
fi

for _ in $(seq 100); do kill -0 "$a_pid" 2>/dev/null || break; sleep 0.1; done
if kill -0 "$a_pid" 2>/dev/null; then
  notok "--auto-stop: capture still running after READY"
  interrupt "$a_pid"
fi
wait "$a_pid"
rc=$?
[ "$rc" -eq 0 ] && ok "capture A exits 0" || notok "capture A exit $rc: $(cat "$tmp/a.err")"
[ -s "$tmp/a/blobs.csv" ] && ok "capture A wrote its dataset" || notok "capture A: no blobs.csv"
frames=$(sed -n 's/^frames \([0-9]*\) .*/\1/p' "$tmp/a.out")
[ -n "$frames" ] && [ "$frames" -lt $((FRAMES - 50)) ] && ok "--auto-stop stopped before the log's end ($frames of $FRAMES frames)" ||
  notok "--auto-stop: $frames frames of $FRAMES: $(cat "$tmp/a.out")"
last=$(grep '^data: ' "$tmp/events.txt" | tail -1 | cut -c7-)
echo "$last" | python3 -c '
import json, sys
s = json.load(sys.stdin)
assert s["mode"] == "capture" and s["finished"] and s["ready"], s.get("verdict")
assert s["next"].startswith("vsncal calibrate "), s["next"]
assert s["end_message"].startswith("wrote "), s["end_message"]
assert len(s["cameras"]) == 8 and all(c["ready"] for c in s["cameras"])
assert all(len(c["trail"]) > 0 for c in s["cameras"]), "a camera without a trail"
' 2>"$tmp/last.err" && ok "the events' last snapshot: finished, ready, what to run next" ||
  notok "last event: $(tail -1 "$tmp/last.err") ($(grep -c '^data: ' "$tmp/events.txt") events)"

# ---- capture B: loopback; reading needs no token, stopping does ----------------
ip netns exec "$ns" "$BIN/vsncal" capture --cameras "$tmp/sim/cameras" --wand "$tmp/sim/wand.yaml" \
  --lcm-url "$URL" -o "$tmp/b" --quiet --http 8081 >"$tmp/b.out" 2>"$tmp/b.err" &
b_pid=$!
live_pid "$b_pid"
url=$(page_url "$tmp/b.err") || url=
case "$url" in
  http://127.0.0.1:8081/?token=*) ok "--http PORT binds 127.0.0.1" ;;
  *) notok "--http PORT: '$url'" ;;
esac
token=${url##*token=}
base="http://127.0.0.1:8081"
for _ in $(seq 100); do [ "$(code "$base/")" = 200 ] && break; sleep 0.1; done
[ "$(code "$base/")" = 200 ] && ok "loopback: the page without the token is 200" || notok "loopback page"
[ "$(code "$ADDR:8081/")" = 000 ] && ok "loopback bind: not reachable on $ADDR" || notok "loopback bind answers on $ADDR"
[ "$(code -X POST "$base/stop")" = 403 ] && ok "loopback: POST /stop without the token is 403" || notok "POST /stop without token"
[ "$(code "$base/stop?token=$token")" = 405 ] && ok "GET /stop is 405" || notok "GET /stop"
sleep 0.5
kill -0 "$b_pid" 2>/dev/null && ok "capture B still running after the refused stops" || notok "capture B stopped without the token"
[ "$(code -X POST -H "X-Vsn-Token: $token" "$base/stop")" = 200 ] && ok "POST /stop with the token is 200" || notok "POST /stop with token"
for _ in $(seq 100); do kill -0 "$b_pid" 2>/dev/null || break; sleep 0.1; done
if kill -0 "$b_pid" 2>/dev/null; then
  notok "capture B did not stop on POST /stop"
  interrupt "$b_pid"
  wait "$b_pid"
else
  wait "$b_pid"
  grep -q "no valid vsn.blob_list_t received" "$tmp/b.err" && ok "capture B stopped like Ctrl-C (nothing received, nothing written)" ||
    notok "capture B: $(cat "$tmp/b.err")"
fi

# A bad address is a usage error.
"$BIN/vsncal" capture --cameras "$tmp/sim/cameras" --wand "$tmp/sim/wand.yaml" --log "$tmp/wand.lcmlog" \
  -o "$tmp/c" --http host.example:80 >/dev/null 2>"$tmp/c.err"
[ $? -eq 2 ] && grep -q "numeric IPv4" "$tmp/c.err" && ok "--http with a host name: usage error" || notok "--http host name: $(cat "$tmp/c.err")"
exit $fail
