#!/usr/bin/env bash
# `vsncal capture --calibrate` on a log (no network): the dataset, then
# DIR/calibration.yaml the same as `vsncal calibrate DIR` writes, and the
# report DIR/report.html (self-contained: nothing loaded from elsewhere);
# the exit status is calibrate's (0, or 3 with a camera not calibrated).
set -u
BIN=${VSN_BIN:?VSN_BIN not set}
tmp=$(mktemp -d /tmp/vsn_capcal.XXXXXX)
trap '[ -n "${KEEP:-}" ] || rm -rf "$tmp"' EXIT
fail=0
ok() { echo "ok - $1"; }
notok() {
  echo "not ok - $1"
  fail=1
}
"$BIN/vsnsim" --preset "ring:cameras=4,frames=250" --log "$tmp/wand.lcmlog" --out "$tmp/sim" --quiet \
  >/dev/null 2>"$tmp/sim.err" || { notok "vsnsim: $(cat "$tmp/sim.err")"; exit 1; }

# ---- all cameras: exit 0, the verdict and both paths printed -----------------
"$BIN/vsncal" capture --cameras "$tmp/sim/cameras" --wand "$tmp/sim/wand.yaml" --log "$tmp/wand.lcmlog" \
  -o "$tmp/a" --quiet --calibrate >"$tmp/a.out" 2>"$tmp/a.err"
rc=$?
[ "$rc" -eq 0 ] && ok "capture --calibrate exits 0" || notok "capture --calibrate exit $rc: $(cat "$tmp/a.err")"
grep -qx "wrote $tmp/a/calibration.yaml" "$tmp/a.out" && grep -qx "wrote $tmp/a/report.html" "$tmp/a.out" &&
  ok "it prints both paths" || notok "paths not printed: $(cat "$tmp/a.out")"
verdict=$(sed -n 's/^verdict: //p' "$tmp/a.out")
case "$verdict" in
  "good (4 of 4 cameras pass)" | "usable (4 of 4 cameras pass)") ok "it prints the verdict: $verdict" ;;
  *) notok "verdict: '$verdict'" ;;
esac
"$BIN/vsncal" calibrate "$tmp/a" -o "$tmp/ref.yaml" --quiet 2>/dev/null
cmp -s "$tmp/a/calibration.yaml" "$tmp/ref.yaml" && ok "calibration.yaml is what vsncal calibrate DIR writes" ||
  notok "calibration.yaml differs from vsncal calibrate's: $(diff "$tmp/a/calibration.yaml" "$tmp/ref.yaml" | head -4)"
grep -q "^verdict: ${verdict%% *}" "$tmp/a/calibration.yaml" && ok "the file has the printed verdict" || notok "verdict key"
"$BIN/vsncal" report "$tmp/a/calibration.yaml" "$tmp/a" -o "$tmp/ref.html" --quiet
r=$tmp/a/report.html
[ -s "$r" ] && grep -q "<html" "$r" && grep -q "${verdict%% *}" "$r" && ok "report.html written, with the verdict" ||
  notok "report.html"
# (but for the minute it was generated)
undated() { sed 's/generated [0-9: -]* UTC/generated/' "$1"; }
cmp -s <(undated "$r") <(undated "$tmp/ref.html") && ok "report.html is the page vsncal report writes" ||
  notok "report.html differs from vsncal report's: $(cmp <(undated "$r") <(undated "$tmp/ref.html"))"
ext=$(grep -oiE '(src|href|action)="[^"#][^"]*"|<(script|link|iframe|object)|url\([^)#]' "$r" | head -3)
[ -z "$ext" ] && ok "the report loads nothing (no src, href, script, link, url())" || notok "the report loads: $ext"

# ---- a camera that never publishes: not calibrated, exit 3 -------------------
cp -r "$tmp/sim/cameras" "$tmp/cams5"
cp "$tmp/cams5/cam3.yaml" "$tmp/cams5/cam4.yaml"
"$BIN/vsncal" capture --cameras "$tmp/cams5" --wand "$tmp/sim/wand.yaml" --log "$tmp/wand.lcmlog" \
  -o "$tmp/b" --quiet --calibrate >"$tmp/b.out" 2>"$tmp/b.err"
rc=$?
[ "$rc" -eq 3 ] && ok "a camera without data: exit 3 (partly calibrated)" || notok "exit $rc, not 3: $(cat "$tmp/b.err")"
grep -q "^vsncal capture: cam4 not calibrated: " "$tmp/b.err" && ok "it names cam4 not calibrated" || notok "$(cat "$tmp/b.err")"
grep -q "^verdict: .*(4 of 5 cameras pass)" "$tmp/b.out" && [ -s "$tmp/b/calibration.yaml" ] && [ -s "$tmp/b/report.html" ] &&
  ok "the partial calibration and its report are written" || notok "partial: $(cat "$tmp/b.out")"

# ---- usage --------------------------------------------------------------------
"$BIN/vsncal" capture --cameras "$tmp/sim/cameras" --wand "$tmp/sim/wand.yaml" --log "$tmp/wand.lcmlog" \
  -o "$tmp/c" --calibrate --linger 5 >/dev/null 2>"$tmp/c.err"
[ $? -eq 2 ] && grep -q -- "--linger is for --http" "$tmp/c.err" && [ ! -e "$tmp/c" ] && ok "--linger without --http: usage error" ||
  notok "--linger without --http: $(cat "$tmp/c.err")"
"$BIN/vsncal" capture --cameras "$tmp/sim/cameras" --wand "$tmp/sim/wand.yaml" --log "$tmp/wand.lcmlog" \
  -o "$tmp/c" --calibrate --unsynchronized >/dev/null 2>"$tmp/c.err"
[ $? -eq 2 ] && [ ! -e "$tmp/c" ] && ok "--calibrate --unsynchronized: usage error" || notok "$(cat "$tmp/c.err")"
exit $fail
