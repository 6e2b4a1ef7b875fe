"""Solid shapes by their signed distance: what a wall of any shape has to supply.

A shape is a solid; ``distance(points)`` gives, for each point, the signed distance d to the
solid's surface (d > 0 outside the solid, on the fluid's side; d < 0 inside it) and the unit
normal of the surface there, pointing out of the solid into the fluid. ``geometry.walls``
builds the wall particles from nothing else, so a terrain's height field or a structure's mesh
becomes a wall by giving the same two things.

A half-space's and a box's distances are exact. A paraboloid's is its vertical gap times the
cosine of the surface's slope, exact to first order in the distance over the radius of
curvature.

The formula of each shape is one compiled function (``physics.wall_surface.surface_distance``),
which the builders call over arrays of points (``surface_distances``, beside it, so that numba's
cache of the loop is renewed with the formula) and the step's walls by their surface call at
each particle: a shape is a code (``PLANE``, ``PARABOLOID``, ``BOX``, ``HEIGHT_FIELD``,
``GRID``) and a row of eight parameters, and a grid's samples (``samples``) in rows after the
walls' (``shape_table``). A terrain's ``HeightField`` is its DEM's grid of heights. A
structure's ``Mesh`` gives the builders trimesh's exact distance and the step a grid of it
(``GRID``), sampled once. A ``Union`` of shapes (a slit dam's piers, a row of baffles) is one
wall: the walls by their surface take each of its parts.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..physics.wall_surface import (BOX, FIRST_ROW, GRID, HEIGHT_FIELD, NO_GROUND, PARABOLOID,
                                    PARAMETERS, PLANE, heights, surface_distances)


def _unit(vector) -> np.ndarray:
    v = np.asarray(vector, dtype=np.float64)
    v = v / np.abs(v).max()  # first: neither a tiny nor a huge vector's norm under- or overflows
    return v / np.linalg.norm(v)


class Shape:
    """A solid given by a code of ``surface_distance``, its parameters and, for a grid, its
    samples."""

    code: int

    def parameters(self) -> np.ndarray:
        raise NotImplementedError

    def samples(self) -> np.ndarray:
        """A grid's values, in the order its code reads them; none for a formula."""
        return np.zeros(0)

    def distance(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        points = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3)
        return surface_distances(*shape_table([self]), points)


@dataclass(frozen=True)
class HalfSpace(Shape):
    """The solid behind a plane: the points x with (x - point) . normal < 0; ``normal`` points
    into the fluid. A bed, a side wall or an end wall at any angle."""

    point: tuple[float, float, float]
    normal: tuple[float, float, float]
    code = PLANE

    def parameters(self) -> np.ndarray:
        row = np.zeros(PARAMETERS)
        row[:3] = self.point
        row[3:6] = _unit(self.normal)
        return row


@dataclass(frozen=True)
class Paraboloid(Shape):
    """The solid below the surface z = z_v + ((x - x_v)^2 + (y - y_v)^2) / (2 R) of a bowl,
    ``vertex`` (x_v, y_v, z_v) its lowest point and ``radius`` R its radius of curvature
    there."""

    vertex: tuple[float, float, float]
    radius: float
    code = PARABOLOID

    def parameters(self) -> np.ndarray:
        row = np.zeros(PARAMETERS)
        row[:3] = self.vertex
        row[3] = self.radius
        return row


@dataclass(frozen=True)
class Box(Shape):
    """A solid box: ``centre``, ``size`` (its lengths along its own axes) and ``yaw`` (degrees
    about the vertical from x to y): a block, a plate, a weir, a check dam's wing. A point
    inside it belongs to its nearest face; on a mid-plane, as in the middle of a plate one
    lattice layer thick, to the lower of the two faces (its normal down the box's axis)."""

    centre: tuple[float, float, float]
    size: tuple[float, float, float]
    yaw: float = 0.0
    code = BOX

    def parameters(self) -> np.ndarray:
        row = np.zeros(PARAMETERS)
        row[:3] = self.centre
        row[3:6] = 0.5 * np.asarray(self.size, dtype=np.float64)
        angle = np.radians(self.yaw)
        row[6:8] = np.cos(angle), np.sin(angle)
        return row

    def volume(self) -> float:
        return float(np.prod(self.size))

    def bounds(self) -> np.ndarray:
        """[lower, upper] corners of the axis-aligned box around it."""
        row = self.parameters()
        cos, sin = abs(row[6]), abs(row[7])
        half = np.array([cos * row[3] + sin * row[4], sin * row[3] + cos * row[4], row[5]])
        return np.stack([row[:3] - half, row[:3] + half])

    def faces(self) -> list[tuple[np.ndarray, np.ndarray, float]]:
        """(centre, outward unit normal, the box's thickness along it) of each of its six
        faces, from the axes its parameters hold."""
        row = self.parameters()
        cos, sin = row[6:8]
        axes = np.array([[cos, sin, 0.0], [-sin, cos, 0.0], [0.0, 0.0, 1.0]])
        return [(row[:3] + sign * half * axis, sign * axis, 2.0 * half)
                for axis, half in zip(axes, row[3:6]) for sign in (-1.0, 1.0)]


