"""The slump test of a Bingham material against Pashias et al. (1996)
(``examples/slump_bingham.toml``; docs/rheology.md).

A cylinder H high, released from its mould at t = 0 on a no-slip plate, slumps until the
stress is everywhere below the yield stress. Pashias et al.'s model (the column yields where
its weight exceeds twice the yield stress, the part above rides on it unsheared):
s / H = 1 - 2 tau' (1 - ln 2 tau'), tau' = tau_y / (rho g H), for 2 tau' < 1.

* The height on the axis: the highest fluid particle within ``AXIS`` d0 of the cylinder's
  axis, plus d0/2 (H itself at t = 0), recorded every ``collapse.RECORD_EVERY`` seconds with
  the kinetic energy.
* The slump is over when, after the peak of the kinetic energy, the height falls less than
  d0/4 in the next STILL seconds; the height then is h, and s = H - h. The regularised law lets
  the deposit creep at less than 1/m (m: Papanastasiou's), H/m = 4 mm/s at the example's
  m = 25 s, a tenth of d0/4 in STILL; the height at the end of the run is reported beside it.
* Metric: |s/H - Pashias et al.'s| / Pashias et al.'s; tolerance 10 % (the issue's), about
  the scatter of Pashias et al.'s measured slumps about their model (their figure 4).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..kinds import Kind
from .collapse import deposit_figure, run_collapse
from .common import CaseResult, example_case, simulation_for

CASE = "slump_bingham"
TOLERANCE = 0.10
STILL = 0.1  # s
AXIS = 2.0  # the axis's column: particles within this many d0 of it


def pashias_slump(dimensionless_yield_stress: float) -> float:
    """s / H = 1 - 2 tau' (1 - ln 2 tau') of Pashias et al. (1996), 2 tau' < 1."""
    t = 2.0 * dimensionless_yield_stress
    if not 0.0 < t < 1.0:
        raise ValueError(f"tau' = {dimensionless_yield_stress}: the model holds for "
                         f"0 < tau' < 0.5")
    return 1.0 - t * (1.0 - math.log(t))


def axis_height(position: np.ndarray, kind: np.ndarray, axis, d0: float) -> float:
    """The top of the fluid on the axis: the highest fluid particle within AXIS d0 of the
    vertical line through ``axis`` (x, y), plus d0/2; 0 where none is."""
    fluid = kind == Kind.FLUID
    x, y, z = position[fluid].T
    near = (x - axis[0]) ** 2 + (y - axis[1]) ** 2 < (AXIS * d0) ** 2
    return float(z[near].max() + 0.5 * d0) if near.any() else 0.0


def run_yield_stress(dimensionless: float, out: Path, progress: bool = True,
                     d0: float | None = None) -> CaseResult:
    name = f"{CASE}_tau{dimensionless:g}"
    base = example_case(CASE)
    column = base.geometry.fluid_upper[2] - base.geometry.fluid_lower[2]
    weight = base.fluid.density * base.gravity.magnitude
    overrides = {"case": {"name": name},
                 "rheology": {"yield_stress": dimensionless * weight * column}}
    if d0:
        overrides["particles"] = {"d0": d0}
    case = example_case(CASE, overrides)
    spacing = case.particles.d0
    axis = case.geometry.fluid_cylinder.axis
    sim = simulation_for(case, progress)
    outcome, t, height, energy, at, stopped = run_collapse(
        sim, lambda s: axis_height(s.state.position, s.state.kind, axis, spacing),
        0.25 * spacing, STILL)
    slump = (column - height[at]) / column
    expected = pashias_slump(dimensionless)
    error = abs(slump - expected) / expected
    value = error if outcome.status == "completed" and stopped else float("nan")
    state = sim.state
    fluid = state.kind == Kind.FLUID
    radius = case.geometry.fluid_cylinder.radius
    position = state.position[fluid]
    png = deposit_figure(out, name, np.hypot(position[:, 0] - axis[0], position[:, 1] - axis[1]),
                         position[:, 2], ([0, radius, radius], [column, column, 0]),
                         (column * (1.0 - expected), "Pashias et al. (1996)"),
                         (height[at], f"height on the axis when stopped ({t[at]:.2f} s)"), "z",
                         "distance from the axis [m]", f"{name}: slump error {100 * error:.1f} %")
    details = {"dimensionless_yield_stress": dimensionless,
               "yield_stress": case.rheology.yield_stress, "column_height": column,
               "slump": float(slump), "slump_pashias": expected,
               "stopped_at": float(t[at]), "height_stopped": float(height[at]),
               "height_end": float(height[-1]),
               "slump_end": float((column - height[-1]) / column),
               "creep_after_stop": float((height[at] - height[-1]) / max(t[-1] - t[at], 1e-12)),
               "d0": spacing, "status": outcome.status,
               "history": {"t": t.tolist(), "height": height.tolist(),
                           "kinetic_energy_per_mass": energy.tolist()}}
    return CaseResult(name, "|slump - Pashias et al.'s| / Pashias et al.'s", value, TOLERANCE,
                      details=details, figure=png.name)


def run_tau01(out: Path, progress: bool = True, d0: float | None = None) -> CaseResult:
    return run_yield_stress(0.1, out, progress, d0)


def run_tau02(out: Path, progress: bool = True, d0: float | None = None) -> CaseResult:
    return run_yield_stress(0.2, out, progress, d0)
