#!/usr/bin/env bash
# Runs every benchmark registered in tools/bench/ (the build writes
# build/release/bench.list); each prints its table and writes JSON under
# build/bench/. The run's stamp (commit, machine, load before and after,
# which benchmarks ran and how they ended) goes to build/bench/run.json, from
# which tools/bench/results_table.py writes docs/results.md.
# VSN_BENCH_FILTER=regex runs only the benchmarks whose path matches.
set -u
BUILD=${1:-build}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
cd "$ROOT" || exit 1
export VSN_BIN="$ROOT/$BUILD/bin" VSN_BENCH_DIR="$ROOT/$BUILD/bench" VSN_ROOT="$ROOT"
mkdir -p "$VSN_BENCH_DIR"
load() { cut -d' ' -f1-3 /proc/loadavg; }
commit=$(git describe --tags --always --dirty 2>/dev/null || echo unknown)
started=$(date -u +%Y-%m-%dT%H:%M:%SZ)
load_start=$(load)
runs=""
status=0
for b in $(cat "$BUILD/release/bench.list" 2>/dev/null); do
  if [ -n "${VSN_BENCH_FILTER:-}" ] && ! [[ "$b" =~ $VSN_BENCH_FILTER ]]; then continue; fi
  echo "===== $b"
  t0=$(date +%s)
  if [[ "$b" == *.sh ]]; then bash "$b"; else "$b"; fi
  rc=$?
  [[ $rc -eq 0 ]] || status=1
  runs+="${runs:+, }{\"bench\": \"$(basename "$b")\", \"exit\": $rc, \"seconds\": $(($(date +%s) - t0))}"
done
tmp=$(mktemp "$VSN_BENCH_DIR/.run.json.XXXXXX.partial")
cat >"$tmp" <<JSON
{"commit": "$commit", "started": "$started", "finished": "$(date -u +%Y-%m-%dT%H:%M:%SZ)",
 "nproc": $(nproc), "cpu": "$(grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //; s/"//g')",
 "loadavg_start": "$load_start", "loadavg_end": "$(load)", "runs": [$runs]}
JSON
chmod 0644 "$tmp" && mv "$tmp" "$VSN_BENCH_DIR/run.json"
exit $status
