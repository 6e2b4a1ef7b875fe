"""Divergence of a tensor field (grad . tau)_i = Ds/n0 sum_j (tau_ij . r_ij)/|r_ij|^2 w_ij.

After Isari et al. (2012). ``tau_ij`` is ``tau_j - tau_i`` (``DIFFERENCE``, default; exact for a
linear field on a full lattice) or ``tau_i + tau_j`` (``SUM``). On a full lattice the two agree,
since sum_j r_ij w_ij/|r_ij|^2 = 0 (METHOD §1).
"""

import numpy as np
from numba import njit, prange

from .kernel import DIMENSIONS, weight
from .pair import pair_vector

DIFFERENCE = 0
SUM = 1
FORMS = {"difference": DIFFERENCE, "sum": SUM}


@njit(parallel=True, fastmath=True, cache=True)
def tensor_divergence(position, tensor, start, neighbours, re, n0, period, form, out):
    scale = DIMENSIONS / n0
    sign = -1.0 if form == DIFFERENCE else 1.0
    for i in prange(position.shape[0]):
        d0_ = 0.0
        d1_ = 0.0
        d2_ = 0.0
        for k in range(start[i], start[i + 1]):
            j = neighbours[k]
            dx, dy, dz, r2 = pair_vector(position, i, j, period)
            w = weight(np.sqrt(r2), re)
            if w == 0.0:
                continue
            f = w / r2
            t00 = tensor[j, 0, 0] + sign * tensor[i, 0, 0]
            t01 = tensor[j, 0, 1] + sign * tensor[i, 0, 1]
            t02 = tensor[j, 0, 2] + sign * tensor[i, 0, 2]
            t10 = tensor[j, 1, 0] + sign * tensor[i, 1, 0]
            t11 = tensor[j, 1, 1] + sign * tensor[i, 1, 1]
            t12 = tensor[j, 1, 2] + sign * tensor[i, 1, 2]
            t20 = tensor[j, 2, 0] + sign * tensor[i, 2, 0]
            t21 = tensor[j, 2, 1] + sign * tensor[i, 2, 1]
            t22 = tensor[j, 2, 2] + sign * tensor[i, 2, 2]
            d0_ += f * (t00 * dx + t01 * dy + t02 * dz)
            d1_ += f * (t10 * dx + t11 * dy + t12 * dz)
            d2_ += f * (t20 * dx + t21 * dy + t22 * dz)
        out[i, 0] = scale * d0_
        out[i, 1] = scale * d1_
        out[i, 2] = scale * d2_
