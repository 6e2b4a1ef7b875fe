"""Geometry of one particle pair, with the minimum-image rule on periodic axes."""

import numpy as np
from numba import njit

from .kernel import weight


@njit(inline="always", fastmath=True, cache=True)
def wrap(d: float, period: float) -> float:
    """Shortest signed separation along an axis of the given period (0 = not periodic)."""
    if period > 0.0:
        return d - period * np.rint(d / period)
    return d


@njit(inline="always", fastmath=True, cache=True)
def pair_vector(position, i, j, period):
    """r_ij = r_j - r_i, and its squared length."""
    dx = wrap(position[j, 0] - position[i, 0], period[0])
    dy = wrap(position[j, 1] - position[i, 1], period[1])
    dz = wrap(position[j, 2] - position[i, 2], period[2])
    return dx, dy, dz, dx * dx + dy * dy + dz * dz


@njit(inline="always", fastmath=True, cache=True)
def weighted_pair(position, i, j, period, re):
    """r_ij, its squared length and the weight w(|r_ij|) (0 beyond re)."""
    dx, dy, dz, r2 = pair_vector(position, i, j, period)
    return dx, dy, dz, r2, weight(np.sqrt(r2), re)
