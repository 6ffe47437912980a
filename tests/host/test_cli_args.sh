#!/usr/bin/env bash
# The one argument convention (host/lib/util/args.h) in every vsncal command and
# vsnsim: --help exits 0 with the usage on stdout; an unknown option, a
# number that does not parse, a missing value and a flag given a value each
# exit 2 with one line on stderr naming the option, and nothing on stdout.
# Numbers are strict: `--threads x` is refused, not read as 1.
set -u
BIN=${VSN_BIN:-build/asan/bin}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fails=0
ok() { echo "ok - $1"; }
bad() { echo "not ok - $1"; fails=$((fails + 1)); }

# usage_error NAME PATTERN PROGRAM ARGS...: exit 2, stdout empty, stderr one
# line that matches PATTERN (grep -E) and mentions --help.
usage_error() {
  local name=$1 pat=$2
  shift 2
  "$@" >"$T/out" 2>"$T/err" </dev/null
  local rc=$?
  if [ $rc -eq 2 ] && [ ! -s "$T/out" ] && [ "$(wc -l <"$T/err")" -eq 1 ] &&
    grep -Eq -- "$pat" "$T/err" && grep -q -- '--help' "$T/err" && ! grep -q Sanitizer "$T/err"; then
    ok "$name"
  else
    bad "$name (exit $rc: $(head -c 300 "$T/err" | tr '\n' '|'))"
  fi
}

help_ok() {  # help_ok NAME PROGRAM ARGS...
  local name=$1
  shift
  "$@" >"$T/out" 2>"$T/err" </dev/null
  local rc=$?
  if [ $rc -eq 0 ] && grep -q '^usage: ' "$T/out" && [ ! -s "$T/err" ]; then
    ok "$name --help: exit 0, usage on stdout"
  else
    bad "$name --help (exit $rc)"
  fi
}

V="$BIN/vsncal"
# command | prefix args | a number option and its bad value | an option that takes a value | a flag
while IFS='|' read -r cmd prefix numopt numval valopt flag; do
  [ -n "$cmd" ] || continue
  if [ "$cmd" = vsnsim ]; then run=("$BIN/vsnsim"); else run=("$V" "$cmd"); fi
  read -r -a pre <<<"$prefix"
  help_ok "$cmd" "${run[@]}" "${pre[@]}" --help
  usage_error "$cmd: unknown option exits 2" "unknown option --no-such-option" \
    "${run[@]}" "${pre[@]}" --no-such-option
  if [ -n "$flag" ]; then
    usage_error "$cmd $flag=1: a flag given a value exits 2" "$flag takes no value" \
      "${run[@]}" "${pre[@]}" "$flag=1"
  fi
  if [ -n "$numopt" ]; then
    usage_error "$cmd $numopt $numval: exit 2, named" "$numopt" "${run[@]}" "${pre[@]}" "$numopt" "$numval"
  fi
  if [ -n "$valopt" ]; then
    usage_error "$cmd $valopt without its value: exit 2, named" "$valopt needs" \
      "${run[@]}" "${pre[@]}" "$valopt"
  fi
done <<'EOF'
calibrate||--threads|x|-o|--quiet
cameras|set 3|--threshold|abc|--lcm-url|
capture||--duration|abc|--cameras|--quiet
check|||||--quiet
convert||--paper-k1|abc|--size|--to-paper
crb|DS|--sigma|abc|--ref|--no-points
evaluate|a.yaml TRUTH|--max-error-mm|abc|--json|--in-reference
export|c.yaml|--pair|a,b|--to|--quiet
import|dltdv|--wand-length|abc|--xypts|--quiet
intrinsics||--square|abc|--board|
report|c.yaml|--tolerance|abc|-o|--quiet
track||--confirm|x|--calib|--quiet
vsnsim||--frames|x|--out|--quiet
EOF

# Numbers are whole and in range; the messages say what was wrong.
usage_error "calibrate --threads 2x: not an integer" "--threads: '2x' is not an integer" \
  "$V" calibrate DS -o "$T/c.yaml" --threads 2x
usage_error "calibrate --threads=x: the = form, checked the same" "--threads: 'x' is not an integer" \
  "$V" calibrate DS -o "$T/c.yaml" --threads=x
usage_error "calibrate --ref -1: out of range" "--ref needs a camera index" \
  "$V" calibrate DS -o "$T/c.yaml" --ref -1
usage_error "track --confirm 2.5: not an integer" "--confirm: '2.5' is not an integer" \
  "$V" track --calib c.yaml --confirm 2.5
usage_error "crb --sigma nan: not a number" "--sigma: 'nan' is not a number" "$V" crb DS --sigma nan
usage_error "capture --fps 0: out of range" "--fps needs 0 < F <= 10000" \
  "$V" capture --cameras C -o "$T/o" --fps 0
usage_error "a second positional argument" "unexpected argument 'extra'" "$V" check DS extra
usage_error "calibrate without -o" "-o calibration.yaml is required" "$V" calibrate DS
[ ! -e "$T/c.yaml" ] && [ ! -e "$T/o" ] && ok "usage errors write nothing" || bad "usage errors write nothing"

# `--name=value` is the same as `--name value`: the value reaches the command.
"$V" check "$T/none" --quiet >"$T/out" 2>&1
rc=$?
[ $rc -eq 1 ] && ok "check of a missing folder: exit 1 (bad input, not usage)" || bad "check missing folder (exit $rc)"
"$BIN/vsnsim" --preset=ring:cameras=3,frames=20 --out="$T/sim" --quiet >/dev/null 2>&1
[ -s "$T/sim/blobs.csv" ] && ok "vsnsim --preset=SPEC --out=DIR" || bad "vsnsim --preset=SPEC --out=DIR"

echo "tests: $fails failed"
[ $fails -eq 0 ]
