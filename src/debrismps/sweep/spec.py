"""Sweep files: TOML validated into a ``Sweep`` (docs/sweeps.md has the reference).

A sweep names a base case file, values set in every member (``[set]``), the parameters with
their values or ranges, the design that combines them, the metrics read from every member's
run directory and optional targets for a misfit. Keys of cases are dotted (``rheology.d_m``);
in TOML they may be written bare (``rheology.d_m = [...]``, which TOML reads as a nested table)
or quoted (``"rheology.d_m" = [...]``): both mean the same.
"""

from __future__ import annotations

import difflib
import math
from pathlib import Path
from typing import Any, Literal

from pydantic import Field, ValidationError, field_validator, model_validator

from ..case import (Case, CaseError, Section, _models_in, format_validation_error, parse_case,
                    read_case_table, read_toml)
from ..sections import validate_strictly

Design = Literal["grid", "one-at-a-time", "latin-hypercube", "members"]

# What ``analysis.reproduction.case_metrics`` needs for each reading: the gauge at the station,
# the profile there at the profile's time (depth and mean velocity are the gauge reading at it).
GAUGE_READINGS = ("flow_depth_m", "mean_velocity_m_s", "steady_after_s")
PROFILE_READINGS = ("flow_depth_m", "mean_velocity_m_s", "surface_velocity_m_s",
                    "near_bed_velocity_m_s", "surface_level_m")
Reading = Literal["flow_depth_m", "mean_velocity_m_s", "steady_after_s", "surface_velocity_m_s",
                  "near_bed_velocity_m_s", "surface_level_m"]


class Range(Section):
    """A continuous parameter of a Latin hypercube: uniform in [min, max], or in its log."""

    min: float
    max: float
    log: bool = False

    @model_validator(mode="after")
    def _ordered(self):
        if not self.min < self.max:
            raise ValueError(f"min = {self.min} must be below max = {self.max}")
        if self.log and self.min <= 0:
            raise ValueError(f"log = true needs min > 0 (got min = {self.min})")
        return self


class Metrics(Section):
    """What is read from every member: fronts at times, and the gauge and profile readings at
    ``station`` at ``profile_time`` (the rules of ``analysis.reproduction``)."""

    front_times: tuple[float, ...] = ()  # s: columns front_m@<t>
    station: float | None = None  # m: x of the gauge and profile readings
    profile_time: float | None = Field(None, gt=0)  # s
    readings: tuple[Reading, ...] = ()
    findings: Literal["a", "b", "c"] | None = None  # judge the paper's findings of that case

    @model_validator(mode="after")
    def _station_given(self):
        if self.readings and (self.station is None or self.profile_time is None):
            raise ValueError("readings need station and profile_time")
        return self

    def columns(self) -> list[str]:
        """The metric columns of the results, in order."""
        return [front_column(t) for t in self.front_times] + list(self.readings)


class Target(Section):
    metric: str
    value: float
    weight: float = Field(1.0, gt=0)
    scale: float | None = Field(None, gt=0)  # default |value| (1 where value is 0)

    def spread(self) -> float:
        return self.scale if self.scale is not None else (abs(self.value) or 1.0)


class Sweep(Section):
    name: str = "sweep"
    base: str  # the base case file, relative to the sweep file
    design: Design
    samples: int | None = Field(None, ge=1)  # latin-hypercube
    seed: int | None = Field(None, ge=0)  # latin-hypercube
    set: dict[str, Any] = {}
    parameters: dict[str, list | Range] = {}
    members: list[dict[str, Any]] = []
    metrics: Metrics = Metrics()
    targets: list[Target] = []

    @field_validator("set", "parameters", mode="before")
    @classmethod
    def _dotted(cls, table):
        return dotted_keys(table) if isinstance(table, dict) else table

    @field_validator("members", mode="before")
    @classmethod
    def _dotted_members(cls, members):
        if isinstance(members, list):
            return [dotted_keys(m) if isinstance(m, dict) else m for m in members]
        return members

    @model_validator(mode="after")
    def _design_complete(self):
        d = self.design
        if d == "members":
            if not self.members:
                raise ValueError('design = "members" needs a [[members]] list')
            if self.parameters:
                raise ValueError('design = "members" takes its values from [[members]]; '
                                 'leave [parameters] out')
            return self
        if self.members:
            raise ValueError(f'[[members]] is only read with design = "members" (design = "{d}")')
        if not self.parameters:
            raise ValueError(f'design = "{d}" needs [parameters]')
        if d == "latin-hypercube":
            if self.samples is None or self.seed is None:
                raise ValueError('design = "latin-hypercube" needs samples and seed')
        elif self.samples is not None or self.seed is not None:
            raise ValueError('samples and seed are only read with design = "latin-hypercube"')
        for key, values in self.parameters.items():
            if isinstance(values, Range) and d != "latin-hypercube":
                raise ValueError(f"parameters.{key}: a range (min, max) needs design = "
                                 f'"latin-hypercube"; give a list of values for "{d}"')
            if isinstance(values, list) and not values:
                raise ValueError(f"parameters.{key}: the list of values is empty")
        return self

    @model_validator(mode="after")
    def _targets_known(self):
        columns = self.metrics.columns()
        for target in self.targets:
            if target.metric not in columns:
                raise ValueError(f"targets: metric {target.metric!r} is not collected; the "
                                 f"metrics are {', '.join(columns) or 'none'} ([metrics])")
        return self

    def parameter_names(self) -> list[str]:
        if self.design == "members":
            return list(dict.fromkeys(k for member in self.members for k in member))
        return list(self.parameters)


