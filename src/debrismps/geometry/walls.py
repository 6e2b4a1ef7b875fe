"""A geometry of named walls, each a solid shape (``shapes``), in the z-up frame that terrain
uses: a bed, a side wall or an end wall at any angle, a bowl.

The particles sit on the lattice (i + 1/2) d0 inside the computational box. With d the signed
distance to the nearest wall (the least of the walls' distances):
* a wall particle is a lattice point within three d0 behind the surface, -3 d0 < d <= 0: it
  belongs to the nearest wall and takes that wall's normal (a point as far behind two walls
  belongs to the one listed first);
* a fluid particle is a lattice point in the fluid's box with d > 0, so no fluid particle comes
  nearer than d0 to a wall particle;
* a wall particle of the first layer, -d0 < d <= 0, behind one wall only, stands for d0^2 of
  that wall's surface (``ParticleState.wall_area``): a slab d0 thick behind a plane holds one
  lattice point per d0^2 of it on average, whatever its angle to the lattice; a point behind
  two walls (in the corner where they meet) stands for none, as on the tank.
A plane that crosses the lattice leaves a staircase of wall particles under it; its normals
are the plane's.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence

import numpy as np

from ..domain import Domain
from ..kinds import Kind
from ..state import ParticleState
from .lattice import cell_centres
from .tank import WALL_LAYERS

WALL_KINDS = {"slip": Kind.WALL_SLIP, "noslip": Kind.WALL_NOSLIP}


def _index_range(lower: float, upper: float, d0: float) -> range:
    """The i with (i + 1/2) d0 in [lower, upper)."""
    return range(math.ceil(lower / d0 - 0.5), math.ceil(upper / d0 - 0.5))


def _slabs(shapes: Sequence, lower, upper, d0: float) -> Iterator[tuple]:
    """For each slab of lattice points one d0 thick in x: (points, signed distance to the
    nearest shape, which shape, the normal there, how many shapes the point lies behind)."""
    ranges = [_index_range(lo, hi, d0) for lo, hi in zip(lower, upper)]
    for i in ranges[0]:
        points = cell_centres((range(i, i + 1), ranges[1], ranges[2]), d0)
        found = [shape.distance(points) for shape in shapes]
        distances = np.stack([d for d, _ in found])
        nearest = np.argmin(distances, axis=0)
        columns = np.arange(len(points))
        normals = np.stack([n for _, n in found])[nearest, columns]
        behind = np.count_nonzero(distances <= 0.0, axis=0)
        yield points, distances[nearest, columns], nearest, normals, behind


def _selected(distance: np.ndarray, points: np.ndarray, d0: float, fluid_lower,
              fluid_upper) -> tuple[np.ndarray, np.ndarray]:
    wall = (distance <= 0.0) & (distance > -WALL_LAYERS * d0)
    fluid = (distance > 0.0) & np.all((points >= fluid_lower) & (points < fluid_upper), axis=1)
    return wall, fluid


def estimate_particles(shapes: Sequence, lower, upper, fluid_lower, fluid_upper,
                       d0: float, most_points: float = 2e6) -> float:
    """How many particles ``build_walls`` makes, without keeping them: counted on the lattice
    itself (exactly) or, where it has more than ``most_points`` points in the box, on a lattice
    k times coarser (the same selection, k^3 times the count)."""
    points_in_box = math.prod((hi - lo) / d0 for lo, hi in zip(lower, upper))
    if not math.isfinite(points_in_box):
        return math.inf
    k = max(1, math.ceil((points_in_box / most_points) ** (1 / 3)))
    total = 0
    for points, distance, *_ in _slabs(shapes, lower, upper, k * d0):
        wall, fluid = _selected(distance, points, d0, fluid_lower, fluid_upper)
        total += int(np.count_nonzero(wall | fluid))
    return float(total) * k**3


def build_walls(shapes: Sequence, kinds: Sequence[str], lower, upper, fluid_lower, fluid_upper,
                periodic: tuple[bool, bool, bool], d0: float) -> tuple[ParticleState, Domain]:
    """The walls ``shapes`` (their kinds "slip" or "noslip"; ``ParticleState.wall`` indexes
    them) and the fluid filling the box [fluid_lower, fluid_upper) outside them, in the
    computational box [lower, upper)."""
    wall_kind = np.array([WALL_KINDS[k] for k in kinds])
    fluid_parts, wall_parts = [], []
    for points, distance, nearest, normals, behind in _slabs(shapes, lower, upper, d0):
        wall, fluid = _selected(distance, points, d0, fluid_lower, fluid_upper)
        fluid_parts.append(points[fluid])
        first = wall & (distance > -d0) & (behind == 1)
        wall_parts.append((points[wall], normals[wall], nearest[wall],
                           np.where(first, d0 * d0, 0.0)[wall]))
    fluid = np.concatenate(fluid_parts)
    position, normal, index, area = (np.concatenate(column) for column in zip(*wall_parts))
    state = ParticleState.concatenate([
        ParticleState.from_arrays(fluid, np.full(len(fluid), Kind.FLUID)),
        ParticleState.from_arrays(position, wall_kind[index], normal=normal, wall=index,
                                  wall_area=area),
    ])
    return state, Domain(tuple(lower), tuple(upper), tuple(periodic))
