"""Geometry of one particle pair, with the minimum-image rule on periodic axes.

These functions are also compiled for the GPU (``debrismps.cuda``), whose target knows
``math.sqrt`` but not ``np.sqrt`` and ``np.rint``: hence ``math.sqrt`` (the same instruction on
the CPU) and ``rint``, which is ``np.rint`` on the CPU and gets its GPU version from
``debrismps.cuda``.
"""

import math

import numpy as np
from numba import njit
from numba.core.extending import overload


def rint(x: float) -> float:
    """x rounded to the nearest integer, halves to even (``np.rint``)."""
    return np.rint(x)


@overload(rint, target="cpu", inline="always", jit_options={"fastmath": True})
def _rint_cpu(x):
    # np.rint itself: round() would compile the minimum image differently (fused
    # multiply-add) and change the last bit of periodic runs.
    return lambda x: np.rint(x)

from .kernel import weight


@njit(inline="always", fastmath=True, cache=True)
def wrap(d: float, period: float) -> float:
    """Shortest signed separation along an axis of the given period (0 = not periodic)."""
    if period > 0.0:
        return d - period * rint(d / period)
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
    return dx, dy, dz, r2, weight(math.sqrt(r2), re)
