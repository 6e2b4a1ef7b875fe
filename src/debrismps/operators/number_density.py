"""Particle number density n_i = sum_j w(|r_ij|) (METHOD §1)."""

import numpy as np
from numba import njit, prange

from .kernel import weight
from .pair import pair_vector


@njit(parallel=True, fastmath=True, cache=True)
def number_density(neighbourhood, out):
    position, _, _, start, neighbours, re, period = neighbourhood
    for i in prange(position.shape[0]):
        total = 0.0
        for k in range(start[i], start[i + 1]):
            _, _, _, r2 = pair_vector(position, i, neighbours[k], period)
            total += weight(np.sqrt(r2), re)
        out[i] = total
