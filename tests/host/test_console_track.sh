#!/usr/bin/env bash
# The live page of `vsncal track --http`, inside a network namespace this test
# makes and deletes: lcm-logplayer replays a simulated paper8 log of one rigid
# body (5 markers) over UDP multicast at a quarter speed (25 Hz: ASan beside
# Chromium on a loaded machine); track (--bodies, --http on
# 10.200.0.1, an extra address of the namespace's lo) serves the page. While
# the log plays, the state served has the markers near the true body, the
# body measured, every camera "ok", a rate near 25 Hz and a latency; in
# headless Chromium the top view draws the markers, with no console error and
# every request to the server itself. Without the token: 403. No Stop here:
# POST /stop is 404 even with the token.
set -u
BIN=${VSN_BIN:?VSN_BIN not set}
. "${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}/tests/host/console_lib.sh" ctr
ADDR=10.200.0.1
SIM=("$BIN/vsnsim" --preset paper8 --noise 0.2 --quiet)

if "${SIM[@]}" --bodies 1 --frames 200 --log "$tmp/run.lcmlog" --out "$tmp/ds" >/dev/null 2>"$tmp/sim.err" &&
  "${SIM[@]}" --bodies 1 --body-index 0 --static --frames 40 --log "$tmp/still.lcmlog" >/dev/null 2>>"$tmp/sim.err" &&
  "$BIN/vsncal" body define --calib "$tmp/ds/calibration.yaml" --log "$tmp/still.lcmlog" \
    --name drone0 -o "$tmp/drone0.yaml" --quiet >/dev/null 2>>"$tmp/sim.err"; then
  ok "vsnsim and body define: a 2 s log of one body, its calibration and body file"
else
  notok "vsnsim / body define: $(cat "$tmp/sim.err")"
  exit 1
fi
live_netns_up "live page" || exit $fail
nsx ip addr add "$ADDR/32" dev lo

ip netns exec "$ns" "$BIN/vsncal" track --calib "$tmp/ds/calibration.yaml" --lcm-url "$URL" --no-publish \
  --bodies "$tmp/drone0.yaml" --window-ms 1000 --http "$ADDR:8090" --no-monitor \
  >"$tmp/trk.out" 2>"$tmp/trk.err" &
trk_pid=$!
live_pid "$trk_pid"
url=$(page_url "$tmp/trk.err") || url=
case "$url" in
  "http://$ADDR:8090/?token="????????????????????????????????*) ok "track prints the page's URL with a token" ;;
  *) notok "track prints the page's URL: '$url' $(cat "$tmp/trk.err")" ;;
esac
token=${url##*token=}
base="http://$ADDR:8090"
for _ in $(seq 100); do [ "$(code "$base/?token=$token")" = 200 ] && break; sleep 0.1; done
[ "$(code "$base/state")" = 403 ] && ok "non-loopback: /state without the token is 403" || notok "/state without token"
[ "$(code "$base/?token=$token")" = 200 ] && ok "with the token the page is 200" || notok "page with token"
[ "$(code -X POST "$base/stop?token=$token")" = 404 ] && ok "track has no stop: POST /stop is 404" || notok "POST /stop on track"

# The state while the log plays (every 0.3 s), and the page in the browser.
(for _ in $(seq 300); do [ -e "$tmp/page.up" ] && break; sleep 0.1; done
 sleep 0.5; nsx lcm-logplayer -s 0.25 -l "$URL" "$tmp/run.lcmlog" >"$tmp/play.out" 2>&1
 touch "$tmp/played") &
live_pid "$!"
(for _ in $(seq 300); do [ -e "$tmp/page.up" ] && break; sleep 0.1; done
 for _ in $(seq 40); do
   nsx curl -s --max-time 2 "$base/state?token=$token"; echo
   [ -e "$tmp/played" ] && break
   sleep 0.3
 done >"$tmp/states.jsonl") &
poll_pid=$!
live_pid "$poll_pid"
if [ -z "$CHROMIUM" ]; then
  notok "chromium not installed (make deps)"
  touch "$tmp/page.up"
else
  expr='(() => { const t = document.getElementById("top");
    if (!t || document.getElementById("track").hidden) return null;
    return {markers: Number(t.dataset.markers || 0), drawn: t.querySelectorAll("circle.marker").length,
            cams: document.getElementById("trackcams").rows.length - 1}; })()'
  nsx python3 "$DRIVER" "$CHROMIUM" "$url" "$expr" 14 0.25 "$tmp/page.up" >"$tmp/browser.json" 2>"$tmp/browser.err"
