"""MPS Laplacian <lap phi>_i = 2 Ds/(lambda n0) sum_j (phi_j - phi_i) w_ij (METHOD §1), and
its form with a variable viscosity, div(nu grad u)_i = 2 Ds/(lambda n0) sum_j nu_ij (u_j - u_i)
w_ij, which couples neighbouring particle layers directly (the compact form).

A per-particle viscosity field holds ``NOT_THE_LAWS`` where the law's pass does not write it
(wall and inlet particles): the pair then takes the fluid particle's own viscosity, a wall
particle standing for the wall, not for a material. Read from the field, this needs no
gather of the neighbour's kind in the pair loop (docs/performance.md)."""

from numba import njit

from ..fastmath import FAST_MATH
from .pair import weighted_pair
from .wall_rules import shown_velocity, slip_neighbours_from

NOT_THE_LAWS = -1.0  # a viscosity field's value at a particle outside the law's set


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def velocity_difference_sum(neighbourhood, velocity, viscosity, arithmetic, first, last,
                            mirrored, i):
    """sum_j nu_ij (u_j - u_i) w_ij over ``neighbours[first:last]``, nu_ij from the per-particle
    ``viscosity`` (``mean_pair_viscosity``), or 1 where it is None (a constant viscosity,
    which the caller's scale holds; numba compiles the None case without the viscosity's
    terms); with ``mirrored`` they are free-slip wall particles, which show i its mirrored
    velocity."""
    position, kind, normal, _, neighbours, re, period = neighbourhood
    ax = 0.0
    ay = 0.0
    az = 0.0
    ux = velocity[i, 0]
    uy = velocity[i, 1]
    uz = velocity[i, 2]
    for k in range(first, last):
        j = neighbours[k]
        w = weighted_pair(position, i, j, period, re)[4]
        if viscosity is not None:
            w *= mean_pair_viscosity(viscosity[i], viscosity[j], arithmetic)
        vx, vy, vz = shown_velocity(velocity, normal, i, j, mirrored)
        ax += (vx - ux) * w
        ay += (vy - uy) * w
        az += (vz - uz) * w
    return ax, ay, az


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def viscous_acceleration_at(neighbourhood, velocity, scale, i):
    """scale * sum_j (u_j - u_i) w_ij at particle i, walls entering through their velocity
    rule; with scale = nu 2 Ds/(lambda n0) it is nu <lap u>_i. The list must hold free-slip
    wall neighbours last (``wall_rules.slip_neighbours_from``)."""
    _, kind, _, start, neighbours, _, _ = neighbourhood
    first = start[i]
    last = start[i + 1]
    split = slip_neighbours_from(kind, neighbours, first, last)
    ax, ay, az = velocity_difference_sum(neighbourhood, velocity, None, 0, first, split, False,
                                         i)
    bx, by, bz = velocity_difference_sum(neighbourhood, velocity, None, 0, split, last, True, i)
    return scale * (ax + bx), scale * (ay + by), scale * (az + bz)


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def pair_viscosity(own, other):
    """nu_ij as the arithmetic mean of two fluid particles' viscosities, the fluid particle's
    own against a particle outside the law's set (``other`` = ``NOT_THE_LAWS``); Tsubaki's
    law, whose viscosity varies smoothly with the shear rate, takes it. A select, not a
    branch, so that a loop vectorises."""
    return 0.5 * (own + other) if other >= 0.0 else own


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def harmonic_pair_viscosity(own, other):
    """nu_ij as the harmonic mean 2 nu_i nu_j / (nu_i + nu_j) of two fluid particles, the fluid
    particle's own against a particle outside the law's set. Across a jump of viscosity (a
    yield surface, where the regularised viscosity falls by a factor of tens within a particle
    spacing) it carries the stress that a series of the two materials would: the arithmetic
    mean lets the stiff side drag the soft one and thickens the plug (docs/rheology.md)."""
    return 2.0 * own * other / max(own + other, 1e-300) if other >= 0.0 else own


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def variable_viscous_acceleration_at(neighbourhood, velocity, viscosity, arithmetic, scale, i):
    """scale * sum_j nu_ij (u_j - u_i) w_ij at particle i; with scale = 2 Ds/(lambda n0) it is
    div(nu grad u)_i for the kinematic viscosities ``viscosity``, nu_ij their arithmetic mean
    where ``arithmetic`` is 1, their harmonic mean where it is 0 (``mean_pair_viscosity``).
    The list must hold free-slip wall neighbours last (``wall_rules.slip_neighbours_from``)."""
    _, kind, _, start, neighbours, _, _ = neighbourhood
    first = start[i]
    last = start[i + 1]
    split = slip_neighbours_from(kind, neighbours, first, last)
    ax, ay, az = velocity_difference_sum(neighbourhood, velocity, viscosity, arithmetic, first,
                                         split, False, i)
    bx, by, bz = velocity_difference_sum(neighbourhood, velocity, viscosity, arithmetic, split,
                                         last, True, i)
    return scale * (ax + bx), scale * (ay + by), scale * (az + bz)


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def mean_pair_viscosity(own, other, arithmetic):
    """nu_ij by the law's choice of mean: arithmetic (``pair_viscosity``) where ``arithmetic``
    is 1, harmonic (``harmonic_pair_viscosity``) where it is 0; a select."""
    return pair_viscosity(own, other) if arithmetic else harmonic_pair_viscosity(own, other)
