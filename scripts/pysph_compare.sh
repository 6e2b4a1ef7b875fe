#!/usr/bin/env bash
# Side by side on this machine: PySPH's dam_break_3d example (143 051 particles, OpenMP) and
# debrismps's dam break with as many particles, both on every core the process may use.
#   scripts/pysph_compare.sh PYSPH            (PYSPH: the pysph command of an environment
#                                             with PySPH installed, e.g. from PyPI)
# PySPH's "Run took" includes a fixed start-up cost, so it is run for 20 and for 200 steps and
# the rate is taken from the difference. Keep the machine otherwise idle.
set -euo pipefail
PYSPH=${1:?give the pysph command of an environment with PySPH}
HERE=$(cd "$(dirname "$0")/.." && pwd)
WORK=$(mktemp -d)
cd "$WORK"
run_time() {  # steps -> seconds of PySPH's run (from its .info file)
  "$PYSPH" run dam_break_3d --openmp --max-steps "$1" --disable-output -d "out$1" > "log$1" 2>&1
  python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['cpu_time'])" out"$1"/dam_break_3d.info
}
particles=143051
short=$(run_time 20)
long=$(run_time 200)
python3 -c "
short, long, n = $short, $long, $particles
print(f'PySPH dam_break_3d: {n} particles, 20 steps {short:.1f} s, 200 steps {long:.1f} s: '
      f'{n * 180 / (long - short):.3g} particle-steps/s')"
"$HERE/.venv/bin/debrismps" bench --particles "$particles" --steps 200 --warmup 100
rm -rf "$WORK"
