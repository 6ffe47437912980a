#!/usr/bin/env bash
# vsncal report in a real browser: the page loads in headless Chromium with no
# console message, renders (DOM dump), its screenshot is not blank, every
# inline SVG is well-formed XML, nothing is fetched from the network, and a
# calibration with an uncalibrated camera renders with that camera marked.
#
# Inputs: the generated sample (test_report --write-sample: a simulated paper8
# dataset with truth and a calibration.yaml made from the truth with cam7
# failed, as `vsncal calibrate` marks a camera it cannot calibrate), a bare
# calibration.yaml, and a real calibration (vsnsim + vsncal calibrate) of a
# simulated 5-camera ring.
set -u
ROOT=${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}
BIN=${VSN_BIN:-$ROOT/build/asan/bin}
BUILD=${VSN_BUILD:-$ROOT/build/asan}
VSNCAL=$BIN/vsncal
VSNSIM=$BIN/vsnsim
HELPER=$BUILD/tests/host/test_report
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1}

T=$(mktemp -d /tmp/vsn_report_browser.XXXXXX)
trap 'rm -rf "$T"' EXIT
failed=0
ok() { echo "ok - $1"; }
not_ok() {
  echo "not ok - $1"
  failed=1
}
check() { # name, command...
  local name=$1
  shift
  if "$@" >"$T/check.log" 2>&1; then ok "$name"; else
    not_ok "$name"
    sed 's/^/#   /' "$T/check.log" | tail -n 20
  fi
}

CHROMIUM=$(command -v chromium || command -v chromium-browser || true)
PY=$(command -v python3 || true)

# Loads one page in headless Chromium: screenshot, DOM dump and console log.
browse() { # html, prefix
  local html=$1 pre=$2 profile
  profile=$(mktemp -d "$T/profile.XXXXXX")
  local flags=(--headless --no-sandbox --disable-gpu --disable-background-networking
    --disable-component-update --disable-sync --no-first-run --disable-extensions
    --disable-default-apps --user-data-dir="$profile" --hide-scrollbars
    --enable-logging=stderr --v=0)
  timeout -k 5 90 "$CHROMIUM" "${flags[@]}" --window-size=1280,2000 \
    --screenshot="$pre.png" "file://$html" >"$pre.shot.log" 2>&1
  local rc1=$?
  rm -rf "$profile"
  profile=$(mktemp -d "$T/profile.XXXXXX")
  timeout -k 5 90 "$CHROMIUM" "${flags[@]/--user-data-dir=*/--user-data-dir=$profile}" \
    --dump-dom "file://$html" >"$pre.dom" 2>"$pre.dom.log"
  local rc2=$?
  rm -rf "$profile"
  [ $rc1 -eq 0 ] && [ $rc2 -eq 0 ]
}

# No console message at all (the page has no script: any message is an error,
# e.g. a resource that failed to load or a parse error).
no_console_errors() { # prefix
  ! grep -hE 'CONSOLE|Uncaught|Failed to load resource|net::ERR' "$1.shot.log" "$1.dom.log"
}

# Every <svg>...</svg> of the page parses as XML.
svg_well_formed() { # html [min_count]
  "$PY" - "$1" "${2:-1}" <<'EOF'
import re, sys, xml.dom.minidom
html = open(sys.argv[1], encoding="utf-8").read()
svgs = re.findall(r"<svg\b.*?</svg>", html, flags=re.S)
if len(svgs) < int(sys.argv[2]):
    sys.exit("only %d <svg> in the page" % len(svgs))
for i, s in enumerate(svgs):
    try:
        xml.dom.minidom.parseString(s)
    except Exception as e:
        sys.exit("svg #%d: %s: %s" % (i, e, s[:200]))
print("%d svg elements well-formed" % len(svgs))
EOF
}

# The screenshot is a 1280x2000 PNG with more than a few colours.
not_blank() { # png
  local out w h n
  out=$("$HELPER" --png-colors "$1") || return 1
  read -r w h n <<<"$out"
  echo "screenshot ${w}x${h}, $n distinct colours"
  [ "$w" -eq 1280 ] && [ "$h" -eq 2000 ] && [ "$n" -gt 64 ]
}

self_contained() { # html
  ! grep -qiE '<script|<link|<iframe|<img|@import|url\(|https://' "$1" &&
    ! grep -oE 'http://[^"]*' "$1" | grep -v '^http://www.w3.org/2000/svg$'
}

dom_rendered() { # prefix, text...
  local pre=$1
  shift
  grep -q '</main>' "$pre.dom" || return 1
  for t in "$@"; do grep -qF -- "$t" "$pre.dom" || {
    echo "missing in DOM: $t"
    return 1
  }; done
}

if [ -z "$CHROMIUM" ]; then not_ok "chromium installed (tools/deps.sh installs it)"; fi
if [ -z "$PY" ]; then not_ok "python3 present (for the XML check)"; fi
[ -n "$CHROMIUM" ] && [ -n "$PY" ] || exit 1

# ---- 0. the console check catches a broken page (negative control) ----------------
printf '<!DOCTYPE html><html><body><p>x</p><script>undefinedFn()</script></body></html>' \
  >"$T/broken.html"
if browse "$T/broken.html" "$T/broken" && ! no_console_errors "$T/broken" >/dev/null; then
  ok "console check sees the error of a broken page"
else
  not_ok "console check sees the error of a broken page"
fi

