"""The collapse of a granular column under the mu(I) law against Lube et al. (2005)
(``examples/granular_collapse.toml``; docs/rheology.md).

A column L_i long and H_i high against the back wall of a tank, a slab periodic across (their
quasi-2-D channel), released at t = 0 on a no-slip bed. Lube et al. found the deposit's runout
from the back wall, L_inf, to follow the aspect ratio a = H_i / L_i alone, whatever the grains:
(L_inf - L_i) / L_i = 1.2 a for a < 2.3 and 1.9 a^(2/3) beyond.

* The front is that of the dam break (``analysis.front``: the largest x of fluid particles with
  at least 5 neighbours, plus d0/2), recorded every ``collapse.RECORD_EVERY`` seconds with
  the kinetic energy.
* The collapse is over when, after the peak of the kinetic energy, the front advances less than
  d0 in the next STILL seconds (at d0 = 5 mm, 5 cm/s against the 1-1.4 m/s of the fall): the
  front then is L_inf. The regularised law lets the deposit creep on (about (tau / p) /
  (mu_s m), docs/rheology.md); the front at the end of the run is reported beside it.
* Metric: |runout - Lube's| / Lube's, runout = (L_inf - L_i) / L_i; tolerance 15 %, the scatter
  of Lube et al.'s own runouts about their fit (their figure 5, four granular materials).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..analysis.front import front_position
from ..kinds import Kind
from .collapse import deposit_figure, run_collapse
from .common import CaseResult, example_case, simulation_for

CASE = "granular_collapse"
TOLERANCE = 0.15
STILL = 0.1  # s
# (L_i, H_i) of each aspect ratio, m: the example's column is a = 1.
COLUMNS = {0.5: (0.1, 0.05), 1.0: (0.1, 0.1), 2.0: (0.05, 0.1), 4.0: (0.025, 0.1)}


def lube_runout(aspect_ratio: float) -> float:
    """(L_inf - L_i) / L_i of Lube et al. (2005) for quasi-2-D columns."""
    a = aspect_ratio
    return 1.2 * a if a < 2.3 else 1.9 * a ** (2.0 / 3.0)


def run_aspect_ratio(aspect_ratio: float, out: Path, progress: bool = True,
                     d0: float | None = None) -> CaseResult:
    length, height = COLUMNS[aspect_ratio]
    name = f"granular_collapse_a{aspect_ratio:g}"
    overrides = {"case": {"name": name},
                 "geometry": {"column_length": length, "column_height": height}}
    if d0:
        overrides["particles"] = {"d0": d0}
    case = example_case(CASE, overrides)
    sim = simulation_for(case, progress)
    outcome, t, front, energy, at, stopped = run_collapse(
        sim, lambda s: front_position(s.state, s.stepper.neighbourhood, case.particles.d0),
        case.particles.d0, STILL)
    runout = (front[at] - length) / length
    expected = lube_runout(aspect_ratio)
    error = abs(runout - expected) / expected
    value = error if outcome.status == "completed" and stopped else float("nan")
    state = sim.state
    fluid = state.kind == Kind.FLUID
    png = deposit_figure(out, name, state.position[fluid, 0], state.position[fluid, 2],
                         ([0, length, length], [height, height, 0]),
                         (length * (1.0 + expected), "Lube et al. (2005)"),
                         (front[at], f"front when stopped ({t[at]:.2f} s)"), "x",
                         "x from the back wall [m]", f"{name}: runout error {100 * error:.1f} %")
    details = {"aspect_ratio": aspect_ratio, "column_length": length, "column_height": height,
               "runout": float(runout), "runout_lube": expected,
               "stopped_at": float(t[at]), "front_stopped": float(front[at]),
               "front_end": float(front[-1]),
               "runout_end": float((front[-1] - length) / length),
               "deposit_height": float(state.position[fluid, 2].max() + 0.5 * case.particles.d0),
               "d0": case.particles.d0, "status": outcome.status,
               "history": {"t": t.tolist(), "front": front.tolist(),
                           "kinetic_energy_per_mass": energy.tolist()}}
    return CaseResult(name, "|runout - Lube et al.'s| / Lube et al.'s", value, TOLERANCE,
                      details=details, figure=png.name)


def run_a05(out: Path, progress: bool = True, d0: float | None = None) -> CaseResult:
    return run_aspect_ratio(0.5, out, progress, d0)


def run_a1(out: Path, progress: bool = True, d0: float | None = None) -> CaseResult:
    return run_aspect_ratio(1.0, out, progress, d0)


def run_a2(out: Path, progress: bool = True, d0: float | None = None) -> CaseResult:
    return run_aspect_ratio(2.0, out, progress, d0)


def run_a4(out: Path, progress: bool = True, d0: float | None = None) -> CaseResult:
    return run_aspect_ratio(4.0, out, progress, d0)
