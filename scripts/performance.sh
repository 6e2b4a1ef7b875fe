#!/usr/bin/env bash
# The figures of docs/performance.md: the scaling table of the dam break (1e4 to 1e6
# particles), the Tsubaki dam break, the running flume at the paper's resolution, thread
# scaling and cold/warm start. Each bench prints one JSON object; the lot goes to $OUT.
#   scripts/performance.sh [OUT]        (default: performance.jsonl)
# Run it on an otherwise idle machine: other busy processes distort every figure.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=.venv/bin
OUT=${1:-performance.jsonl}
: > "$OUT"
bench() { "$BIN/debrismps" bench --json "$@" | tr -d '\n' >> "$OUT"; echo >> "$OUT"; }
for n in 10000 30000 100000 300000 1000000; do
  bench --particles "$n" --steps 50
done
bench --particles 100000 --steps 100 --threads 1
bench --particles 100000 --steps 100 --rheology tsubaki
bench --case flume_tsubaki --d0 0.005 --steps 100 --warmup 50
"$BIN/debrismps" bench --startup --case flume_tsubaki --rheology tsubaki --json | tr -d '\n' >> "$OUT"
echo >> "$OUT"
echo "wrote $OUT"
