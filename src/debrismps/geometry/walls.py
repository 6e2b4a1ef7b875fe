"""A geometry of named walls, each a solid shape (``shapes``), in the z-up frame that terrain
uses: a bed, a side wall or an end wall at any angle, a bowl.

The particles sit on the lattice (i + 1/2) d0 inside the computational box. With d the signed
distance to the nearest wall (the least of the walls' distances):
* a wall particle is a lattice point with -3 d0 < d <= 0, d the least of the walls' signed
  distances: it belongs to the wall it lies deepest behind and takes that wall's normal (a
  point as deep behind two walls, to within 1e-9 d0, belongs to the one listed first);
* a fluid particle is a lattice point in the fluid's box (and within its vertical cylinder, if
  it has one) with d > 0, so no fluid particle comes nearer than d0 to a wall particle;
* a wall particle of the first layer, -d0 < d <= 0, stands for d0^2 of that wall's surface
  (``ParticleState.wall_area``): a slab d0 thick behind a plane holds one lattice point per
  d0^2 of it on average, whatever its angle to the lattice; a point whose foot on its wall's
  surface lies behind another wall (in a corner where they meet) stands for none, as on the
  tank, and one whose foot lies on another wall's surface for half (``_on_its_face``). But a
  plane at a rational angle to the lattice (45 degrees: normal (0, 1, 1)/sqrt(2)) holds its
  points on levels a spacing s apart, and the slab holds m of them, m s/d0 points per d0^2
  (1.41 at 45 degrees): the first layer's points of each flat wall and normal whose
  distances lie on equally spaced levels stand for d0^3 / (m s) each (``first_layer_areas``);
* a point on a wall's surface, to within ``TIE`` d0, is behind it (a plane at 45 degrees
  passes through lattice points, and the sign of their float distance is noise).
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
from ..physics.wall_surface import BOX, PLANE
from .tank import TIE, WALL_LAYERS

WALL_KINDS = {"slip": Kind.WALL_SLIP, "noslip": Kind.WALL_NOSLIP}
SLAB_POINTS = 1_000_000  # lattice points evaluated at a time


def _index_range(lower: float, upper: float, d0: float, periodic: bool) -> range:
    """The i with (i + 1/2) d0 in [lower, upper), decided to within ``TIE`` d0 so that float
    noise in the box's faces neither drops nor doubles a point; along a periodic axis exactly
    round((upper - lower) / d0) of them, so that the lattice meets itself across the seam."""
    first = math.ceil(lower / d0 - 0.5 - TIE)
    if periodic:
        return range(first, first + round((upper - lower) / d0))
    return range(first, math.ceil(upper / d0 - 0.5 - TIE))


def _slabs(shapes: Sequence, lower, upper, periodic, spacing) -> Iterator[tuple]:
    """For slabs of lattice points across x, the lattice (i + 1/2) h with h = ``spacing`` (d0,
    or coarser axes for an estimate): (points, the signed distance d to the walls (the least of
    the walls' distances: the one a point lies deepest behind, or the nearest in front), which
    wall, its normal there)."""
    h = np.broadcast_to(np.asarray(spacing, dtype=np.float64), (3,))
    ranges = [_index_range(lo, hi, hk, p) for lo, hi, hk, p in zip(lower, upper, h, periodic)]
    across = max(1, len(ranges[1]) * len(ranges[2]))
    step = max(1, SLAB_POINTS // across)
    for i in range(ranges[0].start, ranges[0].stop, step):
        axes = [(np.arange(i, min(i + step, ranges[0].stop)) + 0.5) * h[0],
                (np.asarray(ranges[1]) + 0.5) * h[1], (np.asarray(ranges[2]) + 0.5) * h[2]]
        points = np.stack([g.ravel() for g in np.meshgrid(*axes, indexing="ij")], axis=1)
        found = [shape.distance(points) for shape in shapes]
        distances = np.stack([d for d, _ in found])
        least = distances.min(axis=0)
        nearest = np.argmax(distances <= least + TIE * h.min(), axis=0)  # the first of a tie
        columns = np.arange(len(points))
        normals = np.stack([n for _, n in found])[nearest, columns]
        yield points, least, nearest, normals


def _selected(distance: np.ndarray, points: np.ndarray, d0: float, fluid_lower,
              fluid_upper, cylinder=None,
              thickness: float = WALL_LAYERS) -> tuple[np.ndarray, np.ndarray]:
    wall = (distance <= TIE * d0) & (distance > -thickness * d0)
    fluid = (distance > TIE * d0) & np.all((points >= fluid_lower) & (points < fluid_upper),
                                           axis=1)
    if cylinder is not None:
        (x, y), radius = cylinder.axis, cylinder.radius
        fluid &= (points[:, 0] - x) ** 2 + (points[:, 1] - y) ** 2 < radius * radius
    return wall, fluid


def estimate_particles(shapes: Sequence, lower, upper, periodic, fluid_lower, fluid_upper,
                       d0: float, cylinder=None, most_points: float = 2e6) -> float:
    """How many particles ``build_walls`` makes, without keeping them: counted on the lattice
    itself (exactly) where a box holds at most ``most_points`` points, else on a coarser one:
    the fluid on a lattice k times coarser across (x and y), k^2 times its points in the fluid's
    box, so that a thin layer is still counted; the walls on one k times coarser along every
    axis, the points of a shell T = k ceil(3 / k) d0 thick behind their surfaces, k^3 3 d0 / T
    times, so that a wall thinner than the coarse spacing is still counted."""
    def count(box_lower, box_upper, which: int, spacing, thickness: float) -> int:
        total = 0
        for points, distance, *_ in _slabs(shapes, box_lower, box_upper, periodic, spacing):
            selected = _selected(distance, points, d0, fluid_lower, fluid_upper, cylinder,
                                 thickness)
            total += int(np.count_nonzero(selected[which]))
        return total

    def points_in(box_lower, box_upper) -> float:
        return math.prod(max(hi - lo, 0.0) / d0 for lo, hi in zip(box_lower, box_upper))

    boxes = points_in(lower, upper)
    if not math.isfinite(boxes):
        return math.inf
    k = max(1, math.ceil((boxes / most_points) ** (1 / 3)))
    thickness = k * math.ceil(WALL_LAYERS / k)  # whole spacings: a lattice plane aliases none
    walls = count(lower, upper, 0, k * d0, thickness) * k**3 * WALL_LAYERS / thickness
    inner_lower = np.maximum(fluid_lower, lower)
    inner_upper = np.minimum(fluid_upper, upper)
    kf = max(1, math.ceil(math.sqrt(points_in(inner_lower, inner_upper) / most_points)))
    fluid = count(inner_lower, inner_upper, 1, (kf * d0, kf * d0, d0), WALL_LAYERS) * kf**2
    return float(fluid + walls)


def _on_its_face(shapes: Sequence, points: np.ndarray, depth: np.ndarray, nearest: np.ndarray,
                 normals: np.ndarray, d0: float) -> np.ndarray:
    """How much of each point's foot on its wall's surface, x - d n (d its depth, n its wall's
    normal there), lies on the fluid's side of every other wall: 1 in front of them all, 0
    behind one, 1/2 for each whose surface it lies on (to ``TIE`` d0). In a corner of walls
    at a right angle a point behind both has its foot behind the other wall; where a wall
    meets another at any other angle its face's edge runs between the lattice's points or
    through them, and the points stand for the face as a midpoint rule that halves those on
    its edge."""
    foot = points - depth[:, None] * normals
    share = np.ones(len(points))
    for k, shape in enumerate(shapes):
        d = shape.distance(foot)[0]
        other = nearest != k
        share[other & (d < -TIE * d0)] = 0.0
        share[other & (np.abs(d) <= TIE * d0)] *= 0.5
    return share


def first_layer_areas(area: np.ndarray, depth: np.ndarray, normal: np.ndarray,
                      wall: np.ndarray, d0: float, flat: np.ndarray) -> np.ndarray:
    """The first layer's ``area`` (d0^2 where a point stands for its wall's surface, else 0),
    each group of one ``flat`` wall (a plane or a box, by wall index) and one normal whose
    depths lie on m >= 2 levels equally spaced by s (to 1e-6 d0: a face at a rational angle
    to the lattice) standing for d0^3 / (m s) per point instead; a group on one level, or on
    levels unequally spaced (a face at a generic angle), and a curved wall's points (a bowl's
    column of points under one normal is no face) keep d0^2."""
    area = area.copy()
    first = np.flatnonzero((area > 0.0) & flat[wall])
    keys = np.column_stack([wall[first], np.round(normal[first], 9)])
    _, group = np.unique(keys, axis=0, return_inverse=True)
    for g in range(group.max() + 1 if first.size else 0):
        members = first[group.ravel() == g]
        levels = np.unique(np.round(depth[members] / d0, 6))
        gaps = np.diff(levels)
        if levels.size >= 2 and np.ptp(gaps) < 2e-6:
            spacing = np.ptp(depth[members]) / (levels.size - 1)  # in m, not rounded
            area[members] = d0**3 / (levels.size * spacing)
    return area


def build_walls(shapes: Sequence, kinds: Sequence[str], lower, upper, fluid_lower, fluid_upper,
                periodic: tuple[bool, bool, bool], d0: float,
                cylinder=None) -> tuple[ParticleState, Domain]:
    """The walls ``shapes`` (their kinds "slip" or "noslip"; ``ParticleState.wall`` indexes
    them) and the fluid filling the box [fluid_lower, fluid_upper) outside them, within the
    vertical ``cylinder`` (``axis``, ``radius``) if one is given, in the computational box
    [lower, upper)."""
    wall_kind = np.array([WALL_KINDS[k] for k in kinds])
    fluid_parts, wall_parts = [], []
    for points, distance, nearest, normals in _slabs(shapes, lower, upper, periodic, d0):
        wall, fluid = _selected(distance, points, d0, fluid_lower, fluid_upper, cylinder)
        fluid_parts.append(points[fluid])
        first = wall & (distance > -d0)
        area = np.where(first, d0 * d0, 0.0)
        area[first] *= _on_its_face(shapes, points[first], distance[first], nearest[first],
                                    normals[first], d0)
        wall_parts.append((points[wall], normals[wall], nearest[wall], area[wall],
                           distance[wall]))
    fluid = np.concatenate(fluid_parts)
    position, normal, index, area, depth = (np.concatenate(column)
                                            for column in zip(*wall_parts))
    flat = np.array([shape.code in (PLANE, BOX) for shape in shapes])
    area = first_layer_areas(area, depth, normal, index, d0, flat)
    state = ParticleState.concatenate([
        ParticleState.from_arrays(fluid, np.full(len(fluid), Kind.FLUID)),
        ParticleState.from_arrays(position, wall_kind[index], normal=normal, wall=index,
                                  wall_area=area),
    ])
    return state, Domain(tuple(lower), tuple(upper), tuple(periodic))
