"""Time series in CSV: one row per output time, flushed at once so a crash keeps the rows."""

from __future__ import annotations

import csv
from pathlib import Path


class TimeSeriesWriter:
    """CSV rows keyed by a time column ``t``. With ``resume_after``, the rows of an earlier run
    up to that time are kept and the new rows follow them (a resumed run)."""

    def __init__(self, path: Path, columns: list[str], resume_after: float | None = None):
        self.path = Path(path)
        self.columns = columns
        kept: list[list[str]] = []
        if resume_after is not None and self.path.exists():
            with open(self.path, newline="", encoding="utf-8") as stream:
                rows = list(csv.reader(stream))[1:]
            kept = [r for r in rows if r and float(r[0]) <= resume_after + 1e-12]
        self._stream = open(self.path, "w", newline="", encoding="utf-8")
        self._writer = csv.writer(self._stream)
        self._writer.writerow(columns)
        self._writer.writerows(kept)
        self._stream.flush()

    def append(self, row: dict) -> None:
        self._writer.writerow([_format(row[c]) for c in self.columns])
        self._stream.flush()

    def close(self) -> None:
        self._stream.close()


def _format(value) -> str:
    if isinstance(value, float):
        return f"{value:.9g}"
    return str(value)


def read_timeseries(path: Path) -> dict[str, list[float]]:
    with open(path, newline="", encoding="utf-8") as stream:
        rows = list(csv.DictReader(stream))
    return {k: [float(r[k]) for r in rows] for k in (rows[0].keys() if rows else [])}
