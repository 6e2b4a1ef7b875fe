"""Koshizuka's collision model (METHOD §2 step 4).

Two particles closer than the collision distance that still approach each other exchange the
approaching part of their relative velocity as in an inelastic collision with restitution
coefficient ``e``. All particles have the same mass, so m_j/(m_i + m_j) = 1/2; wall particles
have zero velocity and are not moved.
"""

from numba import njit


@njit(inline="always", fastmath=True, cache=True)
def collision_impulse(ux, uy, uz, vx, vy, vz, dx, dy, dz, r2, restitution):
    """Velocity change of particle i (velocity u) from neighbour j (velocity v) at r_ij = d."""
    approach = (ux - vx) * dx + (uy - vy) * dy + (uz - vz) * dz
    if approach <= 0.0:
        return 0.0, 0.0, 0.0
    f = -(1.0 + restitution) * 0.5 * approach / r2
    return f * dx, f * dy, f * dz
