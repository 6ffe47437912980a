#!/usr/bin/env bash
# Corrupt LCM logs through capture, track and calibrate --log (issue 16,
# items 1 and 2). A data length of 0x7fffffff, one of 1 GiB on a short file,
# one a few bytes too long, garbage between events and a truncated tail must
# neither crash nor swallow the rest of the log: the reader skips to the
# next event, counts and reports what it skipped, and keeps (nearly) every
# frame of the clean log. One event stamped an hour ahead is counted as a
# bad receive time and skipped, and costs no other frame.
set -u
BIN=${VSN_BIN:-build/asan/bin}
ROOT=${VSN_ROOT:-.}
EDIT="python3 $ROOT/tests/host/lcmlog_edit.py"
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fails=0
ok() { echo "ok - $1"; }
bad() { echo "not ok - $1"; fails=$((fails + 1)); }
check() { if eval "$2"; then ok "$1"; else bad "$1"; fi; }

"$BIN/vsnsim" --preset paper8:frames=300 --out "$T/sim" --log "$T/run.lcmlog" --quiet >/dev/null 2>&1 ||
  { bad "vsnsim writes the log"; exit 1; }
"$BIN/vsnsim" --preset paper8 --rigid-body 5 --frames 200 --log "$T/body.lcmlog" --out "$T/body" \
  --quiet >/dev/null 2>&1 || { bad "vsnsim writes the rigid-body log"; exit 1; }
n=$($EDIT "$T/run.lcmlog" - count)
mid=$((n / 2))

capture() {  # capture LOG NAME: exit code in $rc, summary in $T/NAME.out
  "$BIN/vsncal" capture --cameras "$T/sim" --wand "$T/sim/wand.yaml" --log "$1" -o "$T/$2" \
    --quiet >"$T/$2.out" 2>"$T/$2.err"
  rc=$?
}
complete() { sed -n 's/.*(complete \([0-9]*\)).*/\1/p' "$1" | tail -1; }

capture "$T/run.lcmlog" clean
base=$(complete "$T/clean.out")
check "clean log: capture exits 0 with complete frames ($base)" "[ $rc -eq 0 ] && [ -n '$base' ] && [ $base -ge 250 ]"
check "clean log: nothing skipped" "! grep -q 'corrupt log' '$T/clean.out'"

try() {  # try NAME DESCRIPTION EDIT-ARGS...: capture of an edited log
  local name=$1 what=$2
  shift 2
  $EDIT "$T/run.lcmlog" "$T/$name.lcmlog" "$@"
  capture "$T/$name.lcmlog" "$name"
  local c
  c=$(complete "$T/$name.out")
  echo "# $what: $(grep "^frames" "$T/$name.out")"
  check "$what: capture exits 0 (rc $rc)" "[ $rc -eq 0 ]"
  check "$what: keeps the frames ($c of $base complete)" "[ -n '$c' ] && [ $c -ge $((base - 3)) ]"
}
try huge "data length 0x7fffffff" datalen "$mid" 2147483647
check "data length 0x7fffffff: skipped bytes reported" "grep -q 'corrupt log: [0-9]* bytes skipped at 1 place' '$T/huge.out'"
try gib "data length 1 GiB" datalen "$mid" 1073741824
check "data length 1 GiB: skipped bytes reported" "grep -q 'corrupt log: [0-9]* bytes skipped at 1 place' '$T/gib.out'"
try long "data length 9 bytes too long" datalen+ "$mid" 9
check "data length too long: skipped bytes reported" "grep -q 'corrupt log: [0-9]* bytes skipped' '$T/long.out'"
try garbage "1000 bytes of garbage between events" garbage "$mid" 1000
check "garbage: 1000 bytes skipped at 1 place" "grep -q 'corrupt log: 1000 bytes skipped at 1 place' '$T/garbage.out'"
head -c -7 "$T/run.lcmlog" >"$T/trunc.lcmlog"
capture "$T/trunc.lcmlog" trunc
check "truncated tail: exit 0 and reported" "[ $rc -eq 0 ] && grep -q 'corrupt log: [0-9]* bytes skipped at 1 place' '$T/trunc.out'"

# Item 2: one receive time an hour ahead.
try stamp "one receive time an hour ahead" stamp+ "$mid" 3600000000
check "receive time an hour ahead: counted as 1 bad message" "grep -q 'bad 1,' '$T/stamp.out'"

# track and calibrate --log on the 0x7fffffff log: no crash, the skip reported.
nb=$($EDIT "$T/body.lcmlog" - count)
$EDIT "$T/body.lcmlog" "$T/bodyhuge.lcmlog" datalen $((nb / 2)) 2147483647
"$BIN/vsncal" track --calib "$T/body/calibration.yaml" --log "$T/body.lcmlog" >"$T/tclean.out" 2>&1
"$BIN/vsncal" track --calib "$T/body/calibration.yaml" --log "$T/bodyhuge.lcmlog" >"$T/track.out" 2>&1
rc=$?
echo "# track: $(cat "$T/track.out")"
m0=$(sed -n 's/^track: [0-9]* frames, \([0-9]*\) markers.*/\1/p' "$T/tclean.out")
m1=$(sed -n 's/^track: [0-9]* frames, \([0-9]*\) markers.*/\1/p' "$T/track.out")
check "track: exits 0 on the corrupt log (rc $rc)" "[ $rc -eq 0 ]"
check "track: keeps the markers ($m1 of $m0)" "[ -n '$m1' ] && [ -n '$m0' ] && [ $m1 -ge $((m0 - 20)) ]"
check "track: reports the skipped bytes" "grep -q 'corrupt log: [0-9]* bytes skipped at 1 place' '$T/track.out'"
"$BIN/vsncal" calibrate --log "$T/huge.lcmlog" --cameras "$T/sim/cameras" --wand "$T/sim/wand.yaml" \
  -o "$T/cal.yaml" --quiet >"$T/cal.out" 2>&1
rc=$?
check "calibrate --log: no crash on the corrupt log (rc $rc)" "[ $rc -lt 128 ] && ! grep -q 'Sanitizer' '$T/cal.out'"
check "calibrate --log: reports the skipped bytes" "grep -q 'corrupt log: [0-9]* bytes skipped at 1 place' '$T/cal.out'"

[ $fails -eq 0 ]