def shape_table(shapes) -> tuple[np.ndarray, np.ndarray]:
    """(codes, parameters) of ``shapes``, the arrays ``surface_distance`` reads: a row per
    shape, then the grids' samples, PARAMETERS to a row, each grid's first row in its own."""
    codes = np.array([s.code for s in shapes], dtype=np.int64)
    rows = np.array([s.parameters() for s in shapes]).reshape(len(shapes), PARAMETERS)
    blocks = []
    for k, shape in enumerate(shapes):
        values = shape.samples()
        if values.size:
            rows[k, FIRST_ROW[shape.code]] = len(shapes) + sum(len(b) for b in blocks)
            block = np.zeros(-(-values.size // PARAMETERS) * PARAMETERS)
            block[:values.size] = values
            blocks.append(block.reshape(-1, PARAMETERS))
    return codes, np.ascontiguousarray(np.concatenate([rows, *blocks]))


UNION = -2  # of shapes: the walls by their surface take its parts


@dataclass(frozen=True, eq=False)
class HeightField(Shape):
    """The solid below a terrain z = h(x, y), h bilinear between the cell centres of a grid
    (``io.dem.Dem``: ``elevation[j, i]`` at x0 + i dx, y0 + j dy; constant past the outer
    centres). d = (z - h) / sqrt(1 + |grad h|^2) and n = (-h_x, -h_y, 1) / sqrt(1 + |grad
    h|^2), grad h the bilinear patch's at the point (``physics.wall_surface.height_at``):
    exact for a plane, and, as the bowl's, to first order in the distance over the radius of
    curvature elsewhere. Where a corner of the point's cell has no data (NaN) there is no
    ground: d = +inf here (the compiled formula's ``NO_GROUND``)."""

    elevation: np.ndarray
    x0: float
    y0: float
    dx: float
    dy: float
    code = HEIGHT_FIELD

    def parameters(self) -> np.ndarray:
        ny, nx = self.elevation.shape
        return np.array([self.x0, self.y0, self.dx, self.dy, nx, ny, 0.0, 0.0])

    def samples(self) -> np.ndarray:
        return np.where(np.isnan(self.elevation), -NO_GROUND, self.elevation).ravel()

    def ground(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, ...]:
        """h (NaN where there is no ground) and its gradient (h_x, h_y) at the points (x, y)."""
        x = np.ascontiguousarray(x, dtype=np.float64).ravel()
        y = np.ascontiguousarray(y, dtype=np.float64).ravel()
        h, hx, hy = heights(shape_table([self])[1], x, y)
        return np.where(h <= -0.5 * NO_GROUND, np.nan, h), hx, hy

    def distance(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d, n = super().distance(points)
        return np.where(d >= 0.5 * NO_GROUND, np.inf, d), n


@dataclass(frozen=True)
class Union(Shape):
    """The solid that is the union of ``parts`` (boxes: a slit dam's piers, a row of
    baffles): a point's distance and normal are those of the part it lies deepest behind, or
    nearest in front of (the first of a tie)."""

    parts: tuple
    code = UNION

    def parameters(self) -> np.ndarray:
        raise NotImplementedError("a union has no row of parameters: its parts have")

    def distance(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        found = [part.distance(points) for part in self.parts]
        distances = np.stack([d for d, _ in found])
        nearest = np.argmin(distances, axis=0)
        columns = np.arange(distances.shape[1])
        return distances[nearest, columns], np.stack([n for _, n in found])[nearest, columns]

    def volume(self) -> float:
        return sum(part.volume() for part in self.parts)  # parts that do not overlap

    def bounds(self) -> np.ndarray:
        corners = np.stack([part.bounds() for part in self.parts])
        return np.stack([corners[:, 0].min(axis=0), corners[:, 1].max(axis=0)])


@dataclass(frozen=True, eq=False)
class Mesh(Shape):
    """The solid inside a closed triangle mesh (a ``trimesh.Trimesh``, watertight, its faces
    wound outwards). For the builders, d is the distance to the nearest point c of the
    surface, negative inside (trimesh's ray test); n is the face's normal where c lies inside
    a face, else (x - c) / d, the direction from that point, which turns round an edge or a
    corner. For the step (``GRID``), that d sampled on a grid ``spacing`` apart over the
    mesh's box and ``margin`` around it, trilinear between the nodes, n its gradient."""

    mesh: object
    spacing: float = 0.0  # the grid's, m; 0: the step takes no grid of this mesh
    margin: float = 0.0  # how far the grid reaches past the mesh's box, m
    code = GRID

    def parameters(self) -> np.ndarray:
        lower, counts = self._grid_box
        return np.array([*lower, self.spacing, *counts, 0.0])

    def samples(self) -> np.ndarray:
        return self._grid_samples

    @cached_property
    def _grid_box(self) -> tuple[np.ndarray, np.ndarray]:
        if self.spacing <= 0.0:
            raise ValueError("this mesh has no grid for the step: give its spacing")
        low, high = self.bounds()
        lower = low - self.margin
        counts = np.ceil((high + self.margin - lower) / self.spacing).astype(int) + 1
        return lower, counts

    @cached_property
    def _grid_samples(self) -> np.ndarray:
        lower, counts = self._grid_box
        axes = [lower[k] + self.spacing * np.arange(counts[k]) for k in range(3)]
        nodes = np.stack([g.ravel() for g in np.meshgrid(*axes, indexing="ij")], axis=1)
        return self.distance(nodes)[0]

    def distance(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        import trimesh
        points = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3)
        if not len(points):
            return np.zeros(0), np.zeros((0, 3))
        # trimesh's candidate faces, each's exact nearest point, the nearest of them: its own
        # closest_point takes squared distances within 1e-8 m^2 as a tie, millimetres here
        candidates = trimesh.proximity.nearby_faces(self.mesh, points)
        face = np.concatenate(candidates).astype(np.int64)
        owner = np.repeat(np.arange(len(points)), [len(c) for c in candidates])
        near = trimesh.triangles.closest_point(self.mesh.triangles[face], points[owner])
        squared = np.einsum("ij,ij->i", points[owner] - near, points[owner] - near)
        order = np.lexsort((squared, owner))
        best = order[np.searchsorted(owner[order], np.arange(len(points)))]
        closest, triangle = near[best], face[best]
        gap = np.sqrt(squared[best])
        inside = self.mesh.contains(points)
        distance = np.where(inside, -gap, gap)
        with np.errstate(invalid="ignore", divide="ignore"):
            normal = (points - closest) / distance[:, None]
        # over a face's inside its normal, exact where x - c loses digits near the surface
        weights = trimesh.triangles.points_to_barycentric(self.mesh.triangles[triangle],
                                                          closest)
        on_face = np.all(weights > 1e-9, axis=1) | (gap <= 1e-12 * self.mesh.scale)
        normal[on_face] = self.mesh.face_normals[triangle[on_face]]
        return distance, normal

    def volume(self) -> float:
        return float(self.mesh.volume)

    def bounds(self) -> np.ndarray:
        return np.asarray(self.mesh.bounds, dtype=np.float64)

    def faces(self) -> list[tuple[np.ndarray, np.ndarray, float]]:
        """(a point, outward unit normal, the mesh's thickness behind it) of each plane its
        triangles lie in (coplanar triangles to 1e-9 of the mesh's size are one face)."""
        mesh = self.mesh
        normals = mesh.face_normals
        offsets = np.einsum("ij,ij->i", normals, mesh.triangles_center)
        keys = np.round(np.column_stack([normals, offsets / mesh.scale]), 9)
        _, first = np.unique(keys, axis=0, return_index=True)
        faces = []
        for k in np.sort(first):
            normal = normals[k]
            point = mesh.triangles_center[k]
            faces.append((point, normal, float(np.max((point - mesh.vertices) @ normal))))
        return faces


def surface_parts(shape) -> tuple:
    """The shapes the walls by their surface take for a wall: a union's parts, else the
    shape itself."""
    return tuple(shape.parts) if isinstance(shape, Union) else (shape,)
