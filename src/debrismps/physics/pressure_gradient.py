"""The pressure-gradient correction of one explicit MPS step (METHOD §2, steps 6-7).

u = u* - dt grad(p)/rho and x = x* + dt (u - u*) for every fluid particle, with the MPS
gradient of ``operators.gradient`` in the form the case chooses (``numerics.pressure_gradient``)
and wall neighbours pushing along their wall's normal (``wall_pressure = "normal"``) or along
the pair (``"pair"``): ``correct_at``; or along their normals with the gradient's moment along
the wall completed (``"renormalised"``: ``correct_renormalised_at``). The step's plan takes
one rule or the other, so that each driver holds one gradient loop. With the walls by their
surface (``[numerics] wall_model = "surface"``) the walls' part comes from their surfaces
instead: ``correct_surface_at``.
"""

from numba import njit

from ..fastmath import FAST_MATH
from ..operators.gradient import (WALL_NORMAL, gradient_at, gradient_sums, hydrostatic_estimate,
                                  renormalised, renormalised_gradient_at)
from ..operators.kernel import DIMENSIONS
from .wall_surface import nearest_surface, virtual_wall_sums


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def moved_by(position, velocity, gx, gy, gz, density, dt, position_out, velocity_out, i):
    """u = u* - dt grad(p)/rho, x = x* + dt (u - u*) for particle i, grad(p) = (gx, gy, gz)."""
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
def correct_at(neighbourhood, velocity, pressure, n0, form, wall_gradient, density, dt,
               position_out, velocity_out, i):
    """Steps 6-7 for particle i, the walls along their normals or along the pair."""
    gx, gy, gz = gradient_at(neighbourhood, pressure, n0, form, wall_gradient == WALL_NORMAL, i)
    moved_by(neighbourhood[0], velocity, gx, gy, gz, density, dt, position_out, velocity_out, i)


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def correct_renormalised_at(neighbourhood, velocity, pressure, n0, form, density, dt,
                            position_out, velocity_out, i):
    """Steps 6-7 for particle i with ``renormalised_gradient_at``."""
    gx, gy, gz = renormalised_gradient_at(neighbourhood, pressure, n0, form, i)
    moved_by(neighbourhood[0], velocity, gx, gy, gz, density, dt, position_out, velocity_out, i)


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def correct_surface_at(neighbourhood, velocity, pressure, n0, form, density, dt, d0,
                       body_force, surface_code, surface_parameters,
                       position_out, velocity_out, i):
    """Steps 6-7 for particle i with the walls by their surface (``physics.wall_surface``):
    the fluid neighbours' sum, the virtual wall points' push, the moment along the walls."""
    gx, gy, gz, shift = gradient_sums(neighbourhood, pressure, form, False, True, i)
    position = neighbourhood[0]
    s, nx, ny, nz = nearest_surface(surface_code, surface_parameters, position[i, 0],
                                    position[i, 1], position[i, 2])
    wall = 0.0  # unused beyond the walls' reach
    if s < neighbourhood[5] + 0.5 * d0:
        # the pressure at the nearest surface point, carried back to i along the normal
        wall = hydrostatic_estimate(neighbourhood, pressure, body_force, density, i, -s * nx,
                                    -s * ny, -s * nz) \
            + s * density * (body_force[0] * nx + body_force[1] * ny + body_force[2] * nz)
    _, cx, cy, cz, t00, t01, t02, t11, t12, t22 = virtual_wall_sums(
        neighbourhood[0], surface_code, surface_parameters, d0, neighbourhood[5], body_force,
        density, wall, shift, True, i)
    scale = DIMENSIONS / n0
    gx, gy, gz = renormalised(gx + cx, gy + cy, gz + cz, t00, t01, t02, t11, t12, t22, scale)
    moved_by(neighbourhood[0], velocity, scale * gx, scale * gy, scale * gz, density, dt,
             position_out, velocity_out, i)
