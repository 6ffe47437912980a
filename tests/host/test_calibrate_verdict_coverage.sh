#!/usr/bin/env bash
# calibrate's per-camera coverage check, through the binaries: a clean ring
# of 6 is "good", every camera passes and nothing is warned about; the same
# scene with cam2's blobs cropped to one quadrant of its image (the one where
# it saw most, so it stays calibrated) warns cam2 alone, with a next step
# naming the image regions to wave in (outside the kept quadrant), exit 0.
set -u
BIN=${VSN_BIN:?VSN_BIN not set}
. "${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}/tests/tap_lib.sh" verdict_coverage
verdicts() { awk '/^cam[0-9]+:/ {c = $1} c && $1 == "verdict:" {printf "%s ", $2}' "$1"; }

"$BIN/vsnsim" --preset "ring:cameras=6,frames=1000,noise=0.1" --seed 3 --out "$T/clean" --quiet
check "vsnsim ring of 6" [ $? -eq 0 ]

"$BIN/vsncal" calibrate "$T/clean" -o "$T/clean.yaml" --quiet 2>"$T/err"
rc=$?
cat "$T/err"
check "clean: exit 0" [ "$rc" -eq 0 ]
check "clean: verdict good" grep -q "^verdict: good$" "$T/clean.yaml"
check "clean: every camera pass" [ "$(verdicts "$T/clean.yaml")" = "pass pass pass pass pass pass " ]
check "clean: no warning printed" [ ! -s "$T/err" ]

# cam2's blobs kept in the quadrant (640x480 image) where it has most of them
W=$(awk '/^image_width:/ {print $2}' "$T/clean/cameras/cam2.yaml")
H=$(awk '/^image_height:/ {print $2}' "$T/clean/cameras/cam2.yaml")
q=$(awk -F, -v W="$W" -v H="$H" 'NR > 1 && $2 == 2 {n[($3 >= W / 2) + 2 * ($4 >= H / 2)]++}
  END {b = 0; for (i = 1; i < 4; ++i) if (n[i] > n[b]) b = i; print b}' "$T/clean/blobs.csv")
kept=$(echo "top-left top-right bottom-left bottom-right" | cut -d' ' -f$((q + 1)))
cp -r "$T/clean" "$T/crop"
awk -F, -v W="$W" -v H="$H" -v q="$q" \
  'NR == 1 || $2 != 2 || ($3 >= W / 2) + 2 * ($4 >= H / 2) == q' "$T/clean/blobs.csv" >"$T/crop/blobs.csv"
echo "# cam2 kept in its $kept quadrant: $(awk -F, '$2 == 2' "$T/crop/blobs.csv" | wc -l) of $(awk -F, '$2 == 2' "$T/clean/blobs.csv" | wc -l) blobs"
"$BIN/vsncal" calibrate "$T/crop" -o "$T/crop.yaml" --quiet 2>"$T/err"
rc=$?
cat "$T/err"
check "cropped cam2: exit 0 (a warning)" [ "$rc" -eq 0 ]
check "cropped cam2: verdict usable" grep -q "^verdict: usable$" "$T/crop.yaml"
check "cropped cam2: cam2 warns, the others pass" \
  [ "$(verdicts "$T/crop.yaml")" = "pass pass warn pass pass pass " ]
next=$(awk '/^cam2:/ {c = 1} c && $1 == "next_step:" {sub(/^ *next_step: /, ""); print; exit}' "$T/crop.yaml")
echo "# cam2 next step: $next"
check "cropped cam2: the next step gives its coverage and where to wave" \
  grep -Eq '^"wand seen in [0-9]+ % of its image, .*: wave in its (top|bottom|left|right|centre|top-left|top-right|bottom-left|bottom-right)' <<<"$next"
where=$(sed 's/.*wave in its //; s/ (.*//' <<<"$next")
check "cropped cam2: ... not in the quadrant it kept ($kept; named: $where)" \
  [ -n "$where" ] && ! grep -qw -- "$kept" <<<"${where//, / }"
check "cropped cam2: printed as a warning" grep -q "^vsncal calibrate: cam2 warning: wand seen in" "$T/err"
exit $fail
