# Shared by the live-page tests (tests/host/test_console_*.sh; sourced, never
# run alone): everything of live_lib.sh (the folder $tmp, ok / notok, live_pid,
# the namespace and nsx), and the browser and HTTP helpers.
#   . "$VSN_ROOT/tests/host/console_lib.sh" NAME
#   DRIVER              the headless-Chromium driver (console_browser.py)
#   CHROMIUM            Chromium's path, "" when not installed
#   code CURL_ARGS      the HTTP status of a request made inside the namespace
#   page_url FILE       the live page's URL a vsncal command printed on its
#                       stderr FILE ("vsncal CMD: live page at URL"); waits up
#                       to 10 s, fails (prints nothing) without one
#   interrupt PID       SIGINT, then at most 20 s for PID to end (SIGKILL after)
ROOT=${VSN_ROOT:-$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)}
. "$ROOT/tests/host/live_lib.sh" "$1"
DRIVER=$ROOT/tests/host/console_browser.py
CHROMIUM=$(command -v chromium || command -v chromium-browser || true)
code() { nsx curl -s -o /dev/null -w '%{http_code}' "$@"; }
page_url() {
  local u
  for _ in $(seq 200); do
    u=$(sed -n 's/^vsncal [a-z]*: live page at //p' "$1")
    [ -n "$u" ] && { echo "$u"; return 0; }
    sleep 0.05
  done
  return 1
}
interrupt() {
  kill -INT "$1" 2>/dev/null
  for _ in $(seq 200); do kill -0 "$1" 2>/dev/null || break; sleep 0.1; done
  kill -0 "$1" 2>/dev/null && { echo "# $1 ignored SIGINT: killed"; kill -KILL "$1"; }
}
