#!/usr/bin/env bash
# Every reader of YAML goes through host/lib/yaml_util's guard (issue 17):
# given the inputs on which OpenCV 4.6's YAML reader loops forever
# (tests/fuzz/regressions/calibration/hang-*), each command fails at once
# with exit 1, one line naming the file and its line, and no output file.
# Each run is under `timeout`, so a regression fails here instead of hanging.
ROOT=${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}
. "$ROOT/tests/tap_lib.sh" yaml_util_cli
BIN=${VSN_BIN:-build/asan/bin}
REG="$ROOT/tests/fuzz/regressions/calibration"
HANG="$REG/hang-dash-after-first-document"  # keys on the --- line (line 2)
END="$REG/hang-dash-after-end-marker"       # text after '...' (line 5)
LIMIT=${VSN_HANG_LIMIT:-60}  # seconds; a hang is exit 124

# refuses NAME EXPECT OUTPUT CMD...: exit 1 within LIMIT, the error one line
# holding EXPECT (FILE:LINE:) and ending in the reason (calibrate prints
# `vsncal check`'s findings too), OUTPUT (a path, or -) not created.
refuses() {
  local name=$1 expect=$2 out=$3
  shift 3
  timeout "$LIMIT" "$@" >"$T/out.txt" 2>"$T/err.txt"
  local rc=$?
  if [ $rc -eq 1 ] && grep -F "$expect" "$T/err.txt" | grep -q '[a-z)]$' &&
    { [ "$out" = - ] || [ ! -e "$out" ]; }; then
    ok "$name"
  else
    notok "$name (exit $rc, want 1; $(head -c 300 "$T/err.txt"))"
  fi
}

"$BIN/vsnsim" --preset "ring:cameras=3,frames=80" --seed 1 --out "$T/ds" --quiet >/dev/null 2>&1 ||
  notok "vsnsim makes a small ring"
[ -s "$T/ds/blobs.csv" ] && [ -s "$T/ds/wand.yaml" ] && [ -s "$T/ds/truth/cameras.yaml" ] ||
  notok "the dataset has blobs.csv, wand.yaml and truth/cameras.yaml"

refuses "track --calib (keys on the --- line)" "$HANG:2: " "$T/x.csv" \
  "$BIN/vsncal" track --calib "$HANG" --log "$T/none.lcmlog" --csv "$T/x.csv"
refuses "track --calib (text after '...')" "$END:5: " "$T/x.csv" \
  "$BIN/vsncal" track --calib "$END" --log "$T/none.lcmlog" --csv "$T/x.csv"
refuses "report" "$HANG:2: " "$T/r.html" "$BIN/vsncal" report "$HANG" -o "$T/r.html"
refuses "report (text after '...')" "$END:5: " "$T/r.html" "$BIN/vsncal" report "$END" -o "$T/r.html"
refuses "calibrate --from" "$HANG:2: " "$T/c.yaml" \
  "$BIN/vsncal" calibrate "$T/ds" --from "$HANG" -o "$T/c.yaml"

# The dataset's own YAML files: wand.yaml, a camera file, the truth.
for f in wand.yaml cameras/cam1.yaml; do
  rm -rf "$T/bad" && cp -r "$T/ds" "$T/bad" && cp "$HANG" "$T/bad/$f"
  refuses "calibrate with a hanging $f" "$T/bad/$f:2: " "$T/c.yaml" \
    "$BIN/vsncal" calibrate "$T/bad" -o "$T/c.yaml"
done
rm -rf "$T/bad" && cp -r "$T/ds" "$T/bad" && cp "$HANG" "$T/bad/truth/cameras.yaml"
refuses "crb with a hanging truth/cameras.yaml" "$T/bad/truth/cameras.yaml:2: " - \
  "$BIN/vsncal" crb "$T/bad" --sigma 0.3
refuses "vsnsim --scene" "$HANG:2: " "$T/s" "$BIN/vsnsim" --scene "$HANG" --out "$T/s" --quiet

# A good calibration: --bodies with a hanging body file is refused; the
# report's optional truth, hanging, becomes a note and the page is written.
timeout "$LIMIT" "$BIN/vsncal" calibrate "$T/ds" -o "$T/good.yaml" >/dev/null 2>&1
check "calibrate the small ring" [ -s "$T/good.yaml" ]
refuses "track --bodies" "$END:5: " "$T/x.csv" \
  "$BIN/vsncal" track --calib "$T/good.yaml" --bodies "$END" --log "$T/none.lcmlog" --csv "$T/x.csv"
timeout "$LIMIT" "$BIN/vsncal" report "$T/good.yaml" "$T/bad" -o "$T/r.html" >"$T/out.txt" 2>&1
rc=$?
check "report with a hanging truth/cameras.yaml: exit 0, the page written (exit $rc)" \
  [ $rc -eq 0 -a -s "$T/r.html" ]
exit $fail
