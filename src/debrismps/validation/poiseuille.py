"""Start-up Poiseuille flow between plates against the series solution (METHOD §6.3).

u(z, t) = g z (H - z) / (2 nu) - sum_{n odd} 4 g H^2 / (nu pi^3 n^3) sin(n pi z / H)
          exp(-n^2 pi^2 nu t / H^2).
Wall particles impose u = 0 at their centres, so the no-slip planes are the first wall-particle
layers, d0/2 behind the nominal plate surfaces (the wall placement of Koshizuka's MPS, where the
first wall layer lies on the surface): the reference gap is H = gap + d0, measured between
those layers. The velocity u_x of fluid particles is averaged over each layer one d0 thick. Metrics: the
steady profile at the end against the parabola, and the profiles at three earlier times against
the series, each as the largest layer error over u_max; both must stay within 5 %.

The force on each plate (``analysis.wall_loads``: its viscous pair terms) is judged by the
fluid's momentum balance over the last ``LOAD_WINDOW`` of the run: the two plates hold back
what the body force gives and the fluid does not keep, so the fluid drags them with
F_bed + F_lid = N m g_x - dP_x/dt, one half each by symmetry; within ``LOAD_TOLERANCE`` of it.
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
from .common import CaseResult, binned_mean, example_case, figure_path, simulation_for  # noqa: E402

TOLERANCE = 0.05
LOAD_TOLERANCE = 0.02  # the plates' loads are a balance of momentum, not an approximation
LOAD_WINDOW = 0.25  # the last quarter of the run
TRANSIENT_FRACTIONS = (0.02, 0.05, 0.15)  # times as fractions of H^2 / nu


def series_solution(z: np.ndarray, t: float, gap: float, nu: float, force: float,
                    terms: int = 200) -> np.ndarray:
    u = force * z * (gap - z) / (2 * nu)
    for n in range(1, 2 * terms, 2):
        u -= (4 * force * gap**2 / (nu * np.pi**3 * n**3) * np.sin(n * np.pi * z / gap)
              * np.exp(-(n * np.pi) ** 2 * nu * t / gap**2))
    return u


def run(out: Path, progress: bool = True, d0: float | None = None) -> CaseResult:
    case = example_case("poiseuille", {"particles": {"d0": d0}} if d0 else None)
    d0 = case.particles.d0
    nominal = round(case.geometry.gap / d0) * d0
    gap = nominal + d0  # between the no-slip planes, the first wall-particle layers
    nu = case.rheology.kinematic_viscosity
    force = case.gravity.body_force[0]
    u_max = force * gap**2 / (8 * nu)
    edges = np.linspace(0.0, nominal, round(nominal / d0) + 1)
    centres = 0.5 * (edges[1:] + edges[:-1]) + 0.5 * d0  # measured from the lower no-slip plane
    targets = [f * gap**2 / nu for f in TRANSIENT_FRACTIONS] + [case.time.end_time]
    profiles: list[tuple[float, np.ndarray]] = []

    sim = simulation_for(case, progress)
    loads = WallLoads.attached_to(sim.stepper)
    window_start = (1.0 - LOAD_WINDOW) * case.time.end_time
    momentum = []  # (t, P_x) at the window's start and end
    mass = sim.stepper.model.density * d0**3

    def watch_loads(s) -> None:
        if not momentum and s.time >= window_start:
            loads.take()
            momentum.append((s.time, mass * s.state.velocity[s.state.kind == Kind.FLUID, 0].sum()))

    def sample(s) -> None:
        if len(profiles) < len(targets) and s.time >= targets[len(profiles)] * (1 - 1e-9):
            st = s.state
            fluid = st.kind == Kind.FLUID
            profiles.append((s.time, binned_mean(st.velocity[fluid, 0], st.position[fluid, 2],
                                                    edges)))

    sim.add_callback("sample", sample, IterationInterval(1))
    sim.add_callback("loads", watch_loads, IterationInterval(1))
    outcome = sim.run()
    fluid = sim.state.kind == Kind.FLUID
    momentum.append((sim.time, mass * sim.state.velocity[fluid, 0].sum()))
    _, mean_loads = loads.take()
    (t0, p0), (t1, p1) = momentum[0], momentum[-1]
    held = int(fluid.sum()) * mass * force - (p1 - p0) / (t1 - t0)  # F_bed + F_lid
    plates = {name: float(mean_loads[w, 0]) for w, name in enumerate(loads.names)}
    load_error = max(abs(f - 0.5 * held) / abs(0.5 * held) for f in plates.values())
    if outcome.status != "completed" or len(profiles) < len(targets):
        value = transient = float("nan")
    else:
        errors = [np.nanmax(np.abs(u - series_solution(centres, t, gap, nu, force))) / u_max
                  for t, u in profiles]
        transient = float(max(errors[:-1]))
        value = float(np.nanmax(np.abs(profiles[-1][1] - force * centres * (gap - centres) / (2 * nu))) / u_max)

    png = figure_path(out, "poiseuille")
    fig, ax = plt.subplots(figsize=(5.5, 4.2), constrained_layout=True)
    fine = np.linspace(0, gap, 200)
    for (t, u), colour in zip(profiles, plt.cm.viridis(np.linspace(0, 0.9, len(profiles)))):
        ax.plot(series_solution(fine, t, gap, nu, force), fine * 1e3, color=colour, lw=1.2)
        ax.plot(u, centres * 1e3, "o", color=colour, ms=4, label=f"t = {t:.4f} s")
    ax.set_xlabel("u_x [m/s]")
    ax.set_ylabel("z from the lower no-slip plane [mm]")
    ax.set_title(f"Poiseuille start-up: steady {100 * value:.2f} %, transient {100 * transient:.2f} %")
    ax.legend(title="MPS (dots), series (lines)", fontsize=8)
    fig.savefig(png, dpi=120)
    plt.close(fig)
    return CaseResult("poiseuille", "max layer error of the steady profile / u_max (and of "
                      "the plates' loads, scaled by 5 %/2 %)",
                      max(value, transient, load_error / LOAD_TOLERANCE * TOLERANCE), TOLERANCE,
                      details={"steady_error": value, "transient_error": transient,
                               "plate_force_x_N": plates, "momentum_balance_N": 0.5 * held,
                               "plate_load_error": load_error,
                               "u_max": u_max, "d0": case.particles.d0, "status": outcome.status},
                      figure=png.name)
