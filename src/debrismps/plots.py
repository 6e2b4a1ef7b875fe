"""Figures of a run directory (matplotlib, PNG)."""

from __future__ import annotations

import math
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
    planviews = sorted((out / "planview").glob("t_*.npz"))
    if planviews:
        written.append(plot_planview(planviews, out / "planview.png"))
    if (out / "profiles.csv").exists():
        written.append(plot_profiles([(out.name, out)], out / "profiles.png"))
    if (out / "maps" / "terrain.tif").exists():
        written.append(plot_hazard_maps(out / "maps", out / "maps.png"))
    return written


def plot_hazard_maps(directory: Path, png_path: Path, dpi: int = 130) -> Path:
    """The peak flow depth, the peak speed and the arrival time (``io.maps``' GeoTIFFs) over
    a hillshade of the terrain (matplotlib's LightSource, lit from the north-west), in the
    DEM's coordinates; cells never reached are left clear."""
    import rasterio
    from matplotlib.colors import LightSource

    def read(name):
        with rasterio.open(directory / name) as src:
            b = src.bounds
            return src.read(1, masked=True), (b.left, b.right, b.bottom, b.top), src.res

    ground, extent, (dx, dy) = read("terrain.tif")
    shade = LightSource(azdeg=315, altdeg=45).hillshade(np.ma.filled(ground, np.nan), dx=dx,
                                                        dy=dy)
    depth = read("peak_depth_m.tif")[0]
    panels = (("peak_depth_m.tif", "peak flow depth [m]", "viridis"),
              ("peak_speed_m_s.tif", "peak speed [m/s]", "magma"),
              ("arrival_time_s.tif", "arrival time [s]", "plasma"))
    from matplotlib.ticker import MaxNLocator
    aspect = (extent[3] - extent[2]) / (extent[1] - extent[0])
    fig, axes = plt.subplots(len(panels), 1, figsize=(9, len(panels) * (1.2 + 7 * aspect)),
                             squeeze=False, layout="constrained")
    for ax, (name, label, cmap) in zip(axes[:, 0], panels):
        ax.xaxis.set_major_locator(MaxNLocator(5))
        ax.yaxis.set_major_locator(MaxNLocator(3))
        values = read(name)[0]
        shown = np.ma.masked_where(np.ma.getmaskarray(values) | ~(depth > 0), values)
        ax.imshow(shade, cmap="gray", extent=extent, origin="upper")
        image = ax.imshow(shown, cmap=cmap, extent=extent, origin="upper", alpha=0.85)
        fig.colorbar(image, ax=ax, label=label, shrink=0.9)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.ticklabel_format(useOffset=False, style="plain")
    fig.savefig(png_path, dpi=dpi)
    plt.close(fig)
    return png_path


def plot_planview(paths: list[Path], png_path: Path, vmax: float | None = None,
                  title: str | None = None, x_range: tuple[float, float] | None = None,
                  dpi: int = 130) -> Path:
    """Plan views (x-y) of the fluid particles coloured by speed, one row per time, on one
    colour scale (like the paper's Figure 2). Each particle shows its speed; where particles
    overlap in plan the faster one is drawn on top."""
    return plot_planview_groups([(None, paths)], png_path, vmax=vmax, title=title,
                                x_range=x_range, dpi=dpi)


def read_profiles(run_dir: Path) -> dict[float, dict]:
    """Velocity profiles of a run, keyed by time: the station x, z, u_x, particles per layer
    and the free-surface level."""
    data = read_timeseries(Path(run_dir) / "profiles.csv")
    profiles: dict[float, dict] = {}
    for t, x, z, u, count, surface in zip(data.get("t", []), data.get("x", []),
                                          data.get("z", []), data.get("u_x", []),
                                          data.get("particles", []), data.get("surface", [])):
        entry = profiles.setdefault(round(t, 6), {"x": x, "z": [], "u": [], "particles": [],
                                                  "surface": surface})
        entry["z"].append(z)
        entry["u"].append(u)
        entry["particles"].append(int(count))
    return profiles


def nearest_time(times, time: float, tolerance: float | None = None) -> float | None:
    """The recorded time nearest ``time``; None if there is none within ``tolerance``."""
    best = min(times, key=lambda t: abs(t - time), default=None)
    if best is None or (tolerance is not None and abs(best - time) > tolerance):
        return None
    return best


def plot_profiles(runs: list[tuple[str, Path]], png_path: Path, time: float | None = None,
                  tolerance: float | None = None, title: str | None = None) -> Path:
    """Velocity profiles u_x(z) at the profile station: every run on one plot, at ``time``
    (the nearest recorded; with ``tolerance``, only if that is within it, and the runs left
    out are named in the title), or every recorded time of a single run; dashed: free surface.
    A run keeps its colour whether or not the runs before it have a profile."""
    fig, ax = plt.subplots(figsize=(5.2, 4.4), constrained_layout=True)
    colours = plt.cm.tab10.colors
    plotted = 0
    left_out = []
    for i, (label, run_dir) in enumerate(runs):
        profiles = read_profiles(run_dir) if (Path(run_dir) / "profiles.csv").exists() else {}
        times = sorted(profiles)
        if time is not None:
            shown = nearest_time(times, time, tolerance)
            times = [shown] if shown is not None else []
            if not times:
                left_out.append(label)
        for j, t in enumerate(times):
            p = profiles[t]
            colour = colours[(i if len(runs) > 1 else j) % len(colours)]
            name = label if len(runs) > 1 else f"t = {t:g} s"
            ax.plot(p["u"], p["z"], "o-", color=colour, ms=3, label=name)
            ax.axhline(p["surface"], color=colour, ls="--", lw=0.8)
            plotted += 1
    # From u = 0 and from the bed, so that a profile starting at rest reads as such.
    ax.update_datalim([(0.0, 0.0)])
    ax.autoscale_view()
    ax.set_xlabel("u_x [m/s]")
    ax.set_ylabel("z above the bed [m]")
    ax.grid(alpha=0.3)
    if plotted:
        ax.legend(fontsize=8)
    heading = [title] if title else []
    if left_out:
        heading.append("no profile at this time: " + ", ".join(left_out))
    if heading:
        ax.set_title("\n".join(heading), fontsize=9)
    fig.savefig(png_path, dpi=130)
    plt.close(fig)
    return png_path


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