fi
wait "$poll_pid"
sleep 1
interrupt "$trk_pid"
wait "$trk_pid"
rc=$?
[ "$rc" -eq 0 ] && ok "track exits 0 on SIGINT" || notok "track exit $rc: $(cat "$tmp/trk.err")"

python3 - "$tmp/states.jsonl" "$tmp/ds/bodies.csv" "${CHROMIUM:+$tmp/browser.json}" "$base" >"$tmp/checks.txt" 2>&1 <<'EOF'
import csv, json, sys
states = []
for line in open(sys.argv[1]):
    line = line.strip()
    if line.startswith("{") and '"mode":"track"' in line:
        states.append(json.loads(line))
def check(name, cond, detail=""):
    print(("ok - " if cond else "not ok - ") + name + ("" if cond else ": " + str(detail)[:400]))
live = [s for s in states if s["markers"]]
check("the state has markers while the log plays (%d of %d snapshots)" % (len(live), len(states)),
      len(live) >= 3, [len(s["markers"]) for s in states])
truth = [(float(r["x"]), float(r["y"]), float(r["z"])) for r in csv.DictReader(open(sys.argv[2]))]
lo = [min(p[k] for p in truth) - 0.2 for k in range(3)]
hi = [max(p[k] for p in truth) + 0.2 for k in range(3)]
inside = all(all(lo[k] <= m["p"][k] <= hi[k] for k in range(3)) for s in live for m in s["markers"])
check("every marker within 0.2 m of the body's true path", live and inside)
check("the body's markers (5) in most snapshots", live and sum(len(s["markers"]) >= 5 for s in live) * 2 > len(live),
      [len(s["markers"]) for s in live])
bodies = [b for s in live for b in s["bodies"]]
check("the body drone0 is measured", bodies and sum(b["name"] == "drone0" and b["state"] == "measured" for b in bodies) * 2 > len(bodies),
      bodies[:2])
check("8 cameras, calibrated, every one ok", live and all(len(s["cameras"]) == 8 and
      all(c["calibrated"] and c["status"] == "ok" for c in s["cameras"]) for s in live[1:]),
      [c["status"] for c in live[-1]["cameras"]] if live else "")
# --no-monitor (with the monitor, track under ASan beside Chromium fell a
# second behind): no monitor state in the cameras' entries.
check("no calibration monitor state with --no-monitor",
      live and all("calib" not in c for s in live for c in s["cameras"]),
      [c.get("calib") for c in live[-1]["cameras"]] if live else "")
rates = [s["rate_hz"] for s in live[1:] if s["rate_hz"] is not None]
check("rate near 25 Hz (%s)" % rates[-3:], rates and all(15 < r < 35 for r in rates[-3:]), rates)
lat = [s["latency_ms"] for s in live if s["latency_ms"] is not None]
# Under ASan on a loaded machine track can fall behind for a while: the
# figure is there, never negative, and small when it keeps up.
check("a host latency figure (%s ms)" % lat[-3:], lat and min(lat) >= 0 and min(lat) < 100, lat)
if len(sys.argv) > 3 and sys.argv[3]:
    r = json.load(open(sys.argv[3]))
    s = [x for x in r["samples"] if isinstance(x, dict)]
    check("the page's top view draws the markers (most %d)" % max([x["drawn"] for x in s] or [0]),
          any(x["drawn"] >= 3 and x["drawn"] == x["markers"] for x in s), s[-3:])
    check("the page lists 8 cameras", any(x["cams"] == 8 for x in s), s[-1:])
    check("no console error or exception", not r["errors"], "; ".join(r["errors"]))
    foreign = [u for u in r["requests"] if not u.startswith(sys.argv[4] + "/")]
    check("every request is the server's own (%d)" % len(r["requests"]), r["requests"] and not foreign, foreign)
EOF
cat "$tmp/checks.txt"
grep -q '^ok' "$tmp/checks.txt" && ! grep -q '^not ok' "$tmp/checks.txt" || fail=1
exit $fail