# ---- 1. the generated sample, cam7 not calibrated ----------------------------
check "sample written" "$HELPER" --write-sample "$T/sample"
check "vsncal report on the sample" "$VSNCAL" report "$T/sample/calibration.yaml" \
  "$T/sample/dataset" -o "$T/sample.html" --bench "$T/no_bench.json"
check "sample page is self-contained (no script, link, remote URL)" self_contained "$T/sample.html"
check "sample SVG parts are well-formed XML" svg_well_formed "$T/sample.html" 12
check "sample page loads in headless chromium" browse "$T/sample.html" "$T/sample"
check "sample page: no console errors" no_console_errors "$T/sample"
check "sample page: rendered, cam7 marked not calibrated" dom_rendered "$T/sample" "<svg" \
  "Vision graph" "Camera layout" "cam7 — NOT CALIBRATED" "NOT CALIBRATED" \
  "7 of 8 calibrated" "error vs truth (mm)" "Wand length error"
check "sample screenshot is not blank" not_blank "$T/sample.png"
[ -n "${VSN_REPORT_KEEP:-}" ] && cp "$T/sample.png" "$T/sample.html" "$VSN_REPORT_KEEP/" 2>/dev/null

# ---- 2. a calibration with only num_cameras, no dataset --------------------------
printf '%%YAML:1.0\n---\nnum_cameras: 3\n' >"$T/min.yaml"
check "vsncal report on a bare calibration" "$VSNCAL" report "$T/min.yaml" -o "$T/min.html"
check "bare page: well-formed SVG (if any)" svg_well_formed "$T/min.html" 0
check "bare page loads without console errors" browse "$T/min.html" "$T/min"
check "bare page: no console errors" no_console_errors "$T/min"
check "bare page: notes the missing parts" dom_rendered "$T/min" "0 of 3 calibrated" \
  "no calibrated camera to draw" "no dataset folder given"

# ---- 3. bad input: clear error, nothing written ---------------------------------
if "$VSNCAL" report "$T/absent.yaml" -o "$T/bad.html" 2>"$T/err.txt"; then
  not_ok "missing calibration fails"
elif grep -q "absent.yaml" "$T/err.txt" && [ ! -e "$T/bad.html" ]; then
  ok "missing calibration fails, names the file, writes nothing"
else
  not_ok "missing calibration fails, names the file, writes nothing"
fi

# ---- 4. a real calibration: vsnsim + vsncal calibrate (developer panels on) ---------
check "vsnsim writes a ring dataset" "$VSNSIM" --preset "ring:cameras=5,frames=800,seed=7" \
  --noise 0.5 --out "$T/real" --quiet
check "vsncal calibrate calibrates it" "$VSNCAL" calibrate "$T/real" -o "$T/real/calibration.yaml"
check "vsncal report on the real calibration" "$VSNCAL" report "$T/real/calibration.yaml" \
  "$T/real" -o "$T/real.html" --developer --bench "$T/no_bench.json"
check "vsncal report without --developer" "$VSNCAL" report "$T/real/calibration.yaml" \
  "$T/real" -o "$T/plain.html"
check "plain page: no noise sweep, no k-means++ rings" bash -c \
  "! grep -qE 'k-means|id=\"sweep\"|no sweep yet' '$T/plain.html' && grep -q 'Adjacency matrix' '$T/plain.html'"
check "real page is self-contained" self_contained "$T/real.html"
check "real page: SVG parts are well-formed XML" svg_well_formed "$T/real.html" 10
check "real page loads in headless chromium" browse "$T/real.html" "$T/real"
check "real page: no console errors" no_console_errors "$T/real"
kmeans="k-means++ point selection is not drawn"
[ -f "$ROOT/host/lib/estimators/point_selection.h" ] && kmeans="k-means++: 300 of"
check "real page: rendered with every part" dom_rendered "$T/real" "<svg" "5 of 5 calibrated" \
  "Adjacency matrix" "error vs truth (mm)" "after rigid alignment" "Reprojection residuals" \
  "Wand length error" "$kmeans" "None rejected" "no sweep yet"
check "real screenshot is not blank" not_blank "$T/real.png"
[ -n "${VSN_REPORT_KEEP:-}" ] && cp "$T/real.png" "$T/real.html" "$VSN_REPORT_KEEP/" 2>/dev/null

# ---- 5. the noise sweep panel with the bench's JSON format ---------------------------
cat >"$T/noise.json" <<'JSON'
{"scene": "paper8:frames=3000", "sweep": [{"sigma": 0.5, "rms_coord_px": 0.49, "ml_rms_coord_px": 0.49, "centre_rms_error_mm": 0.9, "crb_rms_mm": 0.85}, {"sigma": 1.0, "rms_coord_px": 0.98, "ml_rms_coord_px": 0.98, "centre_rms_error_mm": 1.8, "crb_rms_mm": 1.7}, {"sigma": 2.0, "rms_coord_px": 1.96, "ml_rms_coord_px": 1.96, "centre_rms_error_mm": 3.6, "crb_rms_mm": 3.4}]}
JSON
check "vsncal report with a noise sweep" "$VSNCAL" report "$T/real/calibration.yaml" \
  -o "$T/sweep.html" --bench "$T/noise.json"
check "sweep page: SVG parts are well-formed XML" svg_well_formed "$T/sweep.html" 2
check "sweep page: table and charts" grep -q "centre_rms_error_mm" "$T/sweep.html"

exit $failed
