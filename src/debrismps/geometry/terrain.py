"""A terrain from a DEM (``io.dem``) as a wall, and the fluid of its release areas, in the
z-up frame: x east, y north, z up, metres from the DEM's local origin.

The terrain is a ``HeightField`` shape; its wall particles are the lattice points
(i + 1/2) d0 with -3 d0 < d <= 0 under it, as ``geometry.walls`` makes them under any shape,
but only those are evaluated: the lattice is walked column by column, over the heights where a
point can lie within three layers under the ground or in a release above it, so that a
large flat area costs its band of wall particles and nothing above or below it. A release area
is a polygon (x, y in the DEM's coordinates) filled with fluid from the ground up to a depth
measured vertically: the lattice points in it with d > 0 and z - h(x, y) <= depth.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np

from ..domain import Domain
from ..kinds import Kind
from ..state import ParticleState
from .shapes import HeightField
from .tank import TIE, WALL_LAYERS
from .walls import WALL_KINDS

TERRAIN_WALLS = ("terrain",)
COLUMN_POINTS = 1_000_000  # lattice points evaluated at a time


@dataclass(frozen=True)
class Release:
    """A release area in local coordinates: a polygon (shapely) and the depth of fluid over
    the ground inside it, measured vertically, m."""

    polygon: object
    depth: float

    def contains(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        import shapely
        return shapely.contains_xy(self.polygon, x, y)


def releases_of(area, dem) -> list[Release]:
    """The case's ``ReleaseArea`` in ``dem``'s local coordinates: its polygon, or each polygon
    of its file (``io.release_areas``, in the DEM's CRS)."""
    import shapely
    if area.polygon is not None:
        polygons = [shapely.Polygon(area.polygon)]
    else:
        from ..io.release_areas import read_release_polygons
        polygons = read_release_polygons(area.file, area.layer, dem.crs)
    return [Release(shapely.transform(p, dem.to_local), area.depth) for p in polygons]


def columns_without_ground(release: Release, dem, d0: float) -> tuple[int, int]:
    """(how many of the lattice's columns inside ``release`` have no ground under them, how
    many columns it holds): a release over cells of the DEM without data."""
    west, south, east, north = release.polygon.bounds
    x = (np.arange(math.floor(west / d0), math.ceil(east / d0)) + 0.5) * d0
    y = (np.arange(math.floor(south / d0), math.ceil(north / d0)) + 0.5) * d0
    cx, cy = (g.ravel() for g in np.meshgrid(x, y))
    inside = release.contains(cx, cy)
    h = terrain_shape(dem).ground(cx[inside], cy[inside])[0]
    return int(np.count_nonzero(~np.isfinite(h))), int(inside.sum())


def terrain_shape(dem) -> HeightField:
    return HeightField(dem.elevation, dem.x0, dem.y0, dem.dx, dem.dy)


def computational_box(dem, releases, d0: float, headroom: float) -> tuple[tuple, tuple]:
    """[lower, upper) in local coordinates: the DEM's extent across; from a layer below the
    lowest wall particle to ``headroom`` above the highest ground or release top."""
    ground = dem.elevation[np.isfinite(dem.elevation)]
    deepest = WALL_LAYERS * d0 * _largest_secant(dem)
    top = ground.max() + max((r.depth for r in releases), default=0.0) + headroom
    width, length = dem.extent
    bottom = (math.floor((ground.min() - deepest) / d0) - 1) * d0
    return (0.0, 0.0, bottom), (width, length, top)


def _largest_secant(dem) -> float:
    """sqrt(1 + |grad h|^2) at its largest over the grid's cells: how much deeper than
    3 d0 the band of wall particles reaches, measured vertically, on the steepest ground."""
    z = dem.elevation
    hx = np.abs(np.diff(z, axis=1)) / dem.dx if z.shape[1] > 1 else np.zeros((1, 1))
    hy = np.abs(np.diff(z, axis=0)) / dem.dy if z.shape[0] > 1 else np.zeros((1, 1))
    steepest = np.nanmax(hx, initial=0.0) ** 2 + np.nanmax(hy, initial=0.0) ** 2
    return math.sqrt(1.0 + steepest)


def _column_ranges(shape: HeightField, releases, upper, d0: float) -> Iterator[tuple]:
    """Slabs of the lattice's columns over the local box that have ground under them: (x, y,
    h, the deepest release over them (0 outside every release), and the first and last
    lattice index k, z = (k + 1/2) d0, from three layers under the ground (measured normal to
    it) to the top of the release)."""
    nx, ny = (math.ceil(upper[k] / d0 - 0.5 - TIE) for k in (0, 1))
    x = (np.arange(nx) + 0.5) * d0
    y = (np.arange(ny) + 0.5) * d0
    step = max(1, COLUMN_POINTS // max(1, ny * (WALL_LAYERS + 2)))
    for first in range(0, nx, step):
        cx, cy = (g.ravel() for g in np.meshgrid(x[first:first + step], y, indexing="ij"))
        h, hx, hy = shape.ground(cx, cy)
        grounded = np.isfinite(h)
        cx, cy, h = cx[grounded], cy[grounded], h[grounded]
        secant = np.sqrt(1.0 + hx[grounded] ** 2 + hy[grounded] ** 2)
        depth = np.zeros(len(cx))
        for release in releases:
            inside = release.contains(cx, cy)
            depth[inside] = np.maximum(depth[inside], release.depth)
        low = np.ceil((h - WALL_LAYERS * d0 * secant) / d0 - 0.5 - TIE).astype(np.int64)
        high = np.floor((h + depth) / d0 - 0.5 + TIE).astype(np.int64)
        yield cx, cy, h, depth, low, high


def _columns(shape: HeightField, releases, upper, d0: float) -> Iterator[tuple]:
    """The lattice points of the columns' ranges (``_column_ranges``), slab by slab: (points,
    d, normals, the release depth each lies under, the ground under it)."""
    for cx, cy, h, depth, low, high in _column_ranges(shape, releases, upper, d0):
        counts = np.maximum(high - low + 1, 0)
        column = np.repeat(np.arange(len(cx)), counts)
        k = low[column] + np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
        points = np.column_stack([cx[column], cy[column], (k + 0.5) * d0])
        distance, normal = shape.distance(points)
        yield points, distance, normal, depth[column], h[column]


def terrain_points(shape: HeightField, releases, upper, d0: float):
    """(fluid points, wall points, their normals, their distances), slab by slab."""
    for points, distance, normal, depth, h in _columns(shape, releases, upper, d0):
        wall = (distance <= TIE * d0) & (distance > -WALL_LAYERS * d0)
        fluid = (distance > TIE * d0) & (points[:, 2] - h <= depth + TIE * d0) & (depth > 0)
        yield points[fluid], points[wall], normal[wall], distance[wall]


def estimate_terrain_particles(dem, releases, d0: float, headroom: float) -> float:
    """How many particles ``build_terrain`` makes, from the columns' ranges without their
    points: those under the ground (z <= h) are walls, those above it in a release fluid
    (exact but for points within the ``TIE`` of the ground)."""
    _, upper = computational_box(dem, releases, d0, headroom)
    total = 0
    for _, _, h, depth, low, high in _column_ranges(terrain_shape(dem), releases, upper, d0):
        ground = np.floor(h / d0 - 0.5 + TIE).astype(np.int64)
        total += int(np.maximum(np.minimum(ground, high) - low + 1, 0).sum())
        total += int(np.maximum(high - ground, 0)[depth > 0].sum())
    return float(total)


def build_terrain(dem, releases: Sequence, wall: str, d0: float,
                  headroom: float) -> tuple[ParticleState, Domain]:
    """The terrain's wall particles (wall 0, of kind ``wall``: "slip" or "noslip") and the
    fluid of the ``releases`` (each with ``contains(x, y)`` in local coordinates and a
    ``depth``), in the computational box (``computational_box``), whose edges across are
    open (``boundaries.open_edges``)."""
    shape = terrain_shape(dem)
    lower, upper = computational_box(dem, releases, d0, headroom)
    fluid, position, normal, distance = (np.concatenate(column) for column
                                         in zip(*terrain_points(shape, releases, upper, d0)))
    area = np.where(distance > -d0, d0 * d0, 0.0)  # the first layer stands for the surface
    n = len(position)
    state = ParticleState.concatenate([
        ParticleState.from_arrays(fluid, np.full(len(fluid), Kind.FLUID)),
        ParticleState.from_arrays(position, np.full(n, WALL_KINDS[wall]), normal=normal,
                                  wall=np.zeros(n, np.int64),
                                  wall_area=area),
    ])
    return state, Domain(tuple(lower), tuple(upper), (False, False, False))
