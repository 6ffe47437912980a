#!/usr/bin/env bash
# `vsncal capture --http ADDR:PORT --auto-stop --calibrate` in a network
# namespace this test makes and deletes (no traffic leaves it): lcm-logplayer
# replays a simulated paper8 wand log, capture stops when ready, calibrates,
# and its server keeps the page and the report up for --linger seconds.
# Checked: the events go "calibrating" -> "done"; the final /state has the
# verdict (the one printed, the one in calibration.yaml) and the report's
# link; GET /report with the token is DIR/report.html (200), without it 403
# (ADDR is not loopback); in headless Chromium the page shows the verdict and
# the link, and the report opened from it loads nothing from elsewhere, with
# no console error; the exit status is what vsncal calibrate DIR gives.
set -u
BIN=${VSN_BIN:?VSN_BIN not set}
. "${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}/tests/host/console_lib.sh" cal
ADDR=10.200.0.1
FRAMES=500
LINGER=10

"$BIN/vsnsim" --preset "paper8:frames=$FRAMES" --log "$tmp/wand.lcmlog" --out "$tmp/sim" \
  --quiet >/dev/null 2>"$tmp/sim.err" || { notok "vsnsim: $(cat "$tmp/sim.err")"; exit 1; }
live_netns_up "capture --calibrate page" || exit $fail
nsx ip addr add "$ADDR/32" dev lo

nsx "$BIN/vsncal" capture --cameras "$tmp/sim/cameras" --wand "$tmp/sim/wand.yaml" \
  --lcm-url "$URL" -o "$tmp/a" --quiet --http "$ADDR:8080" --auto-stop --calibrate --linger $LINGER \
  --min-frames 60 --min-coverage 0.08 --window-ms 1000 >"$tmp/a.out" 2>"$tmp/a.err" &
a_pid=$!
live_pid "$a_pid"
url=$(page_url "$tmp/a.err") || url=
token=${url##*token=}
base="http://$ADDR:8080"
for _ in $(seq 100); do [ "$(code "$base/state?token=$token")" = 200 ] && break; sleep 0.1; done
[ "$(code "$base/report?token=$token")" = 404 ] && ok "no report before the calibration (404)" || notok "/report before: $(code "$base/report?token=$token")"
nsx curl -s -N --max-time 60 "$base/events?token=$token" >"$tmp/events.txt" 2>/dev/null &
live_pid "$!"

if [ -z "$CHROMIUM" ]; then
  notok "chromium not installed (make deps)"
  (sleep 0.5; nsx lcm-logplayer -s 0.5 -l "$URL" "$tmp/wand.lcmlog" >"$tmp/play.out" 2>&1) &
  live_pid "$!"
else
  (for _ in $(seq 300); do [ -e "$tmp/page.up" ] && break; sleep 0.1; done
   sleep 0.5; nsx lcm-logplayer -s 0.5 -l "$URL" "$tmp/wand.lcmlog" >"$tmp/play.out" 2>&1) &
  live_pid "$!"
  expr='(() => { const v = document.getElementById("calverdict"), a = document.getElementById("reportlink");
    if (!v || document.getElementById("conn").textContent === "connecting…") return null;
    const st = document.getElementById("calbox").hidden ? "" : v.dataset.state || "";
    return {state: st, text: v.textContent, link: a.hidden ? "" : a.href,
            done: st === "done" || st === "failed"}; })()'
  nsx python3 "$DRIVER" "$CHROMIUM" "$url" "$expr" 60 0.1 "$tmp/page.up" >"$tmp/browser.json" 2>"$tmp/browser.err"
  link=$(python3 -c 'import json,sys; s=[x for x in json.load(open(sys.argv[1]))["samples"] if x]; print(s[-1]["link"] if s else "")' "$tmp/browser.json")
  # The report, opened from the page's link, in the browser.
  nsx python3 "$DRIVER" "$CHROMIUM" "${link:-$base/report}" \
    '(() => document.readyState === "complete" ? {title: document.title, svgs: document.querySelectorAll("svg").length, done: true} : null)()' \
    20 0.2 >"$tmp/report.json" 2>"$tmp/report.err"
  python3 - "$tmp/browser.json" "$tmp/report.json" "$base" "$token" >"$tmp/checks.txt" 2>&1 <<'PY'
