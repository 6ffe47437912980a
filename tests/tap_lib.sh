# Shared by the shell tests (sourced, never run alone): the leak check on
# under ASan, a temporary folder $T removed at exit, and TAP lines.
#   . "${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}/tests/tap_lib.sh" NAME
# NAME names the folder /tmp/vsn_NAME.XXXXXX. Then:
#   ok TEXT, notok TEXT   a TAP line (notok sets fail=1)
#   check NAME CMD ...    ok NAME when CMD succeeds, else notok NAME
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1}
T=$(mktemp -d "/tmp/vsn_$1.XXXXXX")
trap 'rm -rf "$T"' EXIT
fail=0
ok() { echo "ok - $1"; }
notok() {
  echo "not ok - $1"
  fail=1
}
check() {
  local name=$1
  shift
  if "$@"; then ok "$name"; else notok "$name"; fi
}
