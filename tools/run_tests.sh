#!/usr/bin/env bash
# Runs every test program and test script of a build (the lists that
# `make test-build` wrote), two at a time, and prints one line per program
# and a closing "tests: N passed, N failed" line counting individual tests.
#   tools/run_tests.sh build/asan            all tests
#   VSN_TEST_FILTER=blobs tools/run_tests.sh build/asan   only matching names
set -u
OBJ=${1:?usage: run_tests.sh BUILD_DIR}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
cd "$ROOT" || exit 1
LOGS="$OBJ/test-logs"
rm -rf "$LOGS" && mkdir -p "$LOGS"
JOBS=${VSN_TEST_JOBS:-2}
TIMEOUT=${VSN_TEST_TIMEOUT:-900}

export VSN_BIN="$ROOT/$OBJ/bin"
export VSN_BUILD="$ROOT/$OBJ"
export VSN_ROOT="$ROOT"
export VSN_RELEASE_BIN="$ROOT/build/bin"
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0:strict_string_checks=1:detect_stack_use_after_return=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
[ -f tests/lsan.supp ] && export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$ROOT/tests/lsan.supp:print_suppressions=0}

mapfile -t progs < <(cat "$OBJ/tests.list" "$OBJ/test_scripts.list" 2>/dev/null | grep -v '^$')
if [ -n "${VSN_TEST_FILTER:-}" ]; then
  mapfile -t progs < <(printf '%s\n' "${progs[@]}" | grep -E -- "$VSN_TEST_FILTER")
fi
[ ${#progs[@]} -gt 0 ] || { echo "run_tests: no tests found in $OBJ"; exit 1; }

test_name() { echo "$1" | sed 's|^.*/tests/||; s|^tests/||; s|/|_|g'; }

# Longest first (the durations of an earlier run, tests/durations.txt, written
# from $LOGS/durations.txt): with two at a time, a long program started last
# would run alone at the end. Programs not listed there (new ones) count as
# 60 s.
DURATIONS=${VSN_TEST_DURATIONS:-tests/durations.txt}
if [ -f "$DURATIONS" ]; then
  mapfile -t progs < <(for p in "${progs[@]}"; do
    secs=$(awk -v n="$(test_name "$p")" '$2 == n { print $1; exit }' "$DURATIONS")
    printf '%s %s\n' "${secs:-60}" "$p"
  done | sort -s -k1,1nr | cut -d' ' -f2-)
fi

run_one() {
  local prog=$1 name log start rc secs
  name=$(test_name "$prog")
  log="$LOGS/$name.log"
  start=$(date +%s.%N)
  if [[ "$prog" == *.sh ]]; then
    timeout -k 10 "$TIMEOUT" bash "$prog" >"$log" 2>&1 </dev/null
  else
    timeout -k 10 "$TIMEOUT" "$prog" >"$log" 2>&1 </dev/null
  fi
  rc=$?
  secs=$(echo "$(date +%s.%N) - $start" | bc)
  echo "$rc $secs" >"$log.rc"
  # A line as each program ends, so a run that is stopped part-way (a CI
  # time limit) still shows what ran and how long it took.
  printf 'done %-40s exit %d %7.1f s\n' "$name" "$rc" "$secs"
}

# Load tests (names containing "_load") measure whether a program keeps up,
# so they run last and alone, never beside another test.
running=0
for p in "${progs[@]}"; do
  [[ "$p" == *_load* ]] && continue
  run_one "$p" &
  running=$((running + 1))
  if [ "$running" -ge "$JOBS" ]; then wait -n; running=$((running - 1)); fi
done
wait
for p in "${progs[@]}"; do
  [[ "$p" == *_load* ]] && run_one "$p"
done

passed=0 failed=0 bad_progs=()
: >"$LOGS/durations.txt"
for p in "${progs[@]}"; do
  name=$(test_name "$p")
  log="$LOGS/$name.log"
  read -r rc secs <"$log.rc"
  printf '%.0f %s\n' "$secs" "$name" >>"$LOGS/durations.txt"
  # cmocka: "[  PASSED  ] N test(s)." / "[  FAILED  ] N test(s), listed below:"
  np=$(grep -aE '^\[  PASSED  \] [0-9]+ test' "$log" | awk '{s+=$4} END {print s+0}')
  nf=$(grep -aE '^\[  FAILED  \] [0-9]+ test' "$log" | awk '{s+=$4} END {print s+0}')
  # shell tests: lines "ok - ..." / "not ok - ..."
  sp=$(grep -acE '^ok ' "$log")
  sf=$(grep -acE '^not ok ' "$log")
  np=$((np + sp)) nf=$((nf + sf))
  if [ "$rc" -ne 0 ] && [ "$nf" -eq 0 ]; then nf=1; fi
  passed=$((passed + np)) failed=$((failed + nf))
  if [ "$rc" -eq 0 ] && [ "$nf" -eq 0 ]; then
    printf 'PASS %-40s %4d tests %7.1f s\n' "$name" "$np" "$secs"
  else
    printf 'FAIL %-40s %4d failed (exit %d) %7.1f s\n' "$name" "$nf" "$rc" "$secs"
    bad_progs+=("$name")
  fi
done
for name in "${bad_progs[@]}"; do
  echo "----- $name (last 60 lines of $LOGS/$name.log) -----"
  tail -n 60 "$LOGS/$name.log"
done
echo "tests: $passed passed, $failed failed"
[ ${#bad_progs[@]} -eq 0 ]
