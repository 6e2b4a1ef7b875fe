"""Velocity gradient tensor (grad u)_{i,ab} = Ds/n0 sum_j (u_ja - u_ia) r_ij,b/|r_ij|^2 w_ij.

Row a is the velocity component, column b the derivative direction, so the Tsubaki law's shear
rate du_x/dz is ``out[i, 0, 2]``. Walls enter through their velocity rule (METHOD §3).
"""

from numba import njit, prange

from .kernel import DIMENSIONS
from .pair import gradient_pair
from .wall_rules import neighbour_velocity


@njit(parallel=True, fastmath=True, cache=True)
def velocity_gradient(neighbourhood, velocity, n0, out):
    position, kind, normal, start, neighbours, re, period = neighbourhood
    scale = DIMENSIONS / n0
    for i in prange(position.shape[0]):
        for a in range(3):
            for b in range(3):
                out[i, a, b] = 0.0
        for k in range(start[i], start[i + 1]):
            j = neighbours[k]
            dx, dy, dz, _, _, f = gradient_pair(position, i, j, period, re)
            vx, vy, vz = neighbour_velocity(velocity, kind, normal, i, j)
            f *= scale
            du0 = vx - velocity[i, 0]
            du1 = vy - velocity[i, 1]
            du2 = vz - velocity[i, 2]
            out[i, 0, 0] += f * du0 * dx
            out[i, 0, 1] += f * du0 * dy
            out[i, 0, 2] += f * du0 * dz
            out[i, 1, 0] += f * du1 * dx
            out[i, 1, 1] += f * du1 * dy
            out[i, 1, 2] += f * du1 * dz
            out[i, 2, 0] += f * du2 * dx
            out[i, 2, 1] += f * du2 * dy
            out[i, 2, 2] += f * du2 * dz
