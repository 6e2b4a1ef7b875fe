"""A lake at rest in a bowl: a curved wall that crosses the lattice must not set still water
moving (docs/walls.md).

Water fills the paraboloid of examples/lake_in_a_bowl.toml to H at its centre. From
``JUDGED_FROM`` on, sampled every ``SAMPLE_INTERVAL``:

* the largest fluid speed, against g H / c0: a weakly compressible fluid settles under its
  weight by the strain g H / c0^2, at the speed of a pressure step rho g H carried by sound,
  Delta p / (rho c0) = g H / c0; pressure noise no larger than the hydrostatic pressure moves
  particles no faster. A current driven by the walls grows past it;
* the flatness of the surface: the height of the highest fluid particle of each column d0 wide
  over the inner half of the lake's radius (away from the shore, where the surface meets the
  bowl), its largest departure from the mean of those heights, against d0 / 2: a flat surface
  of particles on the lattice lies within half a spacing of its mean.

The metric is the larger of the two ratios, within 1.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..kinds import Kind  # noqa: E402
from ..solver.schedules import TimeInterval  # noqa: E402
from .common import CaseResult, example_case, figure_path, run_overrides, simulation_for  # noqa: E402

JUDGED_FROM = 0.3  # s: the start-up's settling is over
SAMPLE_INTERVAL = 0.02  # s
INNER = 0.5  # of the lake's radius: the columns whose surface is judged


def surface_heights(position: np.ndarray, radius: float, d0: float) -> np.ndarray:
    """The highest particle's height in each column d0 wide whose centre lies within
    ``radius`` of the axis."""
    column = np.floor(position[:, :2] / d0).astype(np.int64)
    inner = np.hypot(*((column + 0.5) * d0).T) < radius
    column, height = column[inner], position[inner, 2]
    key = (column[:, 0] - column[:, 0].min()) * 100_003 + (column[:, 1] - column[:, 1].min())
    order = np.lexsort((height, key))
    last = np.r_[key[order][1:] != key[order][:-1], True]
    return height[order][last]


def run(out: Path, progress: bool = True, d0: float | None = None,
        end_time: float | None = None, numerics: dict | None = None) -> CaseResult:
    overrides = run_overrides(d0, end_time)
    if numerics:
        overrides["numerics"] = dict(numerics)
    case = example_case("lake_in_a_bowl", overrides)
    d0 = case.particles.d0
    (bowl,) = case.geometry.walls
    depth = case.geometry.fluid_upper[2] - bowl.vertex[2]
    shore = math.sqrt(2.0 * bowl.radius * depth)
    speed_bound = case.gravity.magnitude * depth / case.numerics.sound_speed
    sim = simulation_for(case, progress)
    times, speeds, departures = [], [], []

    def sample(s) -> None:
        st = s.state
        fluid = st.kind == Kind.FLUID
        heights = surface_heights(st.position[fluid] - np.asarray(bowl.vertex), INNER * shore, d0)
        times.append(s.time)
        speeds.append(float(np.sqrt((st.velocity[fluid] ** 2).sum(axis=1).max())))
        departures.append(float(np.abs(heights - heights.mean()).max()))

    sim.add_callback("sample", sample, TimeInterval(SAMPLE_INTERVAL))
    outcome = sim.run()
    times, speeds, departures = map(np.array, (times, speeds, departures))
    judged = times >= min(JUDGED_FROM, 0.5 * case.time.end_time)
    speed = float(speeds[judged].max()) if judged.any() else math.inf
    departure = float(departures[judged].max()) if judged.any() else math.inf
    value = max(speed / speed_bound, departure / (0.5 * d0))

    png = figure_path(out, "lake_in_a_bowl")
    fig, (left, right) = plt.subplots(1, 2, figsize=(9.0, 3.6), constrained_layout=True)
    left.plot(times, speeds * 1e3, "-", color="tab:blue")
    left.axhline(speed_bound * 1e3, color="k", ls="--", lw=1, label="g H / c0")
    left.set_ylabel("largest fluid speed [mm/s]")
    right.plot(times, departures * 1e3, "-", color="tab:blue")
    right.axhline(0.5 * d0 * 1e3, color="k", ls="--", lw=1, label="d0 / 2")
    right.set_ylabel("surface's largest departure [mm]")
    for ax in (left, right):
        ax.axvspan(0.0, times[judged][0] if judged.any() else times[-1], color="0.92", zorder=0)
        ax.set_xlabel("t [s]")
        ax.legend(fontsize=8)
    fig.suptitle(f"lake at rest in a bowl, d0 = {d0 * 1e3:g} mm (grey: start-up, not judged)")
    fig.savefig(png, dpi=120)
    plt.close(fig)
    return CaseResult(
        "lake_in_a_bowl", "the larger of: the largest fluid speed over g H / c0 and the "
                          "surface's largest departure from flat over d0 / 2, after the start-up",
        value if outcome.status == "completed" else float("nan"), 1.0,
        details={"status": outcome.status, "d0": d0, "depth_m": depth, "shore_radius_m": shore,
                 "speed_bound_m_s": speed_bound, "largest_speed_m_s": speed,
                 "largest_departure_m": departure, "times": times.tolist(),
                 "speeds": speeds.tolist(), "departures": departures.tolist()},
        figure=png.name)