def front_column(t: float) -> str:
    return f"front_m@{float(t)}"


def dotted_keys(table: dict) -> dict:
    """``{"rheology": {"d_m": v}}`` and ``{"rheology.d_m": v}`` both to the second form."""
    flat = {}
    for key, value in table.items():
        if "." not in key and isinstance(value, dict) and not _is_range(value):
            flat.update({f"{key}.{inner}": v for inner, v in value.items()})
        else:
            flat[key] = value
    return flat


def _is_range(value: dict) -> bool:
    return "min" in value or "max" in value


def check_case_key(key: str) -> None:
    """Refuse a dotted key that names no value of a case, suggesting the closest."""
    section, _, name = key.partition(".")
    if section not in Case.model_fields or not name or "." in name:
        close = difflib.get_close_matches(section, list(Case.model_fields), n=1)
        hint = f"; did you mean '{close[0]}.{name}'?" if close and name else ""
        raise CaseError(f"{key!r} is not a case key: write section.key, e.g. rheology.d_m{hint}")
    fields = {f for model in _models_in(Case.model_fields[section].annotation)
              for f in model.model_fields}
    if name not in fields:
        close = difflib.get_close_matches(name, sorted(fields), n=1)
        hint = f"; did you mean '{section}.{close[0]}'?" if close else ""
        raise CaseError(f"{key!r} is not a case key{hint} (allowed in [{section}]: "
                        f"{', '.join(sorted(fields))})")


def load_sweep(path: Path, overrides: dict[str, Any] | None = None) -> tuple[Sweep, Path]:
    """The sweep file at ``path`` with ``overrides`` added to its ``[set]``, and its base case
    file; every mistake is a ``CaseError`` naming the key."""
    path = Path(path)
    raw = read_toml(path, "sweep file")
    try:
        sweep = validate_strictly(Sweep, raw)
    except ValidationError as error:
        raise CaseError(f"sweep file {str(path)!r} is not a valid sweep:\n"
                        f"{format_validation_error(error, Sweep)}") from None
    if overrides:
        sweep = sweep.model_copy(update={"set": {**sweep.set, **overrides}})
    try:
        base = (path.parent / sweep.base).resolve()
        found = base.is_file()
    except (OSError, ValueError):  # a NUL byte, a loop of links
        base, found = sweep.base, False
    if not found:
        raise CaseError(f"sweep file {str(path)!r}: base = {sweep.base!r} is not a file "
                        f"({base})")
    for key in [*sweep.set, *sweep.parameter_names()]:
        check_case_key(key)
    both = sorted(set(sweep.set) & set(sweep.parameter_names()))
    if both:
        raise CaseError(f"{', '.join(both)}: both in [set] and varied by the design; "
                        f"keep each key in one place")
    check_measured(sweep.metrics, base_case(sweep, base))
    check_values(sweep, base)
    return sweep, base


def trial_values(sweep: Sweep) -> list[tuple[str, Any]]:
    """Every value the design gives each parameter: a list's entries, a range's ends, each
    member's values."""
    if sweep.design == "members":
        return [item for member in sweep.members for item in member.items()]
    return [(key, value) for key, values in sweep.parameters.items()
            for value in ((values.min, values.max) if isinstance(values, Range) else values)]


def check_values(sweep: Sweep, base: Path) -> None:
    """Set each parameter's values alone on the base case with ``[set]``: a value refused on
    its own (a key the base case has not, a wrong type, a value out of its range) refuses the
    sweep, naming the key, before any member runs; one refused only beside other values (C
    at or above C_star) fails its members alone."""
    for key, value in trial_values(sweep):
        try:
            validate_strictly(Case, read_case_table(base, {**sweep.set, key: value}))
        except ValidationError as error:
            own = [line for line in format_validation_error(error).splitlines()
                   if line.split(":")[0] == key]
            if own:
                raise CaseError(f"the base case {str(base)!r} cannot take {key} = {value!r}:\n"
                                + "\n".join(own)) from None


def base_case(sweep: Sweep, base: Path) -> Case:
    """The base case with ``[set]`` applied: one-at-a-time's unchanged member, and what the
    metrics are checked against."""
    source = f"the base case {str(base)!r} with [set]"
    return parse_case(read_case_table(base, sweep.set), source=source)


def check_measured(metrics: Metrics, case: Case) -> None:
    """Refuse metrics the case does not record (a gauge or profile missing at the station)."""
    m = case.measurements
    station = metrics.station
    gauge_needs = [r for r in metrics.readings if r in GAUGE_READINGS]
    if gauge_needs and not any(math.isclose(x, station, abs_tol=1e-9) for x in m.gauges):
        raise CaseError(f"metrics.readings {', '.join(gauge_needs)} need a gauge at "
                        f"metrics.station = {station} m: add it to measurements.gauges "
                        f"(now {list(m.gauges)}) in the base case or [set]")
    profile_needs = [r for r in metrics.readings if r in PROFILE_READINGS]
    if profile_needs:
        at_station = (m.profile_station is not None
                      and math.isclose(m.profile_station, station, abs_tol=1e-9))
        at_time = any(math.isclose(t, metrics.profile_time, abs_tol=1e-9)
                      for t in m.profile_times)
        if not (at_station and at_time):
            raise CaseError(f"metrics.readings {', '.join(profile_needs)} need a profile at "
                            f"x = {station} m, t = {metrics.profile_time} s: set "
                            f"measurements.profile_station (now {m.profile_station}) and "
                            f"measurements.profile_times (now {list(m.profile_times)}) in the "
                            f"base case or [set]")
