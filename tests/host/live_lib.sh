# Shared by the live tests (sourced, never run alone): a temporary folder,
# ok / notok (TAP lines; notok sets fail=1), the background processes to stop
# at exit, and the network namespace in which live LCM multicast runs (the
# project's network rule: multicast never in the machine's own namespace).
#   . "$VSN_ROOT/tests/host/live_lib.sh" NAME
# NAME (letters, a few) names the folder /tmp/vsn_NAME.XXXXXX and the
# namespace vsnNAME<pid>. Then:
#   live_pid PID        stop PID at exit (a capture, a player, a browser, ...)
#   live_netns_up WHAT  create the namespace with lo up and the multicast
#                       route; when it cannot (not root) prints an
#                       "ok - # SKIP WHAT" line and returns 1
#   nsx CMD ...         run CMD inside the namespace
#   live_frames DIR     PGM frames for vsn-edge --images: DIR/f000000..f001500.pgm,
#                       64x48, background 10, a 3x3 marker of 100 DN at x 10, y 20
#                       and one of 200 DN at x 40, y 10 (hard links of one frame)
# At exit the processes are stopped, the namespace deleted and the folder
# removed (kept with KEEP=1).
tmp=$(mktemp -d "/tmp/vsn_$1.XXXXXX")
ns="vsn$1$$"

fail=0
live_pids=()
URL="udpm://239.255.76.67:7667?ttl=0"
ok() { echo "ok - $1"; }
notok() {
  echo "not ok - $1"
  fail=1
}
live_pid() { live_pids+=("$1"); }
nsx() { ip netns exec "$ns" "$@"; }
live_netns_up() {
  if ! ip netns add "$ns" 2>/dev/null; then
    echo "ok - # SKIP $1: cannot create a network namespace (not root?)"
    return 1
  fi
  nsx ip link set lo up && nsx ip route add 224.0.0.0/4 dev lo
}
live_frames() {
  mkdir -p "$1"
  LC_ALL=C awk 'BEGIN {
    printf "P5\n64 48\n255\n";
    for (y = 0; y < 48; y++) for (x = 0; x < 64; x++) {
      v = 10;
      if (x >= 10 && x < 13 && y >= 20 && y < 23) v = 100;
      if (x >= 40 && x < 43 && y >= 10 && y < 13) v = 200;
      printf "%c", v;
    } }' >"$1/f000000.pgm"
  local i
  for i in $(seq 1 1500); do ln "$1/f000000.pgm" "$1/$(printf 'f%06d' "$i").pgm"; done
}
live_cleanup() {
  local p
  for p in "${live_pids[@]}"; do kill "$p" 2>/dev/null; done
  ip netns del "$ns" 2>/dev/null
  [ -n "${KEEP:-}" ] || rm -rf "$tmp"
}
trap live_cleanup EXIT
