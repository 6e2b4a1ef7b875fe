"""Figures of a run directory (matplotlib, PNG)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .io.snapshots import read_snapshot  # noqa: E402
from .io.timeseries import read_timeseries  # noqa: E402
from .kinds import Kind  # noqa: E402


def plot_run(out: Path) -> list[Path]:
    """Time-series panels and side views of the first and last snapshots."""
    out = Path(out)
    written = [plot_timeseries(out / "timeseries.csv", out / "timeseries.png")]
    snapshots = sorted((out / "snapshots").glob("particles_*.vtu"))
    if snapshots:
        written.append(plot_side_view([snapshots[0], snapshots[-1]], out / "side_view.png"))
    return written


def plot_timeseries(csv_path: Path, png_path: Path) -> Path:
    data = read_timeseries(csv_path)
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.4), constrained_layout=True)
    for ax, key, label in zip(axes, ("max_speed", "kinetic_energy", "front_x"),
                              ("max fluid speed [m/s]", "kinetic energy [J]", "front x [m]")):
        ax.plot(data.get("t", []), data.get(key, []), lw=1.5)
        ax.set_xlabel("t [s]")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    fig.savefig(png_path, dpi=120)
    plt.close(fig)
    return png_path


def plot_side_view(paths: list[Path], png_path: Path) -> Path:
    """x-z view of fluid particles coloured by speed, walls in grey, one panel per snapshot."""
    frames = [read_snapshot(p) for p in paths]
    vmax = max(float(np.max(f["speed"][f["kind"] == Kind.FLUID], initial=0.0)) for f in frames)
    fig, axes = plt.subplots(1, len(frames), figsize=(6 * len(frames), 3.6),
                             constrained_layout=True, squeeze=False)
    for ax, frame, path in zip(axes[0], frames, paths):
        fluid = frame["kind"] == Kind.FLUID
        walls = ~fluid
        ax.scatter(frame["position"][walls, 0], frame["position"][walls, 2], s=2, c="0.75")
        sc = ax.scatter(frame["position"][fluid, 0], frame["position"][fluid, 2], s=3,
                        c=frame["speed"][fluid], cmap="viridis", vmin=0, vmax=max(vmax, 1e-9))
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("z [m]")
        ax.set_title(path.stem)
    fig.colorbar(sc, ax=axes[0].tolist(), label="speed [m/s]")
    fig.savefig(png_path, dpi=120)
    plt.close(fig)
    return png_path
