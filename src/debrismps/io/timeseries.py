"""Time series in CSV: one row per output time, flushed at once so a crash keeps the rows."""

from __future__ import annotations

import csv
from pathlib import Path


class TimeSeriesWriter:
    def __init__(self, path: Path, columns: list[str]):
        self.path = Path(path)
        self.columns = columns
        self._stream = open(self.path, "w", newline="", encoding="utf-8")
        self._writer = csv.writer(self._stream)
        self._writer.writerow(columns)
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
