"""Check a finished sweep against its cases run one by one with ``debrismps run``.

Every member of the sweep file is run again as a plain ``debrismps run BASE --set ...`` (the
base case with the sweep's ``[set]`` and the member's own values, one numba thread, ``--jobs``
at a time), then compared with the sweep's member: every file byte for byte (snapshot and
checkpoint arrays value for value, without their wall-clock entries; the summary's status,
steps, time, particles and collisions) and the sweep's metrics with the same metrics read from
the plain run. Prints a markdown table and exits 1 if anything differs.

    .venv/bin/python scripts/sweep_versus_runs.py SWEEP.toml SWEEP_DIR REFERENCE_DIR [--jobs 2]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from debrismps.case import format_assignment
from debrismps.io.files import read_json
from debrismps.sweep.design import expand
from debrismps.sweep.results import member_metrics
from debrismps.sweep.spec import load_sweep

SUMMARY_KEYS = ("status", "steps", "simulated_time", "particles", "collisions")


def run_references(sweep_file: Path, reference: Path, jobs: int, figures: bool) -> dict:
    sweep, base = load_sweep(sweep_file)
    members = expand(sweep, base)
    env = {**os.environ, "NUMBA_NUM_THREADS": "1"}
    running, dirs = [], {}
    for member in members:
        run_dir = reference / member.id
        dirs[member.id] = run_dir
        if read_json(run_dir / "summary.json").get("status") == "completed":
            continue
        command = [sys.executable, "-m", "debrismps", "run", str(base), "--out", str(run_dir),
                   "--force", "--quiet", *([] if figures else ["--no-figures"])]
        for key, value in member.overrides.items():
            command += ["--set", format_assignment(key, value)]
        print("$", " ".join(command), flush=True)
        running.append(subprocess.Popen(command, env=env))
        if len(running) == jobs:
            if any(p.wait() != 0 for p in running):
                sys.exit("a reference run failed")
            running = []
    if any(p.wait() != 0 for p in running):
        sys.exit("a reference run failed")
    return {m.id: (m, dirs[m.id]) for m in members}, sweep


def differences(member: Path, reference: Path) -> list[str]:
    """The files that differ between two run directories (empty: the same run)."""
    found = []
    names = sorted(p.relative_to(reference) for p in reference.rglob("*") if p.is_file())
    theirs = sorted(p.relative_to(member) for p in member.rglob("*") if p.is_file())
    if names != theirs:
        found.append(f"file lists differ: {sorted(set(names) ^ set(theirs))}")
    for name in set(names) & set(theirs):
        if name.suffix == ".npz":
            with np.load(member / name) as got, np.load(reference / name) as want:
                for key in want.files:
                    if "wall_time" not in key and not np.array_equal(got[key], want[key]):
                        found.append(f"{name}:{key}")
        elif name.name == "summary.json":
            got, want = read_json(member / name), read_json(reference / name)
            found += [f"summary.json:{k}" for k in SUMMARY_KEYS if got.get(k) != want.get(k)]
        elif (member / name).read_bytes() != (reference / name).read_bytes():
            found.append(str(name))
    return found


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sweep_file", type=Path)
    parser.add_argument("sweep_dir", type=Path)
    parser.add_argument("reference_dir", type=Path)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--figures", action="store_true",
                        help="the sweep ran with member figures (compare them too)")
    args = parser.parse_args()
    references, sweep = run_references(args.sweep_file, args.reference_dir, args.jobs,
                                       args.figures)
    rows = {r["id"]: r for r in json.loads((args.sweep_dir / "sweep.json").read_text())
            ["members"]}
    columns = sweep.metrics.columns()
    print("| member | values | " + " | ".join(columns) + " | files |")
    print("|---|---|" + "---|" * (len(columns) + 1))
    failed = False
    for member_id, (member, reference) in references.items():
        mine = member_metrics(reference, sweep.metrics)
        cells = []
        for column in columns:
            same = rows[member_id].get(column) == mine.get(column)
            failed |= not same
            cells.append(f"{mine.get(column)}" + ("" if same else
                                                   f" (sweep: {rows[member_id].get(column)})"))
        found = differences(args.sweep_dir / "members" / member_id, reference)
        failed |= bool(found)
        values = ", ".join(f"{k} = {v}" for k, v in member.values.items()) or "base"
        print(f"| {member_id} | {values} | " + " | ".join(cells) + " | "
              + ("identical" if not found else "differ: " + "; ".join(found[:5])) + " |")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
