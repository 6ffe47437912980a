#!/bin/sh
# Prints, on one line, the build dependencies that are missing, each with the
# Debian 12 package that has it ("lcm-gen (liblcm-bin), eigen3
# (libeigen3-dev)"), and nothing when all are there. The Makefile stops with
# this line and "run 'make deps'" (tools/deps.sh installs them).
#   tools/check_deps.sh         everything `make` builds
#   tools/check_deps.sh edge    only what the edge (vsn-edge) needs
#   tools/check_deps.sh cross   only what a cross build needs here (lcm-gen)
# VSN_CERES_CONFIG_DIRS (space-separated) overrides where Ceres's CMake
# config is looked for.
set -u
what=${1:-all}
missing=""
add() { missing="${missing:+$missing, }$1 ($2)"; }
has_cmd() { command -v "$1" >/dev/null 2>&1; }
pc() { # pc MODULE PACKAGE
  has_cmd pkg-config || return 0 # reported once, below
  pkg-config --exists "$1" 2>/dev/null || add "$1" "$2"
}

has_cmd lcm-gen || add lcm-gen liblcm-bin
if [ "$what" != cross ]; then
  has_cmd gcc || add gcc build-essential
  has_cmd pkg-config || add pkg-config pkg-config
  pc lcm liblcm-dev
  pc glib-2.0 libglib2.0-dev
  if [ "$what" = all ]; then
    has_cmd g++ || add g++ build-essential
    pc eigen3 libeigen3-dev
    pc opencv4 libopencv-dev
    pc cmocka libcmocka-dev
    ceres=""
    for d in ${VSN_CERES_CONFIG_DIRS:-/usr/lib/*/cmake/Ceres /usr/lib/cmake/Ceres \
      /usr/local/lib/cmake/Ceres /usr/local/lib/*/cmake/Ceres}; do
      [ -f "$d/CeresConfig.cmake" ] && ceres=$d
    done
    [ -n "$ceres" ] || add Ceres libceres-dev
  fi
fi
[ -z "$missing" ] || echo "$missing"
