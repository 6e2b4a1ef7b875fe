#!/usr/bin/env bash
# Copy the small files of a reproduction (or sensitivity) series into docs/results/NAME:
# the comparison files and, per case, summary.json and the CSV time series; no snapshots.
#   scripts/collect_results.sh SERIES_DIR docs/results/NAME
set -euo pipefail
src=$1; dst=$2
mkdir -p "$dst"
for f in report.md reproduction.json fig2_planview.png fig3_profiles.png sensitivity.md \
         sensitivity.json series.json; do
  [ -f "$src/$f" ] && cp "$src/$f" "$dst/"
done
for run in "$src"/*/; do
  name=$(basename "$run")
  [ -f "$run/summary.json" ] || continue
  mkdir -p "$dst/$name"
  for f in summary.json case.json timeseries.csv gauges.csv profiles.csv; do
    [ -f "$run/$f" ] && cp "$run/$f" "$dst/$name/"
  done
done
echo "collected $src into $dst"
