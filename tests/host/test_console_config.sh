#!/usr/bin/env bash
# The live page sets the cameras (POST /config), end to end over UDP
# multicast inside a network namespace this test makes and deletes (no
# traffic leaves it): vsn-edge replays --images frames as camera 0 (threshold
# 40), `vsncal capture --http` listens on the same URL and serves the page on
# the namespace's loopback. Checked: POST /config without the token is 403
# and changes nothing; malformed bodies are 400 with a one-line reason; in
# headless Chromium the page shows camera 0's settings, its form sends
# threshold 150 and the page then shows the edge's status with threshold 150
# and the config applied; a curl POST (camera=all) is seen on /state; an
# exposure request on the file source is shown refused with the edge's reason.
set -u
BIN=${VSN_BIN:?VSN_BIN not set}
. "${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}/tests/host/console_lib.sh" cfg

# Cameras (cam0 made 64x48, the frames' size) and frames: background 10, a
# 3x3 marker of 100 DN and one of 200 DN.
"$BIN/vsnsim" --preset "paper8:frames=5" --out "$tmp/sim" --quiet >/dev/null 2>"$tmp/sim.err" ||
  { notok "vsnsim: $(cat "$tmp/sim.err")"; exit 1; }
sed -i 's/^image_width: .*/image_width: 64/; s/^image_height: .*/image_height: 48/' "$tmp/sim/cameras/cam0.yaml"
live_frames "$tmp/frames"

live_netns_up "page config" || exit 0
# camera 0's edge field $1 on /state ("" before it is heard)
edge_field() {
  nsx curl -s "$base/state" | python3 -c '
import json, sys
s = json.load(sys.stdin)
c = s.get("cameras", [{}])[0]
print(c.get("edge", {}).get(sys.argv[1], ""))' "$1" 2>/dev/null
}
# waits (at most 5 s) for camera 0's edge field $1 to be $2
wait_field() {
  for _ in $(seq 50); do [ "$(edge_field "$1")" = "$2" ] && return 0; sleep 0.1; done
  return 1
}

nsx "$BIN/vsn-edge" --images "$tmp/frames" --fps 50 --camera-id 0 --threshold 40 \
  --status-interval 0.2 --lcm-url "$URL" >"$tmp/edge.out" 2>"$tmp/edge.err" &
edge_pid=$!
live_pid "$edge_pid"
nsx "$BIN/vsncal" capture --cameras "$tmp/sim/cameras" --wand "$tmp/sim/wand.yaml" \
  --lcm-url "$URL" -o "$tmp/cap" --quiet --http 8082 >"$tmp/cap.out" 2>"$tmp/cap.err" &
cap_pid=$!
live_pid "$cap_pid"
url=$(page_url "$tmp/cap.err") || url=
token=${url##*token=}
base="http://127.0.0.1:8082"
wait_field threshold 40 && ok "/state shows camera 0's edge with threshold 40" ||
  notok "no edge status on /state: $(nsx curl -s "$base/state" | cut -c1-300) $(cat "$tmp/cap.err")"

# ---- no token: 403, nothing sent -------------------------------------------
c=$(code -X POST -d 'camera=0&threshold=150' "$base/config")
[ "$c" = 403 ] && ok "POST /config without the token is 403 (on loopback too)" || notok "POST /config without token: $c"
c=$(code -X POST -H "X-Vsn-Token: ${token%?}x" -d 'camera=0&threshold=150' "$base/config")
[ "$c" = 403 ] && ok "POST /config with a wrong token is 403" || notok "wrong token: $c"
sleep 0.8
[ "$(edge_field threshold)" = 40 ] && [ "$(edge_field config_sequence)" = 0 ] &&
  ok "... and nothing reached the edge (threshold 40, no config handled)" ||
  notok "after the refused POST: threshold $(edge_field threshold), sequence $(edge_field config_sequence)"
c=$(code "$base/config?token=$token")
[ "$c" = 405 ] && ok "GET /config is 405" || notok "GET /config: $c"

# ---- malformed bodies: 400 with one line ------------------------------------
bad() {
  local body=$1 want=$2
  local reply
  reply=$(nsx curl -s -w '\n%{http_code}' -X POST -H "X-Vsn-Token: $token" --data-binary "$body" "$base/config")
  local status=${reply##*$'\n'} text
  text=$(printf '%s' "${reply%$'\n'*}")  # its own newline dropped: one line left
  if [ "$status" = 400 ] && [ "$(printf '%s\n' "$text" | wc -l)" -eq 1 ] && printf '%s' "$text" | grep -q "$want"; then
    ok "body '$body': 400, $text"
  else
    notok "body '$body': $status '$text' (want 400 '$want')"
  fi
}
bad 'camera=0&threshold=abc' "threshold 'abc' is not an integer"
bad 'camera=0&threshold=300' "threshold 300 is not in 0..255"
bad 'camera=0' "no setting given"
bad 'threshold=60' "no camera"
bad 'camera=8&threshold=60' "camera '8' is neither"
bad 'camera=0&brightness=3' "unknown setting 'brightness'"
bad 'camera=0&threshold=60&threshold=70' "'threshold' given twice"
bad 'camera=0&mask=forget' "mask 'forget' is neither learn nor clear"
sleep 0.5
[ "$(edge_field config_sequence)" = 0 ] && ok "no malformed body reached the edge" ||
  notok "a malformed body was sent: sequence $(edge_field config_sequence)"

# ---- the page's form: threshold 150, seen applied on the page ---------------
if [ -z "$CHROMIUM" ]; then
  notok "chromium not installed (make deps)"
else
  # Fills the form once camera 0 shows threshold 40, sends it; done once the
  # card shows 150 and the config list says applied.
  expr='(() => { const t = document.getElementById("set0"); if (!t) return null;
    const f = document.getElementById("cfg");
    if (!window.vsnSent && t.dataset.threshold === "40" && !document.getElementById("cfgsend").disabled) {
      window.vsnSent = 1; document.getElementById("cfgcam").value = "0";
      f.elements.threshold.value = "150"; document.getElementById("cfgsend").click(); }
    const out = document.getElementById("cfgout").textContent;
    return {threshold: Number(t.dataset.threshold), sent: !!window.vsnSent, out: out,
            note: document.getElementById("cfgnote").textContent, settings: t.textContent,
            done: t.dataset.threshold === "150" && /cam 0 applied/.test(out)}; })()'
  nsx python3 "$DRIVER" "$CHROMIUM" "$url" "$expr" 30 0.25 >"$tmp/browser.json" 2>"$tmp/browser.err"
  python3 - "$tmp/browser.json" "$base" >"$tmp/checks.txt" 2>&1 <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
