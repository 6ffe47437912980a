#!/usr/bin/env bash
# The verdict in calibration.yaml and in the report, through the binaries: a
# clean scene is "good", every camera "pass", and its page leads with that
# verdict and carries no flag (no warn/bad tag, no highlighted row or cell, no
# orange in the pairwise matrix); the same scene with cam3's focal length
# mistyped by 10 % fails cam3 alone, with the next step naming its camera
# file, listed first on the page. A file without the verdict keys still
# loads (the report derives one and says so); a wrong verdict value is
# refused by the validating reader. Progress lines on stderr, none with --quiet.
set -u
BIN=${VSN_BIN:?VSN_BIN not set}
. "${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}/tests/tap_lib.sh" report_verdict
# The per-camera `verdict:` values of a calibration.yaml, in camera order.
verdicts() { awk '/^cam[0-9]+:/ {c = $1} c && $1 == "verdict:" {printf "%s ", $2}' "$1"; }

"$BIN/vsnsim" --preset "ring:cameras=6,frames=400,noise=0.1" --seed 3 --out "$T/clean" --quiet
check "vsnsim ring of 6" [ $? -eq 0 ]

# ---- a clean scene ----
"$BIN/vsncal" calibrate "$T/clean" -o "$T/clean.yaml" --quiet 2>"$T/err"
rc=$?
cat "$T/err"
check "clean: calibrate exit 0" [ "$rc" -eq 0 ]
check "clean: no warning printed" [ ! -s "$T/err" ]
check "clean: verdict good" grep -q "^verdict: good$" "$T/clean.yaml"
check "clean: every camera pass" [ "$(verdicts "$T/clean.yaml")" = "pass pass pass pass pass pass " ]
check "clean: empty next steps" [ "$(grep -c '^   next_step: ""$' "$T/clean.yaml")" -eq 6 ]
"$BIN/vsncal" report "$T/clean.yaml" "$T/clean" -o "$T/clean.html" >/dev/null 2>"$T/err"
rc=$?
cat "$T/err"
check "clean: report exit 0" [ "$rc" -eq 0 ]
check "clean: one progress line per stage on stderr" [ "$(grep -c '^vsncal report: ' "$T/err")" -ge 10 ]
check "clean: the page leads with the verdict" \
  grep -q '<h2>Summary</h2>.<div class="verdict good" id="verdict"><b>Verdict: GOOD</b> &#8212; every camera passed (6 of 6)' \
  <(tr '\n' '.' <"$T/clean.html")
for flag in 'class="tag warn"' 'class="tag bad"' ' hot"' 'class="worst"' 'class="uncal"' 'class="alert"'; do
  check "clean: no $flag on the page" [ "$(grep -c "$flag" "$T/clean.html")" -eq 0 ]
done
# The pairwise matrix: hue 120 (green) at the median edge, 30 (orange) at 3x it.
min_hue=$(grep -o 'background:hsl([0-9]*' "$T/clean.html" | tr -d 'a-z:(' | sort -n | head -1)
check "clean: pairwise matrix without orange (lowest hue $min_hue > 75)" [ "${min_hue:-0}" -gt 75 ]
"$BIN/vsncal" report "$T/clean.yaml" "$T/clean" -o "$T/q.html" --quiet >"$T/out" 2>"$T/err"
check "--quiet: exit 0, nothing printed" [ $? -eq 0 ] && [ ! -s "$T/err" ] && [ ! -s "$T/out" ]

# ---- cam3's focal length mistyped by 10 % ----
cp -r "$T/clean" "$T/bad"
awk '/^camera_matrix:/ {m = 1} m && /data: \[/ {sub(/\[ [0-9.e+-]+/, sprintf("[ %.10e", $3 * 1.1)); f = 1}
  m && f && /^ +[0-9.e+-]+, [0-9.e+-]+, 0\., 0\., 1\. \]/ {sub(/^ +[0-9.e+-]+/, sprintf("       %.10e", $1 * 1.1)); m = 0}
  {print}' "$T/clean/cameras/cam3.yaml" >"$T/bad/cameras/cam3.yaml"
fx0=$(grep -o 'data: \[ [0-9.e+-]*' "$T/clean/cameras/cam3.yaml" | awk 'NR == 1 {print $3}')
fx1=$(grep -o 'data: \[ [0-9.e+-]*' "$T/bad/cameras/cam3.yaml" | awk 'NR == 1 {print $3}')
check "cam3.yaml: fx $fx0 -> $fx1 (x1.1), fy too" \
  awk -v a="$fx0" -v b="$fx1" 'BEGIN {exit !(b / a > 1.0999 && b / a < 1.1001)}'
check "... fy changed" [ "$(diff "$T/clean/cameras/cam3.yaml" "$T/bad/cameras/cam3.yaml" | grep -c '^>')" -eq 2 ]
"$BIN/vsncal" calibrate "$T/bad" -o "$T/bad.yaml" --quiet 2>"$T/err"
rc=$?
cat "$T/err"
check "bad cam3: calibrate exit 3" [ "$rc" -eq 3 ]
check "bad cam3: verdict usable (one of six failed)" grep -q "^verdict: usable$" "$T/bad.yaml"
check "bad cam3: cam3 fails, the others pass" \
  [ "$(verdicts "$T/bad.yaml")" = "pass pass pass fail pass pass " ]
