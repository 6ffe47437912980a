#!/usr/bin/env bash
# vsn-edge's file outputs (issue 16, items 3 and 6): --csv, --save-frames and
# --learn-mask go through a temporary with a fresh name (a symlink planted at
# the old fixed names FILE.tmp must not be followed), leave no temporary
# behind, and a full disk (RLIMIT_FSIZE: write(2) fails as on ENOSPC) or a
# failed file:// publish is an error: counted, reported, exit 1.
set -u
BIN=${VSN_BIN:?VSN_BIN not set}
tmp=$(mktemp -d /tmp/vsn_edge_out.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
fails=0
ok() { echo "ok - $1"; }
bad() { echo "not ok - $1"; fails=$((fails + 1)); }
check() { if eval "$2"; then ok "$1"; else bad "$1"; fi; }

# 60 frames, 64x48, a 3x3 marker that moves.
mkdir -p "$tmp/frames"
for f in $(seq 0 59); do
  LC_ALL=C awk -v f="$f" 'BEGIN { printf "P5\n64 48\n255\n";
    for (y = 0; y < 48; y++) for (x = 0; x < 64; x++) {
      v = 10; if (x >= 2 + f % 55 && x < 5 + f % 55 && y >= 20 && y < 23) v = 200; printf "%c", v } }' \
    >"$tmp/frames/f$(printf %02d "$f").pgm"
done
edge() { "$BIN/vsn-edge" --images "$tmp/frames" --threshold 40 --quiet "$@"; }

# ---- planted symlinks at the old temporary names ----
mkdir -p "$tmp/out" "$tmp/saved"
echo precious >"$tmp/victim"
ln -s "$tmp/victim" "$tmp/out/blobs.csv.tmp"
ln -s "$tmp/victim" "$tmp/saved/frame_000000.pgm.tmp"
ln -s "$tmp/victim" "$tmp/out/mask.pgm.tmp"
edge --no-lcm --csv "$tmp/out/blobs.csv" --save-frames "$tmp/saved" >"$tmp/e1" 2>&1
rc=$?
check "csv and save-frames run exits 0 (rc $rc)" "[ $rc -eq 0 ]"
check "the planted symlinks' target is untouched" "[ \"\$(cat '$tmp/victim')\" = precious ]"
check "the CSV is written (61 lines)" "[ \$(wc -l <'$tmp/out/blobs.csv') -eq 61 ]"
check "60 frames saved" "[ \$(ls '$tmp/saved' | grep -c '^frame_.*pgm$') -eq 60 ]"
check "no temporary left behind" "[ -z \"\$(ls -A '$tmp/out' '$tmp/saved' | grep partial)\" ]"
edge --no-lcm --learn-mask "$tmp/out/mask.pgm" --learn-frames 3 >"$tmp/e2" 2>&1
check "learn-mask: exit 0, mask written, symlink target untouched" \
  "[ $? -eq 0 ] && [ -s '$tmp/out/mask.pgm' ] && [ \"\$(cat '$tmp/victim')\" = precious ]"

# ---- full disk: writes beyond 1 KiB fail (SIGXFSZ ignored, write(2) gets EFBIG) ----
full() { (trap '' XFSZ; ulimit -f 1; edge "$@"); }
mkdir -p "$tmp/saved2"
full --no-lcm --save-frames "$tmp/saved2" >"$tmp/e3" 2>&1
rc=$?
echo "# save-frames on a full disk: $(tr '\n' ' ' <"$tmp/e3")"
check "save-frames on a full disk: exit 1 and says so" "[ $rc -eq 1 ] && grep -q 'could not be saved' '$tmp/e3'"
check "save-frames on a full disk: no temporary left" "[ -z \"\$(ls -A '$tmp/saved2' | grep partial)\" ]"
full --lcm-url "file://$tmp/out/full.lcmlog?mode=w" >"$tmp/e4" 2>&1
rc=$?
echo "# file:// publish on a full disk: $(tr '\n' ' ' <"$tmp/e4")"
check "file:// publish on a full disk: exit 1 and says so" "[ $rc -eq 1 ] && grep -q 'could not be published' '$tmp/e4'"
full --no-lcm --csv "$tmp/out/full.csv" >"$tmp/e5" 2>&1
rc=$?
check "--csv on a full disk: exit 1, no CSV, no temporary" \
  "[ $rc -eq 1 ] && [ ! -e '$tmp/out/full.csv' ] && [ -z \"\$(ls -A '$tmp/out' | grep partial)\" ]"

[ $fails -eq 0 ]
