"""What the collapse cases share (the granular collapse, the slump test): the run recorded
until the deposit stands still, and the side view of the deposit."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..kinds import Kind  # noqa: E402
from ..solver.schedules import TimeInterval  # noqa: E402
from .common import figure_path  # noqa: E402

RECORD_EVERY = 0.005  # s


def settled_at(t: np.ndarray, series: np.ndarray, energy: np.ndarray, change: float,
               still: float) -> int | None:
    """The first record after the kinetic energy's peak from which ``series`` (a front, a
    height) changes by less than ``change`` in the next ``still`` seconds: where a collapse
    is over; None if there is none in the run."""
    peak = int(np.argmax(energy))
    for k in range(peak + 1, len(t)):
        later = t >= t[k] + still
        if not later.any():
            return None
        if abs(series[np.argmax(later)] - series[k]) < change:
            return k
    return None


def run_collapse(sim, measure, change: float, still: float) -> tuple:
    """Run ``sim``, recording every RECORD_EVERY seconds the time, ``measure(sim)`` (a front, a
    height) and the kinetic energy per unit mass. Returns (the run's outcome, t, the measure,
    the energy, the record where the collapse is over by ``settled_at``, whether it is): the
    last record and False where it never is."""
    times: list[float] = []
    values: list[float] = []
    energies: list[float] = []

    def record(s) -> None:
        fluid = s.state.kind == Kind.FLUID
        times.append(s.time)
        values.append(measure(s))
        energies.append(0.5 * float(np.sum(s.state.velocity[fluid] ** 2)))

    sim.add_callback("record", record, TimeInterval(RECORD_EVERY))
    outcome = sim.run()
    t, series, energy = np.array(times), np.array(values), np.array(energies)
    at = settled_at(t, series, energy, change, still)
    return outcome, t, series, energy, (len(t) - 1 if at is None else at), at is not None


def deposit_figure(out: Path, name: str, across: np.ndarray, z: np.ndarray, column: tuple,
                   reference: tuple[float, str], measured: tuple[float, str], along: str,
                   xlabel: str, title: str) -> Path:
    """``across``, ``z``: the particles' horizontal coordinate and height; ``column``: the
    column's outline at t = 0 (xs, zs); ``reference``, ``measured``: (value, label) of a line
    at x = value (``along`` "x": a front) or at z = value (``along`` "z": a height)."""
    png = figure_path(out, name)
    fig, ax = plt.subplots(figsize=(6.5, 3.0), constrained_layout=True)
    ax.plot(across, z, ".", ms=1.5, color="tab:brown", label="deposit (every particle)")
    ax.plot(*column, "k--", lw=1, label="column at t = 0")
    line = ax.axvline if along == "x" else ax.axhline
    line(reference[0], color="k", lw=1.5, label=reference[1])
    line(measured[0], color="tab:blue", lw=1, ls=":", label=measured[1])
    ax.set_xlabel(xlabel)
    ax.set_ylabel("z [m]")
    ax.set_aspect("equal")
    ax.set_title(title)
    ax.legend(fontsize=7, loc="upper right")
    fig.savefig(png, dpi=120)
    plt.close(fig)
    return png
