#!/usr/bin/env bash
# Installs every Debian 12 package that the build, the tests, the demo and the
# benchmarks need. A quick no-op when they are all present (checked with dpkg).
#
#   tools/deps.sh          host packages and the arm64 cross toolchain
#   VSN_NO_CROSS=1 tools/deps.sh   skip the arm64 cross-build packages
#   VSN_NO_VENV=1 tools/deps.sh    skip the Python venv of the interop tests
# The venv (build/venv, from PyPI: lcm for tools/examples/print_bodies.py in
# tests/host/test_body_cli.sh, aniposelib for the anipose round trip of
# tests/host/test_interop_cli.sh, PyYAML and toml to parse the exported files)
# is made once; a failed pip install is reported, not fatal: that test then
# skips its aniposelib part and says why.
set -euo pipefail

HOST_PKGS=(
  build-essential pkg-config
  liblcm-dev liblcm-bin libglib2.0-dev
  libeigen3-dev libceres-dev
  libopencv-dev
  libcmocka-dev
  libcivetweb-dev
  libv4l-dev libcamera-dev libcamera-v4l2
  clang libclang-rt-14-dev clang-format cppcheck
  iproute2 procps
  chromium
  python3-venv python3-yaml
  help2man man-db
)
CROSS_PKGS=(
  gcc-aarch64-linux-gnu qemu-user-static libc6-dev-arm64-cross
  libcmocka-dev:arm64 libglib2.0-0:arm64
)
# liblcm1 and liblcm-dev are not Multi-Arch: same, so installing their arm64
# builds with apt would remove the amd64 ones (and lcm-gen with them). The
# arm64 liblcm is unpacked from Debian's own .deb into a private sysroot
# instead; the headers are the host's (they are architecture-independent).
ARM64_SYSROOT=${VSN_ARM64_SYSROOT:-/opt/vsncal/sysroot-arm64}

ROOT=$(cd "$(dirname "$0")/.." && pwd)
VENV=${VSN_VENV:-$ROOT/build/venv}
VENV_PKGS="aniposelib==0.8.0 toml pyyaml lcm==1.5.3"
# Makes the venv unless it already holds VENV_PKGS (its stamp file says so).
make_venv() {
  [ -n "${VSN_NO_VENV:-}" ] && return 0
  [ -f "$VENV/.vsn-packages" ] && [ "$(cat "$VENV/.vsn-packages")" = "$VENV_PKGS" ] && return 0
  echo "deps: python venv $VENV: $VENV_PKGS"
  rm -rf "$VENV"
  mkdir -p "$(dirname "$VENV")"
  if /usr/bin/python3 -m venv "$VENV" && "$VENV/bin/pip" install -q $VENV_PKGS; then
    echo "$VENV_PKGS" >"$VENV/.vsn-packages"
  else
    echo "deps: WARNING: the python venv could not be made (pip install $VENV_PKGS failed);" \
      "the interop test skips its aniposelib round trip" >&2
  fi
}

NATIVE=$(dpkg --print-architecture)
# Prints each named package that is not installed. A plain name must be
# installed for the native architecture (or be Architecture: all); a name
# with ":arch" for that architecture.
missing() {
  local p name arch
  for p in "$@"; do
    name=${p%%:*}
    arch=$NATIVE
    [ "$name" != "$p" ] && arch=${p#*:}
    dpkg-query -W -f='${db:Status-Status} ${Architecture}\n' "$name" 2>/dev/null |
      grep -qE "^installed ($arch|all)\$" || echo "$p"
  done
}

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive

todo=$(missing "${HOST_PKGS[@]}")
cross_todo=""
if [ -z "${VSN_NO_CROSS:-}" ]; then
  cross_todo=$(missing "${CROSS_PKGS[@]}")
fi

need_sysroot=""
if [ -z "${VSN_NO_CROSS:-}" ] && [ ! -e "$ARM64_SYSROOT/usr/lib/aarch64-linux-gnu/liblcm.so.1" ]; then
  need_sysroot=1
fi

if [ -z "$todo" ] && [ -z "$cross_todo" ] && [ -z "$need_sysroot" ]; then
  echo "deps: all packages present"
  make_venv
  exit 0
fi

if [ -n "$cross_todo" ] && ! dpkg --print-foreign-architectures | grep -qx arm64; then
  $SUDO dpkg --add-architecture arm64
fi
if [ -n "$todo$cross_todo" ]; then
  echo "deps: installing:" $todo $cross_todo
  $SUDO apt-get update -q
  # shellcheck disable=SC2086
  $SUDO apt-get install -y -q --no-install-recommends $todo $cross_todo
fi

if [ -n "$need_sysroot" ]; then
  echo "deps: unpacking arm64 liblcm into $ARM64_SYSROOT"
  tmp=$(mktemp -d)
  trap 'rm -rf "$tmp"' EXIT
  (cd "$tmp" && apt-get download liblcm1:arm64 >/dev/null 2>&1 ||
     { $SUDO apt-get update -q && apt-get download liblcm1:arm64; })
  $SUDO mkdir -p "$ARM64_SYSROOT.tmp"
  for deb in "$tmp"/*.deb; do $SUDO dpkg-deb -x "$deb" "$ARM64_SYSROOT.tmp"; done
  $SUDO ln -sf liblcm.so.1 "$ARM64_SYSROOT.tmp/usr/lib/aarch64-linux-gnu/liblcm.so"
  $SUDO rm -rf "$ARM64_SYSROOT"
  $SUDO mv "$ARM64_SYSROOT.tmp" "$ARM64_SYSROOT"
fi
make_venv
echo "deps: done"
