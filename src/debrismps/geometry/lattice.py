"""Cubic lattices of particles: the building block of every geometry."""

from __future__ import annotations

import numpy as np


def lattice_counts(size: tuple[float, float, float], d0: float) -> tuple[int, int, int]:
    """Particles per axis for a box of ``size``; the box is snapped to whole particles."""
    return tuple(max(1, int(round(s / d0))) for s in size)


def cell_centres(index_ranges: tuple[range, range, range], d0: float) -> np.ndarray:
    """Positions (i + 1/2) d0 for every index triple in the ranges."""
    axes = [(np.asarray(r, dtype=np.float64) + 0.5) * d0 for r in index_ranges]
    grid = np.meshgrid(*axes, indexing="ij")
    return np.stack([g.ravel() for g in grid], axis=1)
