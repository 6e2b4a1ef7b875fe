"""The pressure-gradient correction of one explicit MPS step (METHOD §2, steps 6-7).

u = u* - dt grad(p)/rho and x = x* + dt (u - u*) for every fluid particle, with the MPS
gradient of ``operators.gradient`` in the form the case chooses (``numerics.pressure_gradient``)
and, with ``wall_pressure = "normal"``, wall neighbours pushing along their wall's normal.
"""

from numba import njit

from ..fastmath import FAST_MATH
from ..operators.gradient import SUM, gradient_at


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def correct_at(neighbourhood, velocity, pressure, n0, form, along_wall_normals, density, dt,
               position_out, velocity_out, i):
    """Steps 6-7 for particle i: u = u* - dt grad(p)/rho, x = x* + dt (u - u*)."""
    position = neighbourhood[0]
    gx, gy, gz = gradient_at(neighbourhood, pressure, n0, form, along_wall_normals, i)
    ax = -gx / density
    ay = -gy / density
    az = -gz / density
    velocity_out[i, 0] = velocity[i, 0] + dt * ax
    velocity_out[i, 1] = velocity[i, 1] + dt * ay
    velocity_out[i, 2] = velocity[i, 2] + dt * az
    position_out[i, 0] = position[i, 0] + dt * dt * ax
    position_out[i, 1] = position[i, 1] + dt * dt * ay
    position_out[i, 2] = position[i, 2] + dt * dt * az



@njit(inline="always", fastmath=FAST_MATH, cache=True)
def pressure_load_at(part, pressure, n0, along_wall_normals, density, share, i):
    """share_i = -(Ds/(n0 rho)) sum_j (p_i + p_j) r_ij w_ij/|r_ij|^2 over the neighbours of
    particle i in ``part``, a neighbourhood whose list holds those of one wall
    (``analysis.wall_loads``): the pressure force per unit mass between i and that wall in the
    symmetric (``SUM``) form of the gradient, the one whose pair terms are equal and opposite.

    The step's reference form differs from it by a term of particle i alone, (p_i + p_hat_i)
    sum_j r_ij w_ij/|r_ij|^2 over all its neighbours, which pushes i and no neighbour back: a
    wall's share of the step's own sums is no force between the fluid and that wall (in still
    water it carries half the weight: docs/walls.md)."""
    gx, gy, gz = gradient_at(part, pressure, n0, SUM, along_wall_normals, i)
    share[i, 0] = -gx / density
    share[i, 1] = -gy / density
    share[i, 2] = -gz / density
