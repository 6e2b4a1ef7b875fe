"""A hydrograph: the discharge Q(t) of an inflow, constant or read from a CSV file.

The file (docs/case-files.md, "Hydrograph files"): UTF-8 text, a byte-order mark allowed (a
spreadsheet's "CSV UTF-8" writes one); rows of comma-separated fields, the first two time [s]
and discharge [m^3/s], further fields ignored; lines that are blank or start with ``#`` are
comments. The first line that is not a comment is a header if none of its fields is a
number, and a data row otherwise, so a typo in the first row is an error, not a header. Times
increase strictly, discharges are finite and not negative.

Q is linear between the rows and held at the first row's discharge before its time and at the
last row's after it. A file is read once, by pyarrow's CSV reader (3 million rows in a
fraction of a second); only a file that reader refuses is read again line by line, to name the
line that is wrong. The volume to a time comes from the integral precomputed at the rows, so a
time-series row costs a binary search, whatever the hydrograph's length.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

EXPECTED = "expected two numbers 'time, discharge'"
BOM = "\ufeff".encode("utf-8")


@dataclass(frozen=True)
class Hydrograph:
    """Discharge Q(t) in m^3/s, linear between the given points, constant beyond them."""

    times: np.ndarray
    discharges: np.ndarray
    # The integral of Q from the first time to each time, m^3 (trapezoids: exact for linear Q).
    cumulative: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        t, q = np.asarray(self.times, float), np.asarray(self.discharges, float)
        object.__setattr__(self, "times", t)
        object.__setattr__(self, "discharges", q)
        steps = np.diff(t) * (q[1:] + q[:-1]) / 2
        object.__setattr__(self, "cumulative", np.concatenate([[0.0], np.cumsum(steps)]))

    @classmethod
    def constant(cls, discharge: float) -> "Hydrograph":
        return cls(np.array([0.0]), np.array([float(discharge)]))

    @classmethod
    def from_csv(cls, path: Path) -> "Hydrograph":
        """The hydrograph of a CSV file (the module's format). Raises ValueError naming the
        line of a bad row, a negative discharge or a time that does not increase; OSError if
        the file cannot be read."""
        path = Path(path)
        data = path.read_bytes().removeprefix(BOM)
        table = _read_fast(data)
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError:
            raise ValueError(f"{path}: not UTF-8 text") from None
        times, discharges = table if table is not None else _read_rows(text, path)
        _check(times, discharges, text, path)
        return cls(times, discharges)

    def __call__(self, t: float) -> float:
        return float(np.interp(t, self.times, self.discharges))

    def _integral(self, t: float) -> float:
        """The integral of Q from the first time to ``t`` (negative before it), m^3."""
        times, q = self.times, self.discharges
        if t <= times[0]:
            return float(q[0] * (t - times[0]))
        if t >= times[-1]:
            return float(self.cumulative[-1] + q[-1] * (t - times[-1]))
        k = int(np.searchsorted(times, t, side="right")) - 1
        return float(self.cumulative[k] + (t - times[k]) * (q[k] + self(t)) / 2)

    def volume(self, t: float) -> float:
        """Integral of Q from 0 to t, m^3."""
        return self._integral(t) - self._integral(0.0) if t > 0 else 0.0

    @property
    def peak(self) -> float:
        return float(self.discharges.max())


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _without_comment_lines(data: bytes) -> bytes:
    """``data`` less its lines that start with ``#`` (after white space)."""
    pieces, start = [], 0
    position = data.find(b"#")
    while position >= 0:
        line_start = data.rfind(b"\n", 0, position) + 1
        line_end = data.find(b"\n", position)
        line_end = len(data) if line_end < 0 else line_end + 1
        if not data[line_start:position].strip():
            pieces.append(data[start:line_start])
            start = line_end
        position = data.find(b"#", line_end)
    if not pieces:
        return data
    pieces.append(data[start:])
    return b"".join(pieces)


def _read_fast(data: bytes) -> tuple[np.ndarray, np.ndarray] | None:
    """Times and discharges by pyarrow's CSV reader, or None where it refuses the file (the
    rows are then read one by one, to name the line)."""
    import pyarrow as pa
    import pyarrow.csv as pa_csv

    data = _without_comment_lines(data).lstrip()
    end = data.find(b"\n")
    first = (data if end < 0 else data[:end]).decode("utf-8", errors="replace")
    header = not any(_is_number(f) for f in next(csv.reader([first]), []))
    try:
        table = pa_csv.read_csv(
            io.BytesIO(data),
            read_options=pa_csv.ReadOptions(autogenerate_column_names=True,
                                            skip_rows=int(header)),
            convert_options=pa_csv.ConvertOptions(
                column_types={"f0": pa.float64(), "f1": pa.float64()},
                include_columns=["f0", "f1"], null_values=[],
                quoted_strings_can_be_null=False))
    except (pa.ArrowException, KeyError):
        return None
    if table.num_rows == 0:
        return None
    return (table.column("f0").to_numpy(zero_copy_only=False),
            table.column("f1").to_numpy(zero_copy_only=False))


def _data_rows(text: str):
    """(line number, fields) of every data row, the header and comments passed over."""
    first = True
    for number, row in enumerate(csv.reader(io.StringIO(text)), start=1):
        if not "".join(row).strip() or row[0].strip().startswith("#"):
            continue
        if first:
            first = False
            if not any(_is_number(f) for f in row):
                continue
        yield number, row


def _read_rows(text: str, path: Path) -> tuple[np.ndarray, np.ndarray]:
    """The rows one by one; ValueError naming the first line that is not two numbers."""
    times, discharges = [], []
    for number, row in _data_rows(text):
        try:
            if len(row) < 2:
                raise ValueError
            t, q = float(row[0]), float(row[1])
        except ValueError:
            raise ValueError(f"{path}:{number}: {EXPECTED}, got {','.join(row)!r}") from None
        times.append(t)
        discharges.append(q)
    if not times:
        raise ValueError(f"{path}: no data rows")
    return np.array(times), np.array(discharges)


def _check(times: np.ndarray, discharges: np.ndarray, text: str, path: Path) -> None:
    """Finite values, discharges not negative, times increasing; the error names the line."""
    problems = [
        (~(np.isfinite(times) & np.isfinite(discharges)),
         lambda k: "time and discharge must be finite"),
        (discharges < 0, lambda k: f"discharge {discharges[k]} m^3/s is negative"),
        (np.concatenate([[False], np.diff(times) <= 0]),
         lambda k: f"time {times[k]} s does not increase"),
    ]
    for bad, message in problems:
        if bad.any():
            k = int(np.argmax(bad))
            raise ValueError(f"{path}:{_line_of_row(text, k)}: {message(k)}")


def _line_of_row(text: str, k: int) -> int:
    for index, (number, _) in enumerate(_data_rows(text)):
        if index == k:
            return number
    return 0
