"""Dam break: surge front against Martin & Moyce (1952) (METHOD §6.5).

A column a wide and 2a high in a slab periodic across. The front is the largest x of fluid
particles with at least 5 neighbours, plus d0/2 (``analysis.front``). In T = t sqrt(2 g / a)
and Z = x_front / a the simulated front is interpolated at each experimental time up to the end
of the run, while the experimental front is still short of the far wall (Z < L/a - 0.5). The
metric is the mean relative error |Z_mps - Z_exp| / Z_exp. The tolerance, 10 %, allows for the
experiment's known lag at early times (the gate is lifted in finite time, which no simulation
models) and for the coarse CI resolution; Koshizuka & Oka's MPS results are drawn for comparison.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..analysis.front import front_position  # noqa: E402
from ..solver.schedules import TimeInterval  # noqa: E402
from .common import CaseResult, example_case, figure_path, simulation_for  # noqa: E402

TOLERANCE = 0.10


def reference(name: str) -> tuple[np.ndarray, np.ndarray]:
    text = resources.files("debrismps").joinpath("data", name).read_text()
    rows = [line.split(",") for line in text.splitlines()
            if line and not line.startswith("#") and not line.startswith("T")]
    data = np.array(rows, dtype=float)
    return data[:, 0], data[:, 1]


def run(out: Path, progress: bool = True, d0: float | None = None) -> CaseResult:
    case = example_case("dam_break", {"particles": {"d0": d0}} if d0 else None)
    g = case.geometry
    a = g.column_length
    scale = np.sqrt(2 * case.gravity.magnitude / a)
    sim = simulation_for(case, progress)
    times: list[float] = []
    fronts: list[float] = []

    def record(s) -> None:
        times.append(s.time * scale)
        fronts.append(front_position(s.state, s.stepper.neighbourhood, case.particles.d0) / a)

    sim.add_callback("record", record, TimeInterval(0.002))
    outcome = sim.run()
    T, Z = np.array(times), np.array(fronts)
    t_exp, z_exp = reference("martin_moyce_1952.csv")
    judged = (t_exp <= T.max()) & (z_exp < g.length / a - 0.5)
    z_mps = np.interp(t_exp[judged], T, Z)
    relative = np.abs(z_mps - z_exp[judged]) / z_exp[judged]
    value = float(relative.mean()) if outcome.status == "completed" and judged.any() else float("nan")

    png = figure_path(out, "dam_break")
    fig, ax = plt.subplots(figsize=(5.5, 4.2), constrained_layout=True)
    ax.plot(T, Z, "-", color="tab:blue", label=f"debrismps, d0 = {case.particles.d0} m")
    ax.plot(t_exp, z_exp, "ks", ms=5, label="Martin & Moyce (1952)")
    t_ko, z_ko = reference("koshizuka_oka_1996.csv")
    ax.plot(t_ko, z_ko, "^", color="tab:orange", ms=5, mfc="none", label="Koshizuka & Oka (1996), MPS")
    ax.set_xlim(0, T.max() * 1.05)
    ax.set_ylim(0.8, g.length / a)
    ax.set_xlabel(r"$T = t\sqrt{2g/a}$")
    ax.set_ylabel(r"$Z = x_{front}/a$")
    ax.set_title(f"dam break surge front: mean error {100 * value:.1f} %")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.savefig(png, dpi=120)
    plt.close(fig)
    return CaseResult("dam_break", "mean relative error of the surge front Z(T)", value, TOLERANCE,
                      details={"T": t_exp[judged].tolist(), "Z_experiment": z_exp[judged].tolist(),
                               "Z_mps": z_mps.tolist(), "d0": case.particles.d0,
                               "status": outcome.status}, figure=png.name)
