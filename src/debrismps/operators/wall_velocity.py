"""The velocity a neighbour contributes to the viscous and stress sums (METHOD §3).

Fluid, inlet and no-slip wall particles contribute their own velocity (zero on a fixed wall).
A free-slip wall particle contributes the fluid particle's velocity mirrored in the wall,
u_j := (I - 2 n n) u_i, so the tangential part passes without shear and the normal part is
reflected.
"""

from numba import njit

from ..kinds import WALL_SLIP


@njit(inline="always", fastmath=True, cache=True)
def neighbour_velocity(velocity, kind, normal, i, j):
    if kind[j] == WALL_SLIP:
        nx = normal[j, 0]
        ny = normal[j, 1]
        nz = normal[j, 2]
        un = velocity[i, 0] * nx + velocity[i, 1] * ny + velocity[i, 2] * nz
        return (velocity[i, 0] - 2.0 * un * nx,
                velocity[i, 1] - 2.0 * un * ny,
                velocity[i, 2] - 2.0 * un * nz)
    return velocity[j, 0], velocity[j, 1], velocity[j, 2]
