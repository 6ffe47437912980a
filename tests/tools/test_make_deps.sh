#!/usr/bin/env bash
# Plain `make` on a machine without the build dependencies (issue 17) stops
# with one line naming what is missing, with its Debian package, and "run
# 'make deps'" (exit 2), instead of "lcm-gen: No such file or directory";
# `make clean` and `make deps` still work without them; `make edge` asks only
# for what the edge needs. Run on a copy of the build files (Makefile,
# module.mk files, tools/, proto/) in a temporary folder, with lcm-gen taken
# off PATH, PKG_CONFIG_LIBDIR at a folder without some .pc files, and
# VSN_CERES_CONFIG_DIRS at nothing.
set -u
ROOT=${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}
. "$ROOT/tests/tap_lib.sh" make_deps
unset MAKEFLAGS MFLAGS MAKELEVEL VSN_DEPS_OK

# The copy: what the Makefile reads, and the proto files it generates from.
W="$T/tree"
mkdir -p "$W"
(cd "$ROOT" && cp --parents Makefile */module.mk tests/*/*.mk tools/*.sh proto/*.lcm "$W/") ||
  notok "copy the build files"

# PATH without lcm-gen: every command of PATH but that one.
mkdir -p "$T/bin"
IFS=: read -r -a dirs <<<"$PATH"
for d in "${dirs[@]}"; do
  [ -d "$d" ] && ln -s "$d"/* "$T/bin/" 2>/dev/null
done
rm -f "$T/bin/lcm-gen"
NOGEN_PATH="$T/bin"
# pkg-config folders: empty, and all of this machine's .pc files but opencv4.
mkdir -p "$T/pc_none" "$T/pc_no_opencv"
pkg-config --variable pc_path pkg-config | tr : '\n' | while read -r d; do
  [ -d "$d" ] && cp -n "$d"/*.pc "$T/pc_no_opencv/" 2>/dev/null
done
rm -f "$T/pc_no_opencv/opencv4.pc"

# mk NAME ENV... -- ARGS...: runs make in the copy with the environment given;
# NAME.out, NAME.err, NAME.rc.
mk() {
  local name=$1
  shift
  local envs=()
  while [ "$1" != -- ]; do
    envs+=("$1")
    shift
  done
  shift
  (cd "$W" && env "${envs[@]}" make "$@" >"$T/$name.out" 2>"$T/$name.err")
  echo $? >"$T/$name.rc"
}
rc() { cat "$T/$1.rc"; }
# The one line a missing list must give (the line number is make's).
want_line() { # NAME LIST
  local line
  line=$(cat "$T/$1.err")
  [ "$(wc -l <"$T/$1.err")" -eq 1 ] &&
    [[ "$line" =~ ^Makefile:[0-9]+:\ \*\*\*\ missing:\ (.*)\ —\ run\ \'make\ deps\'\ \(Debian\ 12\)\.\ \ Stop\.$ ]] &&
    [ "${BASH_REMATCH[1]}" = "$2" ] || {
    echo "# stderr of $1: $line"
    return 1
  }
}

ALL="lcm-gen (liblcm-bin), lcm (liblcm-dev), glib-2.0 (libglib2.0-dev), eigen3 (libeigen3-dev), opencv4 (libopencv-dev), cmocka (libcmocka-dev), Ceres (libceres-dev)"
NONE=(PATH="$NOGEN_PATH" PKG_CONFIG_LIBDIR="$T/pc_none" VSN_CERES_CONFIG_DIRS="$T/nothing")

mk plain "${NONE[@]}" --
check "plain make, nothing installed: exit 2 (rc $(rc plain))" [ "$(rc plain)" -eq 2 ]
check "... one line naming all seven, with their packages, and 'make deps'" want_line plain "$ALL"
check "... no 'No such file or directory'" bash -c "! grep -q 'No such file' '$T/plain.err' '$T/plain.out'"
check "... nothing on stdout, nothing built" bash -c "[ ! -s '$T/plain.out' ] && [ ! -e '$W/build/gen' ]"

mk nogen PATH="$NOGEN_PATH" --
check "only lcm-gen missing: exit 2 (rc $(rc nogen))" [ "$(rc nogen)" -eq 2 ]
check "... the line names only it" want_line nogen "lcm-gen (liblcm-bin)"

mk noopencv PKG_CONFIG_LIBDIR="$T/pc_no_opencv" -- -n all
check "only opencv4 missing: the line names only it (rc $(rc noopencv))" \
  want_line noopencv "opencv4 (libopencv-dev)"
mk edge_noopencv PKG_CONFIG_LIBDIR="$T/pc_no_opencv" -- -n edge
check "make edge without opencv4: not refused (rc $(rc edge_noopencv))" \
  bash -c "[ $(rc edge_noopencv) -eq 0 ] && ! grep -q missing: '$T/edge_noopencv.err'"
mk edge_none "${NONE[@]}" -- -n edge
check "make edge, nothing installed: asks for what the edge needs" \
  want_line edge_none "lcm-gen (liblcm-bin), lcm (liblcm-dev), glib-2.0 (libglib2.0-dev)"

mkdir -p "$W/build/release"
mk clean "${NONE[@]}" -- clean
check "make clean, nothing installed: works (rc $(rc clean))" \
  bash -c "[ $(rc clean) -eq 0 ] && [ ! -e '$W/build' ] && ! grep -q missing: '$T/clean.err'"
mk deps "${NONE[@]}" -- -n deps
check "make -n deps, nothing installed: runs tools/deps.sh (rc $(rc deps))" \
  bash -c "[ $(rc deps) -eq 0 ] && grep -q 'tools/deps.sh' '$T/deps.out' && ! grep -q missing: '$T/deps.err'"

mk present -- -n all
check "everything installed: no complaint (rc $(rc present))" \
  bash -c "[ $(rc present) -eq 0 ] && ! grep -q missing: '$T/present.err'"
exit $fail
