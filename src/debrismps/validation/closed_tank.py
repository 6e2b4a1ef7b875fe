"""Closed tank: still water, every wall judged (docs/walls.md).

A tank closed on all four sides, water H deep at rest. After the start-up (from
``AVERAGE_FROM``), averaged over time:

* the pressure in the columns of fluid particles next to each vertical wall (the first
  column, within d0 of its surface) and in the four corner columns, per layer d0 thick, against
  rho g (H - z), every layer from the bed up to 2 re below the surface (where a particle's
  neighbourhood is cut by the surface);
* the force on the bed against the water's weight (``analysis.wall_loads``);
* the normal force on each vertical wall against 1/2 rho g H^2 B (B its width) and its centre
  of pressure against H/3 above the bed.

H is the nominal depth N d0^3 / (L W). The metric is the largest relative error of all of
them, to stay within 5 %, and the bed force's within 2 % (``BED_TOLERANCE``): the weight is
the one load whose value does not depend on how the pressure varies near a wall.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..analysis.wall_loads import WallLoads  # noqa: E402
from ..kinds import Kind  # noqa: E402
from ..solver.schedules import IterationInterval  # noqa: E402
from .common import (CaseResult, binned_mean, example_case, figure_path, run_overrides,  # noqa: E402
                     simulation_for)

TOLERANCE = 0.05
BED_TOLERANCE = 0.02
AVERAGE_FROM = 0.4  # s: the start-up sloshing has been damped
# The vertical walls: (name, axis of the normal, which side, the axis along the wall).
VERTICAL = (("wall_x_min", 0, 0, 1), ("wall_x_max", 0, 1, 1), ("wall_y_min", 1, 0, 0),
            ("wall_y_max", 1, 1, 0))


def column_sets(position: np.ndarray, size: np.ndarray, d0: float) -> dict[str, np.ndarray]:
    """Which fluid particles lie in the first column next to each vertical wall, and in the
    corner columns (next to two walls)."""
    near = {}
    for name, axis, side, _ in VERTICAL:
        distance = position[:, axis] if side == 0 else size[axis] - position[:, axis]
        near[name] = distance < d0
    sets = {name: near[name] for name, *_ in VERTICAL}
    sets["corners"] = ((near["wall_x_min"] | near["wall_x_max"])
                       & (near["wall_y_min"] | near["wall_y_max"]))
    return sets


def run(out: Path, progress: bool = True, d0: float | None = None,
        end_time: float | None = None, numerics: dict | None = None) -> CaseResult:
    """The case as the example has it, or with other ``[numerics]`` (a wall model's switches)."""
    overrides = run_overrides(d0, end_time)
    if numerics:
        overrides["numerics"] = dict(numerics)
    case = example_case("closed_tank", overrides)
    g = case.geometry
    d0 = case.particles.d0
    rho = case.fluid.density
    gravity = case.gravity.magnitude
    sim = simulation_for(case, progress)
    loads = WallLoads.attached_to(sim.stepper, case.output.wall_force_every)
    size = np.array([round(g.length / d0) * d0, round(g.width / d0) * d0])
    fluid_count = sim.state.count(Kind.FLUID)
    depth = fluid_count * d0**3 / (size[0] * size[1])
    edges = np.arange(0.0, depth + d0, d0)
    start = min(AVERAGE_FROM, 0.5 * case.time.end_time)
    sums = {}
    samples = [0]

    def accumulate(s) -> None:
        if s.time < start:
            loads.take()  # the loads of the start-up are not judged
            return
        st = s.state
        fluid = st.kind == Kind.FLUID
        position = st.position[fluid]
        for name, inside in column_sets(position, size, d0).items():
            layer = binned_mean(st.pressure[fluid][inside], position[inside, 2], edges)
            sums[name] = sums.get(name, 0.0) + np.nan_to_num(layer)
        samples[0] += 1

    sim.add_callback("accumulate", accumulate, IterationInterval(case.output.wall_force_every))
    outcome = sim.run()
    sampled, mean = loads.take()
    names = list(loads.names)

    centres = 0.5 * (edges[1:] + edges[:-1])
    exact = rho * gravity * (depth - centres)
    judged = centres < depth - 2 * case.particles.re * d0
    columns = {name: total / max(samples[0], 1) for name, total in sums.items()}
    column_error = {name: float(np.max(np.abs(p[judged] - exact[judged]) / exact[judged]))
                    for name, p in columns.items()}
    weight = fluid_count * rho * d0**3 * gravity
    bed = mean[names.index("bed")]
    bed_error = abs(-bed[2] - weight) / weight
    walls = {}
    for name, axis, side, _ in VERTICAL:
        f = mean[names.index(name)]
        breadth = size[1 - axis]
        expected = 0.5 * rho * gravity * depth**2 * breadth
        normal_force = f[axis] * (1.0 if side == 1 else -1.0)  # pushed outwards
        # M = r x F about the origin: the lever of the normal force is z, the height above the
        # bed; M_y = z F_x - x F_z and M_x = y F_z - z F_y.
        if axis == 0:
            height = (f[4] + size[0] * side * f[2]) / f[0]
        else:
            height = -(f[3] - size[1] * side * f[2]) / f[1]
        walls[name] = {"force_N": float(normal_force), "expected_N": float(expected),
                       "force_error": float(abs(normal_force - expected) / expected),
                       "centre_m": float(height), "expected_centre_m": depth / 3,
                       "centre_error": float(abs(height - depth / 3) / (depth / 3))}
    errors = [bed_error / BED_TOLERANCE * TOLERANCE, *column_error.values(),
              *(w["force_error"] for w in walls.values()),
              *(w["centre_error"] for w in walls.values())]
    value = float(max(errors)) if outcome.status == "completed" else float("nan")

    png = figure_path(out, "closed_tank")
    fig, ax = plt.subplots(figsize=(4.8, 4.5), constrained_layout=True)
    ax.plot(exact, centres, "k-", label=r"$\rho g (H - z)$")
    for name, p in columns.items():
        ax.plot(p, centres, "o-" if name == "corners" else ".-", ms=4, label=name)
    ax.axhline(depth - 2 * case.particles.re * d0, color="0.6", lw=0.8, ls=":")
    ax.set_xlabel("pressure [Pa]")
    ax.set_ylabel("z [m]")
    ax.set_title(f"closed tank, d0 = {d0} m: columns next to the walls")
    ax.legend(fontsize=7)
    fig.savefig(png, dpi=120)
    plt.close(fig)
    return CaseResult("closed_tank", "largest relative error of the wall loads and the "
                      "pressure next to the walls (the bed force's scaled by 5 %/2 %)", value,
                      TOLERANCE, details={
                          "depth_m": depth, "d0": d0, "status": outcome.status,
                          "load_samples": sampled, "pressure_samples": samples[0],
                          "weight_N": weight, "bed_force_N": float(-bed[2]),
                          "bed_error": float(bed_error), "walls": walls,
                          "column_errors": column_error,
                          "column_layer_errors": {
                              n: (np.abs(p - exact) / exact)[judged].tolist()
                              for n, p in columns.items()}},
                      figure=png.name)
