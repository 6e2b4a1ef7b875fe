"""The shear rate of a three-dimensional flow, gamma_dot = sqrt(2 D:D) with the strain rate
D = (grad u + grad u^T) / 2 and the MPS velocity gradient
(grad u)_ab = Ds/n0 sum_j (u_ja - u_ia) r_ij,b/|r_ij|^2 w_ij; for a simple shear u_x(z) it is
|du_x/dz|. The laws written in the shear rate's invariant (``rheology.generalized_newtonian``)
take it; Tsubaki's law is written for du_x/dz alone (``shear_rate``)."""

import math

from numba import njit

from ..fastmath import FAST_MATH
from .pair import gradient_pair
from .wall_rules import (extrapolation_ratio, nearest_wall_plane, noslip_neighbours_from,
                         shown_velocity, slip_neighbours_from)


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def strain_sums(neighbourhood, velocity, first, last, mirrored, i):
    """The sums of 2 D over ``neighbours[first:last]`` before the scale Ds/n0: for each pair
    e = (u_j - u_i) r_ij/|r_ij|^2 w_ij . r_ij (row a of the gradient times r_ij,b), the
    diagonal e_a d_a and the symmetric e_a d_b + e_b d_a (xy, xz, yz); with ``mirrored`` they
    are free-slip wall particles, which show i its mirrored velocity, otherwise every
    neighbour shows its own velocity (0 for a wall particle)."""
    position, _, normal, _, neighbours, re, period = neighbourhood
    xx = 0.0
    yy = 0.0
    zz = 0.0
    xy = 0.0
    xz = 0.0
    yz = 0.0
    ux = velocity[i, 0]
    uy = velocity[i, 1]
    uz = velocity[i, 2]
    for k in range(first, last):
        j = neighbours[k]
        dx, dy, dz, _, _, f = gradient_pair(position, i, j, period, re)
        vx, vy, vz = shown_velocity(velocity, normal, i, j, mirrored)
        ex = f * (vx - ux)
        ey = f * (vy - uy)
        ez = f * (vz - uz)
        xx += ex * dx
        yy += ey * dy
        zz += ez * dz
        xy += ex * dy + ey * dx
        xz += ex * dz + ez * dx
        yz += ey * dz + ez * dy
    return xx, yy, zz, xy, xz, yz


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def wall_extrapolation_moment(neighbourhood, first, last, plane, i):
    """sum_j (d_j/d_i) r_ij/|r_ij|^2 w_ij over i's no-slip wall particles
    ``neighbours[first:last]`` (``wall_rules.extrapolation_ratio``; ``plane``: d_i and the
    normal of i's nearest wall from ``wall_rules.nearest_wall_plane``). Such a particle shows
    the fluid's velocity continued through the no-slip plane, -(d_j/d_i) u_i, instead of its
    own (0), which adds -u_i (x) this sum to the velocity gradient's sum."""
    position, _, normal, _, neighbours, re, period = neighbourhood
    height, n0, n1, n2 = plane
    sx = 0.0
    sy = 0.0
    sz = 0.0
    for k in range(first, last):
        j = neighbours[k]
        dx, dy, dz, _, _, f = gradient_pair(position, i, j, period, re)
        g = f * extrapolation_ratio(normal, j, dx, dy, dz, height, n0, n1, n2)
        sx += g * dx
        sy += g * dy
        sz += g * dz
    return sx, sy, sz


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def strain_rate_at(neighbourhood, velocity, scale, i):
    """sqrt(2 D:D) at particle i from ``scale`` times the sums (scale = Ds/n0): the plain sums,
    which vectorise, and, for a particle next to a no-slip wall, the wall's extrapolation
    (``wall_extrapolation_moment``), which scans only its no-slip wall neighbours. The list
    must hold its wall neighbours after the moving ones, the free-slip ones last
    (``wall_rules.noslip_neighbours_from``, ``slip_neighbours_from``)."""
    position, kind, normal, start, neighbours, _, period = neighbourhood
    first = start[i]
    last = start[i + 1]
    split = slip_neighbours_from(kind, neighbours, first, last)
    noslip = noslip_neighbours_from(kind, neighbours, first, split)
    a = strain_sums(neighbourhood, velocity, first, split, False, i)
    b = strain_sums(neighbourhood, velocity, split, last, True, i)
    plane = nearest_wall_plane(position, normal, neighbours, noslip, split, period, i)
    sx, sy, sz = wall_extrapolation_moment(neighbourhood, noslip, split, plane, i)
    ux = velocity[i, 0]
    uy = velocity[i, 1]
    uz = velocity[i, 2]
    xx = scale * (a[0] + b[0] - ux * sx)
    yy = scale * (a[1] + b[1] - uy * sy)
    zz = scale * (a[2] + b[2] - uz * sz)
    xy = 0.5 * scale * (a[3] + b[3] - ux * sy - uy * sx)
    xz = 0.5 * scale * (a[4] + b[4] - ux * sz - uz * sx)
    yz = 0.5 * scale * (a[5] + b[5] - uy * sz - uz * sy)
    # 2 D:D = 2 (xx^2 + yy^2 + zz^2) + 4 (xy^2 + xz^2 + yz^2)
    return math.sqrt(2.0 * (xx * xx + yy * yy + zz * zz) + 4.0 * (xy * xy + xz * xz + yz * yz))
