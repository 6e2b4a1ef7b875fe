"""Hydrostatic tank: time-averaged pressure against rho g (H - z) (METHOD §6.2).

H is the nominal depth N_fluid d0^3 / (L W): the bed must carry the weight of the fluid
whatever its small compression. The pressure of fluid particles is averaged over time (after
the start-up transient) and over horizontal layers one d0 thick, away from the side walls
and the bed (3 d0, beyond the 2.4 d0 reach of their kernels) and from the free surface (2 re:
a particle there still has neighbours whose own kernels are cut by the surface, where p = 0 by
construction). The metric is the largest error of a judged layer relative to its local
rho g (H - z), to stay within 5 %.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..kinds import Kind  # noqa: E402
from ..solver.schedules import TimeInterval  # noqa: E402
from .common import (CaseResult, binned_mean, example_case, figure_path, run_overrides,  # noqa: E402
                     simulation_for)

TOLERANCE = 0.05
AVERAGE_FROM = 0.5  # s, after the start-up transient has been damped


def run(out: Path, progress: bool = True, d0: float | None = None,
        end_time: float | None = None) -> CaseResult:
    case = example_case("hydrostatic_tank", run_overrides(d0, end_time))
    g = case.geometry
    d0 = case.particles.d0
    rho = case.fluid.density
    sim = simulation_for(case, progress)
    fluid0 = sim.state.kind == Kind.FLUID
    length = round(g.length / d0) * d0
    width = round(g.width / d0) * d0
    depth = int(fluid0.sum()) * d0**3 / (length * width)
    edges = np.arange(0.0, depth + d0, d0)
    start = min(AVERAGE_FROM, 0.5 * case.time.end_time)
    sums = np.zeros(len(edges) - 1)
    samples = [0]

    def accumulate(s) -> None:
        if s.time < start:
            return
        st = s.state
        keep = (st.kind == Kind.FLUID) & (st.position[:, 0] > 3 * d0) & (st.position[:, 0] < length - 3 * d0)
        sums[:] += np.nan_to_num(binned_mean(st.pressure[keep], st.position[keep, 2], edges))
        samples[0] += 1

    sim.add_callback("accumulate", accumulate, TimeInterval(5 * sim.stepper.next_dt()))
    outcome = sim.run()
    centres = 0.5 * (edges[1:] + edges[:-1])
    measured = sums / max(samples[0], 1)
    exact = rho * 9.81 * (depth - centres)
    judged = (centres > 3 * d0) & (centres < depth - 2 * case.particles.re * d0)
    error = np.abs(measured - exact)[judged] / exact[judged]
    value = float(error.max()) if outcome.status == "completed" else float("nan")

    png = figure_path(out, "hydrostatic")
    fig, ax = plt.subplots(figsize=(4.5, 4.5), constrained_layout=True)
    ax.plot(exact, centres, "k-", label=r"$\rho g (H - z)$")
    ax.plot(measured, centres, "o", color="tab:blue", ms=4, label="MPS, time-averaged")
    ax.plot(measured[judged], centres[judged], "o", color="tab:orange", ms=4, label="judged layers")
    ax.set_xlabel("pressure [Pa]")
    ax.set_ylabel("z [m]")
    ax.set_title(f"hydrostatic tank, d0 = {d0} m: max error {100 * value:.1f} %")
    ax.legend()
    fig.savefig(png, dpi=120)
    plt.close(fig)
    return CaseResult("hydrostatic", "max relative pressure error of a layer", value, TOLERANCE,
                      details={"depth_m": depth, "d0": d0, "samples": samples[0],
                               "layer_errors": error.tolist(), "status": outcome.status},
                      figure=png.name)