def vertical_exaggeration(x_span: float, z_span: float) -> int:
    """How much to stretch z so that a view x_span long is at least a quarter as high: 1, 2 or
    5 times a power of ten, never below 1 (a flume 2 m long and 0.1 m deep: 5)."""
    wanted = 0.25 * x_span / max(z_span, 1e-300)
    if not wanted > 1.0:
        return 1
    power = 10 ** math.floor(math.log10(wanted))
    return next(k * power for k in (1, 2, 5, 10) if k * power >= wanted)


def plot_side_view(paths: list[Path], png_path: Path) -> Path:
    """x-z view of fluid particles coloured by speed, walls in grey, one panel per snapshot,
    z stretched by the ``vertical_exaggeration`` the title states."""
    frames = [read_snapshot(p) for p in paths]
    vmax = max(float(np.max(f["speed"][f["kind"] == Kind.FLUID], initial=0.0)) for f in frames)
    every = np.concatenate([f["position"] for f in frames])
    stretch = vertical_exaggeration(float(np.ptp(every[:, 0])), float(np.ptp(every[:, 2])))
    fig, axes = plt.subplots(1, len(frames), figsize=(6 * len(frames), 3.6),
                             constrained_layout=True, squeeze=False)
    for ax, frame, path in zip(axes[0], frames, paths):
        fluid = frame["kind"] == Kind.FLUID
        walls = ~fluid
        ax.scatter(frame["position"][walls, 0], frame["position"][walls, 2], s=2, c="0.75")
        sc = ax.scatter(frame["position"][fluid, 0], frame["position"][fluid, 2], s=3,
                        c=frame["speed"][fluid], cmap="viridis", vmin=0, vmax=max(vmax, 1e-9))
        ax.set_aspect(stretch)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("z [m]")
        ax.set_title(path.stem + (f", vertical exaggeration {stretch}:1" if stretch > 1
                                  else ", true scale"))
    fig.colorbar(sc, ax=axes[0].tolist(), label="speed [m/s]")
    fig.savefig(png_path, dpi=120)
    plt.close(fig)
    return png_path


def plot_planview_groups(groups: list[tuple[str | None, list[Path]]], png_path: Path,
                         vmax: float | None = None, title: str | None = None,
                         x_range: tuple[float, float] | None = None, dpi: int = 130) -> Path:
    """Plan views of several runs stacked in one figure: a group of rows (one per time) for
    each (label, plan-view files) pair, the label above its group, and one colour scale over
    every panel (0 to the largest speed shown, unless ``vmax`` is given) so that the runs
    compare at a glance. A run without plan views keeps one row that says so."""
    frames = [[np.load(p) for p in paths] for _, paths in groups]
    if vmax is None:
        vmax = max([float(f["speed"].max()) for group in frames for f in group
                    if f["speed"].size] + [1e-9])
    rows = sum(max(len(group), 1) for group in frames)
    fig, axes = plt.subplots(rows, 1, figsize=(11, 0.9 + 0.75 * rows), sharex=True,
                             squeeze=False, constrained_layout=True)
    axes = list(axes[:, 0])
    mappable = plt.cm.ScalarMappable(plt.Normalize(0, vmax), "turbo")
    row = 0
    for (label, _), group in zip(groups, frames):
        group_axes = axes[row:row + max(len(group), 1)]
        row += len(group_axes)
        if label:
            group_axes[0].set_title(label, loc="left", fontsize=10, fontweight="bold")
        if not group:
            group_axes[0].text(0.5, 0.5, "no plan view recorded", ha="center", va="center",
                               transform=group_axes[0].transAxes, fontsize=9)
            group_axes[0].set_yticks([])
        for ax, frame in zip(group_axes, group):
            order = np.argsort(frame["speed"])
            ax.scatter(frame["x"][order], frame["y"][order], c=frame["speed"][order], s=2,
                       cmap=mappable.cmap, norm=mappable.norm)
            ax.set_ylabel(f"t = {float(frame['time']):.2f} s\ny [m]", fontsize=8)
            ax.set_ylim(0, max(0.07, float(frame["y"].max(initial=0.0)) + 0.005))
    axes[-1].set_xlabel("x [m]")
    if x_range is not None:
        axes[-1].set_xlim(*x_range)
    fig.colorbar(mappable, ax=axes, label="speed [m/s]", aspect=30)
    if title:
        fig.suptitle(title)
    fig.savefig(png_path, dpi=dpi)
    plt.close(fig)
    return png_path
