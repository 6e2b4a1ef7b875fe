"""The results of a sweep: one row per member, written as sweep.csv, sweep.parquet, sweep.json.

A row holds the member's id, its parameter values, its metrics (read from its run directory
by ``analysis.reproduction.case_metrics``, so a member that ended early has empty cells where
it reached nothing), the misfit to the targets, its status and reason, wall time and speed.
Metrics are read again at every invocation: changing ``[metrics]`` or ``[[targets]]`` needs no
new runs.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from ..analysis.reproduction import PAPER_FINDINGS, case_metrics, time_key
from ..io.files import read_json, write_atomic, write_json
from ..paper import FRONT_TIMES, PROFILE_TIME, STATION
from .spec import Metrics, Sweep, Target, front_column

CSV_FILE = "sweep.csv"
PARQUET_FILE = "sweep.parquet"
JSON_FILE = "sweep.json"


def member_metrics(run_dir: Path, metrics: Metrics) -> dict[str, Any]:
    """The metric columns of one member (None where it has no data), and the paper's
    findings of ``metrics.findings`` if asked for."""
    if not (run_dir / "summary.json").is_file():
        return {column: None for column in metrics.columns()}
    front_times = sorted(set(metrics.front_times) | (set(FRONT_TIMES) if metrics.findings
                                                      else set()))
    measured = case_metrics(run_dir, station=_or(metrics.station, STATION),
                            profile_time=_or(metrics.profile_time, PROFILE_TIME),
                            front_times=front_times)
    row = {front_column(t): measured["front_m"][time_key(t)] for t in metrics.front_times}
    row.update({reading: measured[reading] for reading in metrics.readings})
    if metrics.findings:
        judged = [f.judge({metrics.findings: measured}) for f in PAPER_FINDINGS
                  if f.cases == (metrics.findings,)]
        row.update({f"agrees:{j['id']}": j["agrees"] for j in judged})
        row["findings_agreeing"] = sum(j["agrees"] is True for j in judged)
    return row


def _or(value, default):
    return default if value is None else value


def misfit(row: dict, targets: list[Target]) -> float | None:
    """sqrt(sum w ((metric - value) / scale)^2 / sum w); None if a metric is missing."""
    if any(row.get(t.metric) is None for t in targets):
        return None
    total = sum(t.weight * ((row[t.metric] - t.value) / t.spread()) ** 2 for t in targets)
    return math.sqrt(total / sum(t.weight for t in targets))


def member_row(member_id: str, parameters: dict[str, Any], run_dir: Path, outcome: dict,
               sweep: Sweep) -> dict[str, Any]:
    summary = read_json(run_dir / "summary.json")
    row = {"id": member_id, **parameters, **member_metrics(run_dir, sweep.metrics)}
    if sweep.targets:
        row["misfit"] = misfit(row, sweep.targets)
    row.update({"status": outcome.get("status") or summary.get("status") or "not started",
                "reason": outcome.get("reason", summary.get("message", "")),
                "wall_time_s": summary.get("wall_time_s"),
                "particle_steps_per_s": summary.get("particle_steps_per_s"),
                "steps": summary.get("steps"), "run_dir": str(run_dir)})
    return row


def table_value(value):
    """A cell as csv and parquet hold it: lists as JSON text, whole numbers of a float
    column as floats (``column_values``)."""
    return json.dumps(value) if isinstance(value, (list, tuple, dict)) else value


def column_values(rows: list[dict], column: str) -> list:
    values = [table_value(row.get(column)) for row in rows]
    if any(isinstance(v, float) for v in values):
        values = [float(v) if _is_number(v) else v for v in values]
    return values


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def write_results(out: Path, rows: list[dict], header: dict) -> dict:
    """sweep.csv, sweep.parquet and sweep.json; returns the JSON's content."""
    columns = list(dict.fromkeys(c for row in rows for c in row))
    table = {c: column_values(rows, c) for c in columns}
    partial = out / f".{PARQUET_FILE}.partial"  # replaced whole, like the other two
    pq.write_table(pa.table(table), partial)
    os.replace(partial, out / PARQUET_FILE)
    text = io.StringIO()
    writer = csv.writer(text, lineterminator="\n")
    writer.writerow(columns)
    for index in range(len(rows)):
        writer.writerow(["" if table[c][index] is None else table[c][index] for c in columns])
    write_atomic(out / CSV_FILE, text.getvalue())
    result = {**header, "columns": columns, "members": rows}
    write_json(out / JSON_FILE, result)
    return result


def ranked(rows: list[dict]) -> list[dict]:
    """Members with a misfit, best first."""
    return sorted((r for r in rows if r.get("misfit") is not None), key=lambda r: r["misfit"])
