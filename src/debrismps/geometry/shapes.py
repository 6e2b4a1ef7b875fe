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
each particle: a shape is a code (``PLANE``, ``PARABOLOID``, ``BOX``) and a row of eight
parameters.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..physics.wall_surface import BOX, PARABOLOID, PARAMETERS, PLANE, surface_distances


def _unit(vector) -> np.ndarray:
    v = np.asarray(vector, dtype=np.float64)
    v = v / np.abs(v).max()  # first: neither a tiny nor a huge vector's norm under- or overflows
    return v / np.linalg.norm(v)


class Shape:
    """A solid given by a code of ``surface_distance`` and its parameters."""

    code: int

    def parameters(self) -> np.ndarray:
        raise NotImplementedError

    def distance(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        points = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3)
        return surface_distances(np.array([self.code]), self.parameters()[None, :], points)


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

    def faces(self) -> list[tuple[np.ndarray, np.ndarray, float]]:
        """(centre, outward unit normal, the box's thickness along it) of each of its six
        faces, from the axes its parameters hold."""
        row = self.parameters()
        cos, sin = row[6:8]
        axes = np.array([[cos, sin, 0.0], [-sin, cos, 0.0], [0.0, 0.0, 1.0]])
        return [(row[:3] + sign * half * axis, sign * axis, 2.0 * half)
                for axis, half in zip(axes, row[3:6]) for sign in (-1.0, 1.0)]


def shape_table(shapes) -> tuple[np.ndarray, np.ndarray]:
    """(codes, parameters) of ``shapes``, the arrays ``surface_distance`` reads."""
    codes = np.array([s.code for s in shapes], dtype=np.int64)
    parameters = np.array([s.parameters() for s in shapes]).reshape(len(shapes), PARAMETERS)
    return codes, parameters
