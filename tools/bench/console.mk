# tools/bench/console.mk: the live page's cost (--http): capture throughput
# and tracking latency with 5 Server-Sent-Events clients beside none; JSON in
# build/bench/console.json.
BENCHES += tools/bench/console_bench.sh
