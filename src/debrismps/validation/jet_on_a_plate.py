"""A jet turned by a plate, without gravity: the force on a structure against the momentum flux
it takes from the flow, F = rho Q v (``jet_on_a_plate``, docs/structures.md).

The flume's inflow gives the discharge Q and the speed v exactly; on a free-slip bed without
gravity the jet keeps v up to the plate, which turns it by 90 degrees up its face, so that
the x-momentum it carries, rho Q v per second, is what the plate bears once the flow about it
is steady. The force down the flume on the plate (``analysis.wall_loads``: pressure at its
surface, viscous and collision terms) is averaged from ``SETTLE`` after the jet's front
reaches the plate (the first sampled force above a tenth of rho Q v) to the end of the run;
the metric is its relative error, to stay within 10 % (the issue's bound: the jet's front
and the sheet's turning corner are resolved by four particles across the jet).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..analysis.wall_loads import WallLoads  # noqa: E402
from ..solver.schedules import IterationInterval  # noqa: E402
from .common import (CaseResult, example_case, figure_path, run_overrides,  # noqa: E402
                     simulation_for)

TOLERANCE = 0.10
SETTLE = 0.15  # s after the front reaches the plate: the sheet up its face has formed


def run(out: Path, progress: bool = True, d0: float | None = None,
        end_time: float | None = None) -> CaseResult:
    case = example_case("jet_on_a_plate", run_overrides(d0, end_time))
    sim = simulation_for(case, progress)
    every = case.output.wall_force_every
    loads = WallLoads.attached_to(sim.stepper, every)
    plate = loads.names.index("plate")
    times, forces = [], []

    def sample(s) -> None:
        samples, mean = loads.take()
        if samples:
            times.append(s.time)
            forces.append(mean[plate, 0])

    sim.add_callback("sample", sample, IterationInterval(every))
    outcome = sim.run()
    times, forces = np.array(times), np.array(forces)
    v = case.inflow.velocity
    discharge = case.inflow_hydrograph().peak
    expected = case.fluid.density * discharge * v
    reached = np.flatnonzero(forces > 0.1 * expected)
    if outcome.status != "completed" or not len(reached):
        value, steady, window = float("nan"), float("nan"), [float("nan")] * 2
    else:
        start = times[reached[0]] + SETTLE
        judged = times >= start
        steady = float(forces[judged].mean())
        value = abs(steady - expected) / expected
        window = [float(start), float(times[-1])]

    png = figure_path(out, "jet_on_a_plate")
    fig, ax = plt.subplots(figsize=(5.0, 3.2), constrained_layout=True)
    ax.plot(times, forces, lw=0.8, label="force on the plate, x")
    ax.axhline(expected, color="k", ls="--", lw=1, label=r"$\rho Q v$")
    if np.isfinite(steady):
        ax.plot(window, [steady, steady], "r-", lw=2, label="mean once steady")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("F [N]")
    ax.set_title(f"jet on a plate, d0 = {case.particles.d0} m")
    ax.legend(fontsize=7)
    fig.savefig(png, dpi=120)
    plt.close(fig)
    return CaseResult("jet_on_a_plate", "relative error of the plate's steady force against "
                      "rho Q v", value, TOLERANCE, details={
                          "force_N": steady, "expected_N": expected, "discharge_m3_s": discharge,
                          "velocity_m_s": v, "window_s": window, "status": outcome.status,
                          "message": outcome.message,
                          "samples": int(len(times))}, figure=png.name)
