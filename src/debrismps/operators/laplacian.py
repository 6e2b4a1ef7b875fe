"""MPS Laplacian <lap phi>_i = 2 Ds/(lambda n0) sum_j (phi_j - phi_i) w_ij (METHOD §1)."""

import numpy as np
from numba import njit, prange

from .kernel import DIMENSIONS, weight
from .pair import pair_vector, weighted_pair
from .wall_rules import neighbour_velocity


@njit(parallel=True, fastmath=True, cache=True)
def laplacian_scalar(position, field, start, neighbours, re, n0, lam, period, out):
    """Laplacian of a scalar field at every particle (used for operator checks)."""
    scale = 2.0 * DIMENSIONS / (lam * n0)
    for i in prange(position.shape[0]):
        total = 0.0
        for k in range(start[i], start[i + 1]):
            j = neighbours[k]
            _, _, _, r2 = pair_vector(position, i, j, period)
            total += (field[j] - field[i]) * weight(np.sqrt(r2), re)
        out[i] = scale * total


@njit(inline="always", fastmath=True, cache=True)
def viscous_acceleration_at(position, velocity, kind, normal, start, neighbours, re, period,
                            scale, i):
    """scale * sum_j (u_j - u_i) w_ij at particle i, walls entering through their velocity
    rule; with scale = nu 2 Ds/(lambda n0) it is nu <lap u>_i."""
    ax = 0.0
    ay = 0.0
    az = 0.0
    ux = velocity[i, 0]
    uy = velocity[i, 1]
    uz = velocity[i, 2]
    for k in range(start[i], start[i + 1]):
        j = neighbours[k]
        w = weighted_pair(position, i, j, period, re)[4]
        vx, vy, vz = neighbour_velocity(velocity, kind, normal, i, j)
        ax += (vx - ux) * w
        ay += (vy - uy) * w
        az += (vz - uz) * w
    return scale * ax, scale * ay, scale * az


@njit(parallel=True, fastmath=True, cache=True)
def add_viscous_acceleration(position, velocity, kind, normal, start, neighbours,
                             re, n0, lam, period, viscosity, targets, out):
    """out_i += nu <lap u>_i for the particles ``targets`` (fluid), walls entering through
    their velocity rule."""
    scale = viscosity * 2.0 * DIMENSIONS / (lam * n0)
    for t in prange(targets.shape[0]):
        i = targets[t]
        ax, ay, az = viscous_acceleration_at(position, velocity, kind, normal, start,
                                             neighbours, re, period, scale, i)
        out[i, 0] += ax
        out[i, 1] += ay
        out[i, 2] += az
