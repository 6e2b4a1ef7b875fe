"""How long a long hydrograph costs: reading a file of N rows, and the inflow volume that every
time-series row asks for, on a short and a long hydrograph (docs/case-files.md).

    .venv/bin/python scripts/hydrograph_speed.py [--rows 3000000] [--repeats 3]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from debrismps.boundaries.hydrograph import Hydrograph


def write_file(path: Path, rows: int) -> None:
    t = np.arange(rows) * 1e-3
    q = 0.002 + 0.0015 * np.sin(t)
    with open(path, "w", encoding="utf-8") as stream:
        stream.write("\ufeff# a long synthetic hydrograph\ntime_s,discharge_m3_s\n")
        np.savetxt(stream, np.column_stack([t, q]), delimiter=",", fmt="%.9g")


def volume_calls(hydrograph: Hydrograph, calls: int) -> float:
    """Seconds per call of ``volume`` at times spread over the hydrograph."""
    times = np.linspace(0.0, hydrograph.times[-1], calls)
    started = time.perf_counter()
    for t in times:
        hydrograph.volume(t)
    return (time.perf_counter() - started) / calls


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=3_000_000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as directory:
        path = Path(directory) / "long.csv"
        write_file(path, args.rows)
        size = path.stat().st_size / 1e6
        reads = []
        for _ in range(args.repeats):
            started = time.perf_counter()
            long = Hydrograph.from_csv(path)
            reads.append(time.perf_counter() - started)
    print(f"read {args.rows} rows ({size:.0f} MB): "
          + ", ".join(f"{s:.2f}" for s in reads) + " s")
    short = Hydrograph(long.times[:1000].copy(), long.discharges[:1000].copy())
    for name, h in (("1000 rows", short), (f"{args.rows} rows", long)):
        print(f"volume(t), {name}: {volume_calls(h, 20_000) * 1e6:.1f} us per call")


if __name__ == "__main__":
    main()