import json, sys
r, rep, base, token = json.load(open(sys.argv[1])), json.load(open(sys.argv[2])), sys.argv[3], sys.argv[4]
def check(name, cond, detail=""):
    print(("ok - " if cond else "not ok - ") + name + ("" if cond else ": " + str(detail)[:600]))
s = [x for x in r["samples"] if isinstance(x, dict)]
last = s[-1] if s else {}
check("the page shows the calibration's end", last.get("state") == "done", s[-3:])
check("the page shows the verdict (%s)" % last.get("text"), last.get("text", "").startswith("calibrated: "), last)
check("the page links the report with its token", last.get("link") == base + "/report?token=" + token, last)
check("the page: no console error", not r["errors"], r["errors"])
check("the page: every request is the server's own", r["requests"] and
      all(u.startswith(base + "/") for u in r["requests"]), r["requests"])
rs = [x for x in rep["samples"] if isinstance(x, dict)]
check("the report opens from the link (%s)" % (rs[-1]["title"] if rs else None), rs and rs[-1]["svgs"] > 0, rep)
check("the report: no console error", not rep["errors"], rep["errors"])
check("the report: nothing loaded from elsewhere (%d requests)" % len(rep["requests"]),
      rep["requests"] and all(u.startswith(base + "/") for u in rep["requests"]), rep["requests"])
PY
  cat "$tmp/checks.txt"
  grep -qE '^not ok|Traceback|Error' "$tmp/checks.txt" && { fail=1; sed 's/^/# /' "$tmp/browser.err" | tail -5; }
fi

# The server lingers: the final state and the report over HTTP.
for _ in $(seq 600); do grep -q '^wrote .*report.html' "$tmp/a.out" && break; kill -0 "$a_pid" 2>/dev/null || break; sleep 0.1; done
sleep 0.3
nsx curl -s "$base/state?token=$token" >"$tmp/state.json"
nsx curl -s -o "$tmp/served.html" -w '%{http_code}' "$base/report?token=$token" >"$tmp/report.code"
[ "$(cat "$tmp/report.code")" = 200 ] && cmp -s "$tmp/served.html" "$tmp/a/report.html" &&
  ok "GET /report with the token: 200, DIR/report.html" || notok "GET /report: $(cat "$tmp/report.code")"
[ "$(code "$base/report")" = 403 ] && ok "GET /report without the token on $ADDR: 403" || notok "/report without token: $(code "$base/report")"
printed=$(sed -n 's/^verdict: //p' "$tmp/a.out")
python3 - "$tmp/state.json" "$printed" "$tmp/a/calibration.yaml" 2>"$tmp/state.err" <<'PY' && ok "the final /state: finished, the verdict printed ($printed) and the report link" || notok "final state: $(tail -1 "$tmp/state.err")"
import json, re, sys
s = json.load(open(sys.argv[1]))
assert s["finished"] and s["calibration"] == "done", s.get("calibration")
assert s["calibration_verdict"] == sys.argv[2], (s["calibration_verdict"], sys.argv[2])
key = re.search(r"^verdict: (\w+)", open(sys.argv[3]).read(), re.M).group(1)
assert s["calibration_verdict"].startswith(key + " "), key
assert s["report"] == "/report", s["report"]
PY
states=$(grep '^data: ' "$tmp/events.txt" | cut -c7- | python3 -c '
import json, sys
out = []
for line in sys.stdin:
    c = json.loads(line).get("calibration", "")
    if not out or out[-1] != c: out.append(c)
print(" ".join(x or "-" for x in out))')
case "$states" in
  *"calibrating done") ok "the events: $states" ;;
  *) notok "the events' calibration states: '$states'" ;;
esac

# It lingers, then exits by itself with calibrate's status.
t0=$(date +%s)
for _ in $(seq $((LINGER * 10 + 100))); do kill -0 "$a_pid" 2>/dev/null || break; sleep 0.1; done
if kill -0 "$a_pid" 2>/dev/null; then
  notok "capture still running after --linger $LINGER"
  kill -INT "$a_pid"
fi
wait "$a_pid"
rc=$?
"$BIN/vsncal" calibrate "$tmp/a" -o "$tmp/ref.yaml" --quiet 2>/dev/null
ref_rc=$?
[ "$rc" -eq "$ref_rc" ] && ok "exit $rc, as vsncal calibrate DIR" || notok "exit $rc, calibrate's $ref_rc: $(tail -3 "$tmp/a.err")"
[ "$(code "$base/state?token=$token")" = 000 ] && ok "the server is gone after the linger" || notok "server still answers"
exit $fail
