"""A layer sliding from rest down a slope: the walls must add no numerical friction.

A water layer (25 mm, nu = 1e-6 m^2/s) on a 15 degree bed, periodic along and across the
slope, starts at rest. Exactly, every layer moves at u(t) = g sin(theta) t:
* on a free-slip bed nothing resists the flow;
* on a no-slip bed the wall's influence is the Stokes layer of the accelerating flow,
  u/(g sin(theta) t) = 1 - 4 i^2erfc(z / (2 sqrt(nu t))) (z from the no-slip plane), whose
  deficit at the second particle layer (z = 2 d0) is below 1e-6 at t <= 0.5 s for d0 >= 2.5 mm.
  The first layer is not judged: it sits inside the MPS discretisation of that thin layer.
Each bed runs at the case file's d0 and at d0/2, so that a friction growing with resolution
fails. The velocity u_x is averaged over each layer one d0 thick (particles above the nominal
surface count in the top layer). Metric: the largest |u_layer / (g sin(theta) t) - 1| over the
judged layers, the beds, both resolutions and the times 0.1, 0.125, ... 0.5 s (every 0.025 s:
sampled every 0.1 s, a start-up transient of 6-8 % at 0.125-0.25 s on the no-slip bed fell
between the samples, docs/validation.md). Tolerance 3 %: the exact deficit is nil, so this is
the numerical error allowed, about the scatter of a layer mean after the start-up pressure
waves (0.5-1 % at 0.1 s).

``sliding_layer_oblique`` is the same layer on a bed that crosses the particle lattice
(examples/sliding_layer_oblique.toml: the lattice turned, the bed a staircase of wall
particles). It judges the layers as above and the bed's load: the mean pressure on the bed
(``analysis.wall_loads``, its normal force over its area), averaged over t = 0.1-0.5 s, against
rho g h cos(theta), h the fluid's volume over the bed's area, within 5 % (the normal force
equals the weight's part normal to the bed exactly: the layer does not accelerate normal to
it; the start-up's waves normal to the bed go up and down about it). Its value is the larger
of the layers' error and the bed's scaled by 3 %/5 %.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..analysis.wall_loads import WallLoads  # noqa: E402
from ..kinds import Kind  # noqa: E402
from ..solver.schedules import TimeInterval  # noqa: E402
from .common import CaseResult, binned_mean, example_case, figure_path, simulation_for  # noqa: E402

TOLERANCE = 0.03
BED_PRESSURE_TOLERANCE = 0.05
SAMPLE_INTERVAL = 0.025  # s
JUDGED_FROM = 0.1  # s: before it the layer means' scatter is a larger share of g sin(theta) t
BEDS = ("slip", "noslip")


def layer_speeds(bed: str, d0: float | None, progress: bool, name: str = "sliding_layer",
                 numerics: dict | None = None, bed_load: bool = False):
    """Sample times, u_x per layer over g sin(theta) t at each, the run's outcome and, with
    ``bed_load``, the mean pressure on the bed over rho g h cos(theta) in each interval
    between two sample times from ``JUDGED_FROM`` on (else None)."""
    overrides = {"geometry": {"bed": bed}}
    if d0:
        overrides["particles"] = {"d0": d0}
    if numerics:
        overrides["numerics"] = dict(numerics)
    case = example_case(name, overrides)
    d0 = case.particles.d0
    layers = round(case.geometry.depth / d0)
    edges = np.arange(layers + 1) * d0
    edges[-1] = np.inf  # splash above the nominal surface counts in the top layer
    along = case.gravity.magnitude * math.sin(math.radians(case.gravity.slope_deg))
    times: list[float] = []
    ratios: list[np.ndarray] = []
    bed_pressures: list[float] = []
    sim = simulation_for(case, progress)
    loads = WallLoads.attached_to(sim.stepper, case.output.wall_force_every) if bed_load else None
    weight_normal = (sim.state.count(Kind.FLUID) * d0**3 * case.fluid.density
                     * case.gravity.magnitude * math.cos(math.radians(case.gravity.slope_deg)))

    def sample(s) -> None:
        if s.time <= 0.0:
            return
        st = s.state
        fluid = st.kind == Kind.FLUID
        u = binned_mean(st.velocity[fluid, 0], st.position[fluid, 2], edges)
        times.append(s.time)
        ratios.append(u / (along * s.time))
        if loads is not None:
            _, mean = loads.take()
            if len(times) > 1 and times[-2] >= JUDGED_FROM - 1e-9:
                bed_pressures.append(float(-mean[loads.names.index("bed"), 2]) / weight_normal)

    sim.add_callback("sample", sample, TimeInterval(SAMPLE_INTERVAL))
    outcome = sim.run()
    pressure = np.array(bed_pressures) if bed_load else None
    return case, np.array(times), np.array(ratios), outcome, pressure


def run(out: Path, progress: bool = True, d0: float | None = None,
        refined: bool = True, beds: tuple[str, ...] = BEDS, name: str = "sliding_layer",
        numerics: dict | None = None) -> CaseResult:
    """The ``beds`` (both by default) at d0 and (with ``refined``) at d0/2; ``name`` the
    example (``sliding_layer_oblique`` judges the bed's pressure as well), ``numerics`` switches
    for its [numerics]."""
    base = d0 or example_case(name).particles.d0
    bed_load = name == "sliding_layer_oblique"
    runs = {}
    worst = 0.0
    completed = True
    details: dict = {"tolerance_basis": "exact u = g sin(theta) t for every judged layer"}
    for bed in beds:
        for spacing in (base, base / 2) if refined else (base,):
            case, times, ratios, outcome, pressure = layer_speeds(bed, spacing, progress, name,
                                                                  numerics, bed_load)
            completed &= outcome.status == "completed"
            judged = ratios[times >= JUDGED_FROM - 1e-9]
            judged = judged[:, 1:] if bed == "noslip" else judged
            error = float(np.nanmax(np.abs(judged - 1.0))) if len(judged) else math.inf
            key = f"{bed}_d0_{spacing * 1e3:g}mm"
            runs[key] = (times, ratios)
            details[key] = {"max_error": error, "times": times.tolist(),
                            "final_ratio_by_layer": ratios[-1].tolist() if len(times) else [],
                            "status": outcome.status}
            if bed_load:
                bed_error = abs(float(np.mean(pressure)) - 1.0) if len(pressure) else math.inf
                details[key].update(bed_pressure_ratio=pressure.tolist(),
                                    bed_pressure_error=bed_error)
                error = max(error, bed_error * TOLERANCE / BED_PRESSURE_TOLERANCE)
            worst = max(worst, error if math.isfinite(error) else math.inf)  # NaN fails
    details["status"] = "completed" if completed else "failed"

    png = figure_path(out, name)
    fig, axes = plt.subplots(1, len(beds), figsize=(4.5 * len(beds), 3.8), sharey=True,
                             constrained_layout=True, squeeze=False)
    axes = axes[0]
    for ax, bed in zip(axes, beds):
        for key, (times, ratios) in runs.items():
            if not key.startswith(bed + "_"):
                continue
            style = "-" if key.endswith(f"_{base * 1e3:g}mm") else "--"
            layers = ratios.shape[1]
            for layer in range(layers):
                unjudged = bed == "noslip" and layer == 0
                colour = "0.6" if unjudged else plt.cm.viridis(layer / max(layers - 1, 1))
                ax.plot(times, ratios[:, layer], style, lw=1, color=colour)
        ax.axhspan(1 - TOLERANCE, 1 + TOLERANCE, color="0.92", zorder=0)
        ax.set_title(f"{bed} bed")
        ax.set_xlabel("t [s]")
    handles = [plt.Line2D([], [], color="k", ls="-", label=f"d0 = {base * 1e3:g} mm"),
               plt.Line2D([], [], color="k", ls="--", label=f"d0 = {base * 5e2:g} mm"),
               plt.Line2D([], [], color="0.6", label="first layer (not judged)")]
    axes[-1].legend(handles=handles, fontsize=8, title="layers: bed (purple) to top (yellow)",
                    title_fontsize=8)
    axes[0].set_ylabel("u_x / (g sin θ t)")
    fig.savefig(png, dpi=120)
    plt.close(fig)
    metric = (f"max |u_layer / (g sin θ t) - 1|, {' and '.join(beds)} bed, d0 and d0/2, "
              f"t = 0.1-0.5 s every {SAMPLE_INTERVAL:g} s")
    if bed_load:
        metric += (", and the bed's mean pressure against ρ g h cos θ (5 %, scaled to 3 %)")
    return CaseResult(name, metric, worst if completed else float("nan"), TOLERANCE,
                      details=details, figure=png.name)


def run_oblique(out: Path, progress: bool = True, d0: float | None = None,
                numerics: dict | None = None) -> CaseResult:
    """``sliding_layer_oblique``: both beds at d0 and d0/2, with the bed's pressure."""
    return run(out, progress, d0, name="sliding_layer_oblique", numerics=numerics)
