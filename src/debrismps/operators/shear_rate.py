"""The shear rate du_x/dz = (Ds/n0) sum_j (u_jx - u_ix) z_ij/|r_ij|^2 w_ij.

The Tsubaki law needs only this component of the velocity gradient (``velocity_gradient``,
which it equals), so computing it alone saves most of the work of the full tensor.
"""

from numba import njit, prange

from .kernel import DIMENSIONS
from .pair import weighted_pair
from .wall_rules import neighbour_velocity


@njit(inline="always", fastmath=True, cache=True)
def shear_rate_at(position, velocity, kind, normal, start, neighbours, re, period, scale, i):
    """scale * sum_j (u_jx - u_ix) z_ij/|r_ij|^2 w_ij; with scale = Ds/n0 it is (du_x/dz)_i.

    The caller passes the scale: computed here, next to the sum, fastmath may fold the
    division into it and change the last bit of the result.
    """
    total = 0.0
    ux = velocity[i, 0]
    for k in range(start[i], start[i + 1]):
        j = neighbours[k]
        _, _, dz, r2, w = weighted_pair(position, i, j, period, re)
        if r2 == 0.0:  # coincident: no direction (never in a sane run)
            continue
        vx, _, _ = neighbour_velocity(velocity, kind, normal, i, j)
        total += (vx - ux) * dz * w / r2
    return scale * total


@njit(parallel=True, fastmath=True, cache=True)
def shear_rate(position, velocity, kind, normal, start, neighbours, re, n0, period, targets, out):
    """out[i] = (du_x/dz)_i for the particles ``targets``."""
    scale = DIMENSIONS / n0
    for t in prange(targets.shape[0]):
        i = targets[t]
        out[i] = shear_rate_at(position, velocity, kind, normal, start, neighbours, re, period,
                               scale, i)
