#!/usr/bin/env bash
# A/B speed of two checkouts, in alternation on the same machine (docs/performance.md).
#   scripts/ab_bench.sh OLD_CHECKOUT NEW_CHECKOUT [ROUNDS] [-- BENCH ARGUMENTS]
# Each checkout needs its own .venv (make install there) and keeps its own numba cache. Prints
# one JSON line per run, tagged with the side and the round; run it on an otherwise idle
# machine (its speed varies by up to +-20 % between runs at the same code).
set -euo pipefail
old=$(cd "$1" && pwd); new=$(cd "$2" && pwd); rounds=${3:-2}
shift $(( $# < 3 ? $# : 3 ))
[[ ${1:-} == "--" ]] && shift
bench() {
    (cd "$1" && NUMBA_CACHE_DIR="$1/.numba_cache" .venv/bin/debrismps bench --json "${@:2}" \
        | python3 -c 'import json, sys; print(json.dumps(json.load(sys.stdin)))')
}
for round in $(seq "$rounds"); do
    # Alternate which side goes first, so that a drift of the machine favours neither.
    if (( round % 2 )); then sides=(old new); else sides=(new old); fi
    for side in "${sides[@]}"; do
        dir=$old; [[ $side == new ]] && dir=$new
        echo "{\"side\": \"$side\", \"round\": $round, \"result\": $(bench "$dir" "$@")}"
    done
done
