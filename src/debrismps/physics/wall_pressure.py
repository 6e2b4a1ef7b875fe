"""The fluid's pressure at a wall: continued from the fluid neighbours of a wall particle with
the hydrostatic term (Adami, Hu & Adams 2012, for a wall at rest),

    p(x) = sum_f (p_f + rho g . (x - x_f)) w_f / sum_f w_f,

the Shepard mean of the fluid's pressures, each carried from x_f to x through still water.
A wall particle takes it at its own place as its pressure (``[numerics] wall_particle_pressure
= "fluid"``, docs/walls.md), and the loads take it at the wall's surface
(``analysis.wall_loads``).
"""

import math

from numba import njit

from ..fastmath import FAST_MATH
from ..kinds import FLUID
from ..operators.kernel import weight
from ..operators.pair import pair_vector
from .wall_surface import passes_through_box


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def _carried(position, kind, pressure, body_force, density, period, re, i, j):
    """(w_ij, w_ij times p_j carried to x_i with the hydrostatic term), w 0 unless j is fluid,
    and the pair's vector x_j - x_i."""
    dx, dy, dz, r2 = pair_vector(position, i, j, period)
    w = weight(math.sqrt(r2), re) if kind[j] == FLUID else 0.0
    head = -(body_force[0] * dx + body_force[1] * dy + body_force[2] * dz)  # g . (x_i - x_f)
    return w, w * (pressure[j] + density * head), dx, dy, dz


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def pressure_from_fluid_at(neighbourhood, pressure, body_force, density, i):
    """(p at particle i from its fluid neighbours within re, their summed weight; 0 where
    there is none)."""
    position, kind, _, start, neighbours, re, period = neighbourhood
    total = 0.0
    weights = 0.0
    for k in range(start[i], start[i + 1]):
        w, wp, _, _, _ = _carried(position, kind, pressure, body_force, density, period, re, i,
                                  neighbours[k])
        total += wp
        weights += w
    return (total / weights if weights > 0.0 else 0.0), weights


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def wall_pressure_from_fluid_at(neighbourhood, pressure, body_force, density, i):
    """Wall particle i's pressure from its fluid neighbours, floored at 0; its own number
    density's where no fluid is within re. It writes the wall's row of ``pressure`` and reads
    the fluid's: no row is both."""
    p, weights = pressure_from_fluid_at(neighbourhood, pressure, body_force, density, i)
    if weights > 0.0:
        pressure[i] = max(p, 0.0)


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def surface_pressure_at(neighbourhood, pressure, body_force, density, d0, boxes,
                        surface_pressure, i):
    """The fluid's pressure at the surface of wall particle i's wall, d0/2 out along its normal
    n from the particle of the first layer: p(x_i) + rho g . n d0/2, floored at 0; 0 where no
    fluid is within re. A fluid neighbour counts only if the segment from that surface point
    to it enters none of ``boxes`` (rows of ``geometry.shapes.shape_table``, the walls' boxes,
    each less a millionth of d0 on every side, so that a box's own face sees its fluid): the
    fluid in front of a plate does not press the bed behind it."""
    position, kind, normal, start, neighbours, re, period = neighbourhood
    sx = position[i, 0] + 0.5 * d0 * normal[i, 0]
    sy = position[i, 1] + 0.5 * d0 * normal[i, 1]
    sz = position[i, 2] + 0.5 * d0 * normal[i, 2]
    total = 0.0
    weights = 0.0
    for k in range(start[i], start[i + 1]):
        w, wp, dx, dy, dz = _carried(position, kind, pressure, body_force, density, period, re,
                                     i, neighbours[k])
        for b in range(boxes.shape[0]):
            if w > 0.0 and passes_through_box(boxes, b, sx, sy, sz, position[i, 0] + dx - sx,
                                              position[i, 1] + dy - sy,
                                              position[i, 2] + dz - sz, 1e-6 * d0):
                w = 0.0
                wp = 0.0
        total += wp
        weights += w
    head = 0.5 * d0 * (body_force[0] * normal[i, 0] + body_force[1] * normal[i, 1]
                       + body_force[2] * normal[i, 2])
    surface_pressure[i] = max(total / weights + density * head, 0.0) if weights > 0.0 else 0.0