next=$(awk '/^cam3:/ {c = 1} c && $1 == "next_step:" {sub(/^ *next_step: /, ""); print; exit}' "$T/bad.yaml")
echo "# cam3 next step: $next"
check "bad cam3: next step re-checks cameras/cam3.yaml" \
  grep -q "re-check its intrinsics (cameras/cam3.yaml)" <<<"$next"
"$BIN/vsncal" report "$T/bad.yaml" "$T/bad" -o "$T/bad.html" --quiet
check "bad cam3: report exit 0" [ $? -eq 0 ]
first=$(grep -o '<ol class="next"><li>.*' "$T/bad.html" | sed 's|</li>.*||')
echo "# first listed: $first"
check "bad cam3: the page leads with USABLE" grep -q '<div class="verdict usable" id="verdict"><b>Verdict: USABLE</b>' "$T/bad.html"
check "bad cam3: cam3 listed first, as a fail, with its next step" \
  grep -q '<span class="tag bad">fail</span> <b>cam3</b>: RMS .*re-check its intrinsics (cameras/cam3.yaml)' <<<"$first"
check "bad cam3: only cam3 listed" [ "$(grep -o '<ol class="next">.*</ol>' "$T/bad.html" | grep -o '<li>' | wc -l)" -eq 1 ]
check "bad cam3: only cam3's row highlighted" \
  [ "$(grep -c '<tr class="worst"><td><b>cam3</b>' "$T/bad.html")" -eq 1 ] &&
  [ "$(grep -c '<tr class="worst">' "$T/bad.html")" -eq 1 ]

# ---- two bad cameras (cam3 +10 %, cam1 +7 %): listed worst first ----
cp -r "$T/bad" "$T/two"
awk '/^camera_matrix:/ {m = 1} m && /data: \[/ {sub(/\[ [0-9.e+-]+/, sprintf("[ %.10e", $3 * 1.07)); f = 1}
  m && f && /^ +[0-9.e+-]+, [0-9.e+-]+, 0\., 0\., 1\. \]/ {sub(/^ +[0-9.e+-]+/, sprintf("       %.10e", $1 * 1.07)); m = 0}
  {print}' "$T/clean/cameras/cam1.yaml" >"$T/two/cameras/cam1.yaml"
"$BIN/vsncal" calibrate "$T/two" -o "$T/two.yaml" --quiet 2>"$T/err"
cat "$T/err"
v=$(verdicts "$T/two.yaml")
echo "# verdicts: $v"
check "two bad: cam1 and cam3 do not pass, the others do" \
  awk -v v="$v" 'BEGIN {n = split(v, a, " "); exit !(n == 6 && a[1] == "pass" && a[2] != "pass" &&
    a[3] == "pass" && a[4] != "pass" && a[5] == "pass" && a[6] == "pass")}'
# The expected order from the file: failures first, then by camera RMS, highest first.
want=$(awk '/^cam[0-9]+:/ {c = substr($1, 1, length($1) - 1)} c && $1 == "verdict:" {v[c] = $2}
  c && $1 == "reprojection_rms:" {r[c] = $2}
  END {for (c in v) if (v[c] != "pass") print (v[c] == "fail" ? 0 : 1), -r[c], c}' "$T/two.yaml" |
  sort -k1,1n -k2,2g | awk '{printf "%s ", $3}')
"$BIN/vsncal" report "$T/two.yaml" "$T/two" -o "$T/two.html" --quiet
got=$(grep -o '<ol class="next">.*</ol>' "$T/two.html" | grep -o '<b>cam[0-9]*</b>' | tr -d '<>/b' |
  awk '{printf "%s ", $1}')
echo "# listed: $got (expected $want)"
check "two bad: listed worst first" [ -n "$want" ] && [ "$got" = "$want" ]

# ---- a file of before the verdict ----
grep -v 'verdict: \|next_step: ' "$T/bad.yaml" >"$T/old.yaml"
"$BIN/vsncal" evaluate "$T/old.yaml" "$T/bad/truth" >/dev/null 2>"$T/err"
check "a file without verdict keys loads (evaluate exit 0)" [ $? -eq 0 ]
"$BIN/vsncal" report "$T/old.yaml" -o "$T/old.html" --quiet
check "... the report of it: exit 0" [ $? -eq 0 ]
check "... derives a verdict and says so" grep -q '(derived here: not in the file)' "$T/old.html"
sed 's/^verdict: usable$/verdict: excellent/' "$T/bad.yaml" >"$T/wrong.yaml"
"$BIN/vsncal" evaluate "$T/wrong.yaml" "$T/bad/truth" >/dev/null 2>"$T/err"
rc=$?
cat "$T/err"
check "verdict: excellent is refused (exit 1)" [ "$rc" -eq 1 ]
check "... naming the key" grep -q "wrong.yaml: verdict: must be good, usable or poor" "$T/err"
sed '0,/^   verdict: pass$/s//   verdict: fine/' "$T/bad.yaml" >"$T/wrong.yaml"
"$BIN/vsncal" evaluate "$T/wrong.yaml" "$T/bad/truth" >/dev/null 2>"$T/err"
check "cam0.verdict: fine is refused" grep -q "wrong.yaml: cam0.verdict: must be pass, warn or fail" "$T/err"

exit $fail
