"""One component of the velocity gradient, (du_a/dx_b)_i = Ds/n0 sum_j (u_ja - u_ia) r_ij,b/|r_ij|^2 w_ij.

The Tsubaki law needs only the shear rate du_x/dz, so computing that component alone saves
eight ninths of the work of the full tensor (``velocity_gradient``), which it equals.
"""

from numba import njit, prange

from .kernel import DIMENSIONS
from .pair import weighted_pair
from .wall_rules import neighbour_velocity


@njit(parallel=True, fastmath=True, cache=True)
def shear_rate(position, velocity, kind, normal, start, neighbours, re, n0, period, a, b,
               targets, out):
    """out[i] = (du_a/dx_b)_i for the particles ``targets``."""
    scale = DIMENSIONS / n0
    for t in prange(targets.shape[0]):
        i = targets[t]
        total = 0.0
        ua = velocity[i, a]
        for k in range(start[i], start[i + 1]):
            j = neighbours[k]
            dx, dy, dz, r2, w = weighted_pair(position, i, j, period, re)
            if w == 0.0:
                continue
            v = neighbour_velocity(velocity, kind, normal, i, j)
            d = dx if b == 0 else (dy if b == 1 else dz)
            total += (v[a] - ua) * d * w / r2
        out[i] = scale * total
