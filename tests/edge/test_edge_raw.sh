#!/usr/bin/env bash
# vsn-edge --raw through the binary: a stream that ends inside a frame keeps
# the frames it completed (saved, counted) and says that its size is not a
# multiple of WxH; a whole stream says that it is; --save-frames creates its
# folder.
set -u
BIN=${VSN_BIN:?VSN_BIN not set}
. "${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}/tests/tap_lib.sh" edge_raw
# 3 frames of 16x12 (192 bytes each), then 100 bytes of a fourth.
head -c $((3 * 192 + 100)) /dev/zero >"$T/cut.y8"
head -c $((3 * 192)) /dev/zero >"$T/whole.y8"

"$BIN/vsn-edge" --raw "$T/cut.y8" --size 16x12 --no-lcm --save-frames "$T/frames" >"$T/out" 2>"$T/err"
rc=$?
cat "$T/err"
check "stream cut inside a frame: exit 0" [ "$rc" -eq 0 ]
check "... says so: frame 3, 100 of 192 bytes, not a multiple" \
  grep -q "cut.y8: the stream ends inside frame 3 (100 of 192 bytes): kept the 3 whole frames; its size is not a multiple of 16x12" "$T/err"
check "--save-frames created its folder and kept the 3 whole frames" \
  [ "$(ls "$T/frames" 2>/dev/null | grep -c '\.pgm$')" -eq 3 ]
"$BIN/vsn-edge" --raw "$T/whole.y8" --size 16x12 --no-lcm >"$T/out" 2>"$T/err"
rc=$?
cat "$T/err"
check "whole stream: exit 0, the size is a multiple" \
  bash -c "[ $rc -eq 0 ] && grep -q 'whole.y8: 3 frames; the stream size is a multiple of 16x12' '$T/err'"
"$BIN/vsn-edge" --raw "$T/whole.y8" --size 16x12 --no-lcm --save-frames "$T/no/such/dir" >"$T/out" 2>"$T/err"
check "--save-frames under a missing parent: exit 1, said" \
  bash -c "[ $? -eq 1 ] && grep -q 'no/such/dir: cannot create' '$T/err'"
exit $fail
