"""MPS Laplacian <lap phi>_i = 2 Ds/(lambda n0) sum_j (phi_j - phi_i) w_ij (METHOD §1)."""

import numpy as np
from numba import njit, prange

from .kernel import DIMENSIONS, weight
from .pair import pair_vector, weighted_pair
from .wall_rules import mirrored_velocity, slip_neighbours_from


@njit(parallel=True, fastmath=True, cache=True)
def laplacian_scalar(neighbourhood, field, n0, lam, out):
    """Laplacian of a scalar field at every particle (used for operator checks)."""
    position, _, _, start, neighbours, re, period = neighbourhood
    scale = 2.0 * DIMENSIONS / (lam * n0)
    for i in prange(position.shape[0]):
        total = 0.0
        for k in range(start[i], start[i + 1]):
            j = neighbours[k]
            _, _, _, r2 = pair_vector(position, i, j, period)
            total += (field[j] - field[i]) * weight(np.sqrt(r2), re)
        out[i] = scale * total


@njit(inline="always", fastmath=True, cache=True)
def velocity_difference_sum(neighbourhood, velocity, first, last, mirrored, i):
    """sum_j (u_j - u_i) w_ij over ``neighbours[first:last]``; with ``mirrored`` they are
    free-slip wall particles, which show i its mirrored velocity."""
    position, _, normal, _, neighbours, re, period = neighbourhood
    ax = 0.0
    ay = 0.0
    az = 0.0
    ux = velocity[i, 0]
    uy = velocity[i, 1]
    uz = velocity[i, 2]
    for k in range(first, last):
        j = neighbours[k]
        w = weighted_pair(position, i, j, period, re)[4]
        if mirrored:
            vx, vy, vz = mirrored_velocity(velocity, normal, i, j)
        else:
            vx = velocity[j, 0]
            vy = velocity[j, 1]
            vz = velocity[j, 2]
        ax += (vx - ux) * w
        ay += (vy - uy) * w
        az += (vz - uz) * w
    return ax, ay, az


@njit(inline="always", fastmath=True, cache=True)
def viscous_acceleration_at(neighbourhood, velocity, scale, i):
    """scale * sum_j (u_j - u_i) w_ij at particle i, walls entering through their velocity
    rule; with scale = nu 2 Ds/(lambda n0) it is nu <lap u>_i. The list must hold free-slip
    wall neighbours last (``wall_rules.slip_neighbours_from``)."""
    _, kind, _, start, neighbours, _, _ = neighbourhood
    first = start[i]
    last = start[i + 1]
    split = slip_neighbours_from(kind, neighbours, first, last)
    ax, ay, az = velocity_difference_sum(neighbourhood, velocity, first, split, False, i)
    bx, by, bz = velocity_difference_sum(neighbourhood, velocity, split, last, True, i)
    return scale * (ax + bx), scale * (ay + by), scale * (az + bz)