base = sys.argv[2]
s = [x for x in r["samples"] if isinstance(x, dict)]
def check(name, cond, detail=""):
    print(("ok - " if cond else "not ok - ") + name + ("" if cond else ": " + detail))
check("the page shows camera 0's settings: threshold 40 first",
      bool(s) and s[0]["threshold"] == 40 and "threshold 40," in s[0]["settings"], str(s[:1]))
check("the form was sent", any(x["sent"] for x in s), str(s[-1:]))
last = s[-1] if s else {}
check("then the page shows threshold 150 from the edge's status (%s)" % last.get("settings", "").strip(),
      last.get("threshold") == 150 and "threshold 150," in last.get("settings", ""), str(last))
check("... and the config applied: %s" % last.get("out", ""), bool(last.get("done")), str(last))
check("no console error or exception", not r["errors"], "; ".join(r["errors"])[:600])
foreign = [u for u in r["requests"] if not u.startswith(base + "/")]
check("every request is the server's own (%d)" % len(r["requests"]), r["requests"] and not foreign,
      str(foreign or r["requests"]))
PY
  cat "$tmp/checks.txt"
  grep -qE '^not ok|Traceback|Error' "$tmp/checks.txt" && { fail=1; sed 's/^/# /' "$tmp/browser.err" | tail -5; }
fi

# ---- curl with the token: camera=all, seen on /state ------------------------
reply=$(nsx curl -s -w '\n%{http_code}' -X POST -H "X-Vsn-Token: $token" -d 'camera=all&threshold=60&min_area=3' "$base/config")
status=${reply##*$'\n'}
[ "$status" = 200 ] && ok "POST /config camera=all with the token: $(printf '%s' "${reply%$'\n'*}")" || notok "POST camera=all: $reply"
wait_field threshold 60 && [ "$(edge_field min_area)" = 3 ] && ok "/state: the edge's status shows threshold 60, min area 3" ||
  notok "after camera=all: threshold $(edge_field threshold), min area $(edge_field min_area)"
seq=$(printf '%s' "${reply%$'\n'*}" | python3 -c 'import json,sys; print(json.load(sys.stdin)["sequence"])' 2>/dev/null)
[ -n "$seq" ] && [ "$(edge_field config_sequence)" = "$seq" ] && ok "the edge handled sequence $seq" ||
  notok "sequence: sent '$seq', edge $(edge_field config_sequence)"

# ---- a refusal, shown with the edge's reason ---------------------------------
[ "$(code -X POST -d 'camera=0&exposure_us=400' "$base/config?token=$token")" = 200 ] &&
  ok "POST exposure_us=400 (?token=) is sent" || notok "POST exposure"
outcome=
for _ in $(seq 50); do
  outcome=$(nsx curl -s "$base/state" | python3 -c '
import json, sys
k = json.load(sys.stdin)["configs"][-1]
o = k["outcomes"][0]
print(k["fields"], o["outcome"], o.get("refused", ""), o.get("reason", ""))' 2>/dev/null)
  case "$outcome" in "exposure refused"*) break ;; esac
  sleep 0.1
done
case "$outcome" in
  "exposure refused exposure exposure: the image-file source has no exposure control"*)
    ok "/state: the exposure config refused, with the edge's reason ($outcome)" ;;
  *) notok "refusal on /state: '$outcome'" ;;
esac

[ "$(code -X POST -H "X-Vsn-Token: $token" "$base/stop")" = 200 ] || notok "POST /stop"
for _ in $(seq 100); do kill -0 "$cap_pid" 2>/dev/null || break; sleep 0.1; done
kill -0 "$cap_pid" 2>/dev/null && { notok "capture did not stop"; kill -KILL "$cap_pid"; } || ok "capture stops on POST /stop"
wait "$cap_pid" 2>/dev/null
kill -TERM "$edge_pid" 2>/dev/null
wait "$edge_pid" 2>/dev/null
exit $fail
