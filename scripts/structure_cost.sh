#!/usr/bin/env bash
# The cost of a structure (docs/structures.md, "Cost"): the bench flume (flume_tsubaki with a
# layer 5 cm deep over its length) without and with the closed check dam of
# examples/flume_check_dam.toml, in alternation on the same machine, particle-steps/s with
# every particle (the dam's walls) counted. Prints one JSON line per run.
#   scripts/structure_cost.sh [ROUNDS] [D0]   (defaults 3, 0.005)
set -euo pipefail
rounds=${1:-3}; d0=${2:-0.005}
keep='("case", "particles", "fluid_particles", "particle_steps_per_s", "ms_per_step",
      "neighbour_list_builds")'
bench() {
    .venv/bin/debrismps bench --json --case "$1" --d0 "$d0" --warmup 50 --steps 200 \
        | python3 -c "import json, sys; r = json.load(sys.stdin); \
print(json.dumps({k: r[k] for k in $keep}))"
}
for round in $(seq "$rounds"); do
    # alternate which goes first, so that a drift of the machine favours neither
    if (( round % 2 )); then cases=(flume_tsubaki flume_check_dam)
    else cases=(flume_check_dam flume_tsubaki); fi
    for case in "${cases[@]}"; do
        echo "{\"round\": $round, \"result\": $(bench "$case")}"
    done
done
