#!/usr/bin/env bash
# The speed-up of `debrismps sweep` on this machine: 4 equal members (the smoke base at the
# smoke grid's first point, run for END_TIME s, default 1.0; differing only in case.name, so
# each is its own member) as a sweep with 2 workers of 1 thread, against the same 4 cases run
# one after another with `debrismps run` and 1 thread each. Wall times of the whole commands
# (process start-ups and the cluster's included, member figures of neither); run twice,
# alternating, because a shared machine's load changes.
#   [END_TIME=1.0] scripts/sweep_speedup.sh [WORKDIR]
set -euo pipefail
work=${1:-$(mktemp -d)}
bin=.venv/bin
base=$PWD/src/debrismps/examples/flume_tsubaki.toml
sets=(geometry.length=0.6 geometry.side_wall_height=0.1 particles.d0=0.01 time.end_time=${END_TIME:-1.0}
      output.interval=0.05 rheology.d_m=0.002 rheology.mu=0.5)
mkdir -p "$work"
{
  echo "base = \"$base\""
  echo 'name = "equal_members"'
  echo 'design = "members"'
  echo '[set]'
  for s in "${sets[@]}"; do echo "\"${s%%=*}\" = ${s#*=}"; done
  for i in 1 2 3 4; do printf '[[members]]\n"case.name" = "equal_%s"\n' "$i"; done
} > "$work/equal.toml"
set_args=(); for s in "${sets[@]}"; do set_args+=(--set "$s"); done
for round in 1 2; do
  start=$(date +%s.%N)
  for i in 1 2 3 4; do
    NUMBA_NUM_THREADS=1 $bin/debrismps run "$base" --out "$work/seq_$round/$i" --quiet \
      --no-figures "${set_args[@]}" --set case.name=\"equal_$i\" > /dev/null
  done
  seq=$(echo "$(date +%s.%N) - $start" | bc)
  start=$(date +%s.%N)
  $bin/debrismps sweep "$work/equal.toml" --out "$work/sweep_$round" --workers 2 \
    --threads-per-worker 1 --no-member-figures --quiet
  par=$(echo "$(date +%s.%N) - $start" | bc)
  echo "round $round: one after another ${seq} s, sweep (2 workers) ${par} s, ratio" \
       "$(echo "scale=3; $par / $seq" | bc)"
done
