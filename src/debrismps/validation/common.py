"""Shared pieces of the validation cases."""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from ..backends import make_stepper
from ..case import Case, parse_case, read_case_table
from ..progress import ProgressDisplay
from ..solver.simulation import Simulation


@dataclass
class CaseResult:
    name: str
    metric: str
    value: float
    tolerance: float
    details: dict = field(default_factory=dict)
    figure: str | None = None

    @property
    def passed(self) -> bool:
        return bool(np.isfinite(self.value) and self.value <= self.tolerance)

    def as_dict(self) -> dict:
        return {"name": self.name, "metric": self.metric, "value": float(self.value),
                "tolerance": self.tolerance, "passed": self.passed, "figure": self.figure,
                "details": self.details}


def example_case(name: str, overrides: dict | None = None) -> Case:
    """A case file shipped in ``debrismps/examples``, with nested overrides; a [rheology] or
    [bed] that names another law replaces the file's (one law's parameters are not
    another's)."""
    path = resources.files("debrismps").joinpath("examples", f"{name}.toml")
    raw = read_case_table(Path(str(path)))  # its data files found beside it
    for section, values in (overrides or {}).items():
        if section in ("rheology", "bed") and values.get("law", raw.get(section, {}).get("law")) \
                != raw.get(section, {}).get("law"):
            raw[section] = dict(values)
        else:
            raw.setdefault(section, {}).update(values)
    return parse_case(raw, source=f"example {name!r}")


def run_overrides(d0: float | None = None, end_time: float | None = None) -> dict:
    """The overrides of a case run at another resolution or for another time."""
    overrides = {}
    if d0:
        overrides["particles"] = {"d0": d0}
    if end_time:
        overrides["time"] = {"end_time": end_time}
    return overrides


def simulation_for(case: Case, progress: bool) -> Simulation:
    stepper = make_stepper(case)
    display = ProgressDisplay(case.time.end_time, case.case.name, enabled=progress)
    return Simulation(stepper, case.time.end_time, max_speed=case.numerics.sound_speed,
                      progress=display)


def binned_mean(values: np.ndarray, coordinate: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Mean of ``values`` in each bin of ``coordinate`` (NaN where a bin is empty)."""
    index = np.digitize(coordinate, edges) - 1
    inside = (index >= 0) & (index < len(edges) - 1)
    total = np.bincount(index[inside], weights=values[inside], minlength=len(edges) - 1)
    count = np.bincount(index[inside], minlength=len(edges) - 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, total / np.maximum(count, 1), np.nan)


def figure_path(out: Path, name: str) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    return out / f"{name}.png"
