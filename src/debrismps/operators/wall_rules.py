"""What a wall neighbour contributes to the viscous and stress sums (METHOD §3).

Fluid, inlet and no-slip wall particles contribute their own velocity (zero on a fixed wall)
and their own stress. A free-slip wall particle contributes the fluid particle's own velocity
and stress mirrored in the wall, u_j := R u_i and tau_j := R tau_i R with R = I - 2 n n, so the
tangential part passes without shear and the normal part is reflected.
"""

import math

from numba import njit

from ..fastmath import FAST_MATH
from ..kinds import WALL_NOSLIP, WALL_SLIP
from .pair import pair_vector


@njit(inline="always", cache=True)
def slip_neighbours_from(kind, neighbours, first, last):
    """Where the free-slip wall neighbours begin in ``neighbours[first:last]``: a list built
    with the kinds holds them last (``neighbours.NeighbourList.build``), so the kernels take
    ``[first, split)`` without the mirror and ``[split, last)`` with it."""
    k = last
    while k > first and kind[neighbours[k - 1]] == WALL_SLIP:
        k -= 1
    return k


@njit(inline="always", cache=True)
def noslip_neighbours_from(kind, neighbours, first, split):
    """Where the no-slip wall neighbours begin in ``neighbours[first:split]``, the list before
    its free-slip walls (``slip_neighbours_from``): a list built with the kinds holds them
    after the moving neighbours, so ``[noslip, split)`` are i's no-slip wall particles."""
    k = split
    while k > first and kind[neighbours[k - 1]] == WALL_NOSLIP:
        k -= 1
    return k


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def mirrored_velocity(velocity, normal, i, j):
    """R u_i = u_i - 2 (u_i . n) n, the velocity free-slip wall particle j shows particle i."""
    nx = normal[j, 0]
    ny = normal[j, 1]
    nz = normal[j, 2]
    un = velocity[i, 0] * nx + velocity[i, 1] * ny + velocity[i, 2] * nz
    return (velocity[i, 0] - 2.0 * un * nx, velocity[i, 1] - 2.0 * un * ny,
            velocity[i, 2] - 2.0 * un * nz)


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def shown_velocity(velocity, normal, i, j, mirrored):
    """The velocity neighbour j shows particle i in a loop over neighbours of one side of
    ``slip_neighbours_from``: its own, or with ``mirrored`` (a free-slip wall) i's mirrored."""
    if mirrored:
        return mirrored_velocity(velocity, normal, i, j)
    return velocity[j, 0], velocity[j, 1], velocity[j, 2]


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def neighbour_velocity(velocity, kind, normal, i, j):
    """The velocity neighbour j shows particle i, whatever its kind (the hot kernels take the
    free-slip walls in a loop of their own instead)."""
    if kind[j] == WALL_SLIP:
        return mirrored_velocity(velocity, normal, i, j)
    return velocity[j, 0], velocity[j, 1], velocity[j, 2]


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def neighbour_stress(tensor, kind, normal, i, j, a, b):
    """Component (a, b) of the stress neighbour j contributes to particle i's sums."""
    if kind[j] != WALL_SLIP:
        return tensor[j, a, b]
    # (R tau R)_ab = tau_ab - 2 n_a (n . tau)_b - 2 (tau . n)_a n_b + 4 n_a n_b (n . tau . n)
    n0 = normal[j, 0]
    n1 = normal[j, 1]
    n2 = normal[j, 2]
    na = normal[j, a]
    nb = normal[j, b]
    n_tau_b = n0 * tensor[i, 0, b] + n1 * tensor[i, 1, b] + n2 * tensor[i, 2, b]
    tau_n_a = tensor[i, a, 0] * n0 + tensor[i, a, 1] * n1 + tensor[i, a, 2] * n2
    n_tau_n = 0.0
    for c in range(3):
        n_tau_n += normal[j, c] * (tensor[i, c, 0] * n0 + tensor[i, c, 1] * n1 + tensor[i, c, 2] * n2)
    return tensor[i, a, b] - 2.0 * na * n_tau_b - 2.0 * tau_n_a * nb + 4.0 * na * nb * n_tau_n


EXTRAPOLATION_LIMIT = 2.0  # ``extrapolation_ratio``


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def nearer_plane(position, normal, period, i, k, height, n0, n1, n2):
    """(height, n) with wall particle k taken in: particle i's height above k's centre along
    k's normal, (x_i - x_k) . n_k, and n_k, where that is below ``height``."""
    dx, dy, dz, _ = pair_vector(position, i, k, period)
    s = -(dx * normal[k, 0] + dy * normal[k, 1] + dz * normal[k, 2])
    if s < height:
        return s, normal[k, 0], normal[k, 1], normal[k, 2]
    return height, n0, n1, n2


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def nearest_wall_plane(position, normal, neighbours, first, last, period, i):
    """(d_i, n): particle i's height above the surface layer (the no-slip plane) of its nearest
    no-slip wall, the least (x_i - x_k) . n_k over its no-slip neighbours k =
    ``neighbours[first:last]`` (``noslip_neighbours_from``), and that wall's normal; (1, 0)
    where it has none, which no wall particle is aligned with."""
    height = math.inf
    n0 = 0.0
    n1 = 0.0
    n2 = 0.0
    for m in range(first, last):
        height, n0, n1, n2 = nearer_plane(position, normal, period, i, neighbours[m], height,
                                          n0, n1, n2)
    if not 0.0 < height < math.inf:
        return 1.0, 0.0, 0.0, 0.0
    return height, n0, n1, n2


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def extrapolation_ratio(normal, j, dx, dy, dz, height, n0, n1, n2):
    """d_j / d_i for a velocity gradient: a no-slip wall particle j of i's nearest wall
    (``nearest_wall_plane``: height d_i, normal n) at r_ij = d shows i the fluid's velocity
    continued linearly through the no-slip plane, -(d_j / d_i) u_i, with d_j its depth below
    the plane (Morris, Fox & Zhu 1997); j is one of i's no-slip wall neighbours, and one of
    another wall (its normal not aligned with n) has ratio 0 and shows its own velocity. With
    the wall particles' own velocity (0) the layers under the surface layer would say that
    the fluid stops there, and the first fluid layers' shear rate would be too small. At most ``EXTRAPOLATION_LIMIT``, its largest on the lattice (the third wall layer
    seen from the first fluid layer), so that a particle pushed close to the wall does not see
    a wall moving arbitrarily fast. The second wall of a corner shows its own velocity."""
    aligned = normal[j, 0] * n0 + normal[j, 1] * n1 + normal[j, 2] * n2 > 0.99
    depth = -(dx * n0 + dy * n1 + dz * n2) - height
    return min(max(depth, 0.0) / height, EXTRAPOLATION_LIMIT) if aligned else 0.0
