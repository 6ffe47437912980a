#!/usr/bin/env bash
# --version on every binary: exit 0, "<name> <version>", one version string
# for all three (the Makefile's, with `git describe` when built from git);
# `make install` installs the binaries stripped (run against the release
# build when the runner gives VSN_RELEASE_BIN and the tree has its Makefile).
set -u
BIN=${VSN_BIN:?VSN_BIN not set}
ROOT=${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}
T=$(mktemp -d /tmp/vsn_version.XXXXXX)
trap 'rm -rf "$T"' EXIT
fail=0
ok() { echo "ok - $1"; }
notok() {
  echo "not ok - $1"
  fail=1
}
versions=""
for b in vsn-edge vsncal vsnsim; do
  out=$("$BIN/$b" --version 2>&1)
  rc=$?
  echo "# $b --version: $out"
  if [ "$rc" -eq 0 ] && [[ "$out" == "$b "* ]]; then ok "$b --version"; else notok "$b --version (rc $rc)"; fi
  versions="$versions${out#"$b "}"$'\n'
done
n=$(printf '%s' "$versions" | sort -u | grep -c .)
[ "$n" -eq 1 ] && ok "one version string for all" || notok "one version string for all ($n)"
if desc=$(git -C "$ROOT" describe --tags --always 2>/dev/null); then
  printf '%s' "$versions" | head -n 1 | grep -qF "($desc" && ok "the version names the commit ($desc)" ||
    notok "the version names the commit ($desc)"
fi

# ---- make install: stripped binaries ----
REL=${VSN_RELEASE_BIN:-}
if [ -n "$REL" ] && [ -x "$REL/vsncal" ] && [ -f "$ROOT/Makefile" ]; then
  make -s -C "$ROOT" install MODE=release DESTDIR="$T/root" PREFIX=/usr >"$T/install.log" 2>&1
  rc=$?
  [ "$rc" -eq 0 ] || tail -5 "$T/install.log"
  for b in vsn-edge vsncal vsnsim; do
    f="$T/root/usr/bin/$b"
    if [ -x "$f" ] && ! readelf -S "$f" | grep -qE '\.debug_info|\.symtab'; then
      ok "installed $b is stripped ($(stat -c %s "$f") bytes, build $(stat -c %s "$REL/$b"))"
    else
      notok "installed $b is stripped"
    fi
  done
  "$T/root/usr/bin/vsncal" --version >/dev/null && ok "installed vsncal runs" || notok "installed vsncal runs"
fi
exit $fail
