"""Figures of a sweep: each metric against each parameter, a heat map for a two-parameter
grid, and with targets the misfit ranking and the best member beside the targets."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..plots import plot_profiles, plt
from .results import ranked
from .spec import Sweep

METRICS_FIGURE = "metrics_vs_parameters.png"
HEATMAP_FIGURE = "heatmap.png"
MISFIT_FIGURE = "misfit.png"
BEST_PROFILE_FIGURE = "best_profile.png"
HEATMAPS_PER_ROW = 3


def plot_sweep(out: Path, sweep: Sweep, rows: list[dict]) -> list[Path]:
    parameters = sweep.parameter_names()
    metrics = sweep.metrics.columns()
    if sweep.targets:
        metrics.append("misfit")
    written = []
    if parameters and metrics:
        written.append(plot_metrics(rows, parameters, metrics, out / METRICS_FIGURE))
    if sweep.design == "grid" and len(parameters) == 2 and metrics:
        written.append(plot_heatmap(rows, parameters, metrics, out / HEATMAP_FIGURE))
    best = ranked(rows)
    if best:
        written.append(plot_misfit(best, sweep, out / MISFIT_FIGURE))
        best_dir = Path(best[0]["run_dir"])
        if (best_dir / "profiles.csv").is_file() and sweep.metrics.profile_time is not None:
            written.append(plot_profiles([(f"best: {best[0]['id']}", best_dir)],
                                         out / BEST_PROFILE_FIGURE,
                                         time=sweep.metrics.profile_time))
    return written


def _positions(values: list) -> tuple[list[float], list[str] | None]:
    """Numbers as they are; anything else (presets, strings) at 0, 1, 2 ... with labels."""
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        return [float(v) for v in values], None
    labels = list(dict.fromkeys(str(v) for v in values))
    return [float(labels.index(str(v))) for v in values], labels


def plot_metrics(rows: list[dict], parameters: list[str], metrics: list[str],
                 png_path: Path) -> Path:
    figure, axes = plt.subplots(len(metrics), len(parameters), squeeze=False,
                                figsize=(3.2 * len(parameters), 2.4 * len(metrics)))
    for i, metric in enumerate(metrics):
        for j, parameter in enumerate(parameters):
            ax = axes[i][j]
            points = [(r[parameter], r[metric]) for r in rows
                      if r.get(metric) is not None and r.get(parameter) is not None]
            if points:
                x, labels = _positions([p for p, _ in points])
                ax.plot(x, [m for _, m in points], "o", color="tab:blue")
                if labels:
                    ax.set_xticks(range(len(labels)), labels, rotation=20, fontsize=7)
            if i == len(metrics) - 1:
                ax.set_xlabel(parameter)
            if j == 0:
                ax.set_ylabel(metric, fontsize=8)
            ax.grid(alpha=0.3)
    figure.tight_layout()
    figure.savefig(png_path, dpi=100)
    plt.close(figure)
    return png_path


def plot_heatmap(rows: list[dict], parameters: list[str], metrics: list[str],
                 png_path: Path) -> Path:
    first, second = parameters
    # A value may be a list (a hydrograph, a set of times): cells are found by its text.
    xs = list(dict.fromkeys(str(r[first]) for r in rows))
    ys = list(dict.fromkeys(str(r[second]) for r in rows))
    columns = min(HEATMAPS_PER_ROW, len(metrics))
    rows_of_panels = -(-len(metrics) // columns)
    figure, axes = plt.subplots(rows_of_panels, columns, squeeze=False,
                                figsize=(3.8 * columns, 3.2 * rows_of_panels))
    for ax in axes.flat[len(metrics):]:
        ax.set_visible(False)
    for ax, metric in zip(axes.flat, metrics):
        grid = np.full((len(ys), len(xs)), np.nan)
        for r in rows:
            if r.get(metric) is not None:
                grid[ys.index(str(r[second])), xs.index(str(r[first]))] = r[metric]
        image = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis")
        for (yi, xi), value in np.ndenumerate(grid):
            if np.isfinite(value):
                ax.text(xi, yi, f"{value:.3g}", ha="center", va="center", fontsize=7,
                        color="white")
        ax.set_xticks(range(len(xs)), xs, fontsize=7)
        ax.set_yticks(range(len(ys)), ys, fontsize=7)
        ax.set_xlabel(first)
        ax.set_ylabel(second)
        ax.set_title(metric, fontsize=9)
        figure.colorbar(image, ax=ax, shrink=0.8)
    figure.tight_layout()
    figure.savefig(png_path, dpi=100)
    plt.close(figure)
    return png_path


def plot_misfit(best_first: list[dict], sweep: Sweep, png_path: Path) -> Path:
    """The ranking (misfit per member, best first) and the best member's metrics beside the
    targets."""
    figure, (ranking, beside) = plt.subplots(1, 2, figsize=(11, 3.6))
    ids = [r["id"] for r in best_first]
    ranking.bar(range(len(ids)), [r["misfit"] for r in best_first], color="tab:blue")
    ranking.set_xticks(range(len(ids)), ids, rotation=60, fontsize=6)
    ranking.set_ylabel("misfit")
    ranking.set_title("members by misfit, best first", fontsize=9)
    best = best_first[0]
    names = [t.metric for t in sweep.targets]
    where = np.arange(len(names))
    beside.bar(where - 0.2, [t.value for t in sweep.targets], 0.4, label="target",
               color="tab:gray")
    beside.bar(where + 0.2, [best[n] for n in names], 0.4, label=f"best ({best['id']})",
               color="tab:orange")
    beside.set_xticks(where, names, rotation=20, fontsize=7)
    beside.legend(fontsize=8)
    beside.set_title("the best member and the targets", fontsize=9)
    figure.tight_layout()
    figure.savefig(png_path, dpi=100)
    plt.close(figure)
    return png_path
