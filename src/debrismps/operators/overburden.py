"""The weight of the fluid a particle carries where the equation of state cannot tell it: at a
free surface, and throughout a layer a few particles thick, a particle's neighbourhood is
incomplete, n < n0, and the clamped pressure reads 0 (``physics.equation_of_state``). What the
particle sees above it is the part of its column within re: its own particle and the fluid
particles standing on it, up to two layers.

"Above" is along +z: the bed normal of a flume or slope (the bed-aligned frame), the vertical
of a terrain (z up); in both the column's weight per area is rho (-g_z) times its height, the
normal stress of a layer parallel to the bed.
"""

from numba import njit

from ..fastmath import FAST_MATH
from ..kinds import FLUID
from .pair import pair_vector
from .wall_rules import noslip_neighbours_from, slip_neighbours_from


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def highest_fluid_above(neighbourhood, d0, i):
    """The height z_j - z_i of the highest fluid neighbour j standing on particle i, one whose
    offset across z is within the particle's half-width d0/2; 0 where none does. Only the
    moving neighbours are scanned: the list holds the walls after them
    (``wall_rules.noslip_neighbours_from``)."""
    position, kind, _, start, neighbours, _, period = neighbourhood
    first = start[i]
    walls = noslip_neighbours_from(kind, neighbours, first,
                                   slip_neighbours_from(kind, neighbours, first, start[i + 1]))
    reach = 0.25 * d0 * d0
    top = 0.0
    for k in range(first, walls):
        j = neighbours[k]
        dx, dy, dz, _ = pair_vector(position, i, j, period)
        on_top = kind[j] == FLUID and dz > 0.0 and dx * dx + dy * dy < reach
        top = max(top, dz if on_top else 0.0)
    return top


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def overburden_at(neighbourhood, body_force, density, d0, i):
    """rho (-g_z) (h + d0/2), Pa: the weight of the fluid standing on particle i (h, from
    ``highest_fluid_above``) and of the half of its own particle above its centre."""
    weight = density * max(-body_force[2], 0.0)
    return weight * (highest_fluid_above(neighbourhood, d0, i) + 0.5 * d0)
