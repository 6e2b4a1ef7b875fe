"""The three particle passes of one explicit MPS step (METHOD §2), each a numba kernel.

Each kernel visits one particle per iteration and gathers from its neighbours; it reads one
set of arrays and writes another, so the result does not depend on the visiting order.
"""

import numpy as np
from numba import njit, prange

from ..collision import collision_impulse
from ..equation_of_state import pressure_from_number_density
from ..kinds import FLUID, INLET
from ..operators.gradient import gradient_at
from ..operators.kernel import weight
from ..operators.pair import pair_vector


@njit(parallel=True, fastmath=True, cache=True)
def predict(position, velocity, kind, acceleration, body_force, dt, position_out, velocity_out):
    """Steps 2-3: u* = u + dt (a + g), x* = x + dt u* for fluid particles; inlet particles
    move at their prescribed velocity; walls stay."""
    for i in prange(position.shape[0]):
        if kind[i] == FLUID:
            for a in range(3):
                u = velocity[i, a] + dt * (acceleration[i, a] + body_force[a])
                velocity_out[i, a] = u
                position_out[i, a] = position[i, a] + dt * u
        elif kind[i] == INLET:
            for a in range(3):
                velocity_out[i, a] = velocity[i, a]
                position_out[i, a] = position[i, a] + dt * velocity[i, a]
        else:
            for a in range(3):
                velocity_out[i, a] = velocity[i, a]
                position_out[i, a] = position[i, a]


@njit(parallel=True, fastmath=True, cache=True)
def collide_and_compress(position, velocity, kind, start, neighbours, re, n0, period,
                         collision_distance, restitution, density, sound_speed, targets,
                         velocity_out, number_density, pressure):
    """Steps 4-5 fused: collisions at x*, then number density and pressure at x*, for the
    particles ``targets`` (those with a neighbour list); ``velocity_out`` must already hold u*
    for the others.

    Collisions change velocities only, so the number density at x* can be summed in the same
    neighbour loop.
    """
    limit2 = collision_distance * collision_distance
    collisions = np.zeros(targets.shape[0], dtype=np.int64)
    for t in prange(targets.shape[0]):
        i = targets[t]
        total = 0.0
        fluid = kind[i] == FLUID
        ux = velocity[i, 0]
        uy = velocity[i, 1]
        uz = velocity[i, 2]
        cx = 0.0
        cy = 0.0
        cz = 0.0
        for k in range(start[i], start[i + 1]):
            j = neighbours[k]
            dx, dy, dz, r2 = pair_vector(position, i, j, period)
            total += weight(np.sqrt(r2), re)
            if fluid and r2 < limit2:
                ex, ey, ez = collision_impulse(ux, uy, uz, velocity[j, 0], velocity[j, 1],
                                               velocity[j, 2], dx, dy, dz, r2, restitution)
                if ex != 0.0 or ey != 0.0 or ez != 0.0:
                    collisions[t] += 1
                cx += ex
                cy += ey
                cz += ez
        velocity_out[i, 0] = ux + cx
        velocity_out[i, 1] = uy + cy
        velocity_out[i, 2] = uz + cz
        number_density[i] = total
        pressure[i] = pressure_from_number_density(total, n0, density, sound_speed)
    return collisions.sum()


@njit(parallel=True, fastmath=True, cache=True)
def correct(position, velocity, pressure, start, neighbours, re, n0, period, form,
            density, dt, targets, position_out, velocity_out):
    """Steps 6-7: u = u* - dt grad(p)/rho, x = x* + dt (u - u*) for the particles ``targets``
    (fluid); the output arrays must already hold x* and u* for every other particle."""
    for t in prange(targets.shape[0]):
        i = targets[t]
        gx, gy, gz = gradient_at(position, pressure, start, neighbours, re, n0, period, form, i)
        ax = -gx / density
        ay = -gy / density
        az = -gz / density
        velocity_out[i, 0] = velocity[i, 0] + dt * ax
        velocity_out[i, 1] = velocity[i, 1] + dt * ay
        velocity_out[i, 2] = velocity[i, 2] + dt * az
        position_out[i, 0] = position[i, 0] + dt * dt * ax
        position_out[i, 1] = position[i, 1] + dt * dt * ay
        position_out[i, 2] = position[i, 2] + dt * dt * az


@njit(parallel=True, cache=True)  # no fastmath: it must see NaN and infinity
def fluid_speed_stats(velocity, kind):
    """Largest fluid speed and the sum of |u|^2 over fluid particles (inf if any is not finite)."""
    n = velocity.shape[0]
    speed2 = np.zeros(n)
    for i in prange(n):
        if kind[i] == FLUID:
            s = velocity[i, 0] ** 2 + velocity[i, 1] ** 2 + velocity[i, 2] ** 2
            speed2[i] = s if np.isfinite(s) else np.inf
    if n == 0:
        return 0.0, 0.0
    return np.sqrt(speed2.max()), speed2.sum()
