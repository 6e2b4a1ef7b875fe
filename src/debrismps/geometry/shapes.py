"""Solid shapes by their signed distance: what a wall of any shape has to supply.

A shape is a solid; ``distance(points)`` gives, for each point, the signed distance d to the
solid's surface (d > 0 outside the solid, on the fluid's side; d < 0 inside it) and the unit
normal of the surface there, pointing out of the solid into the fluid. ``geometry.walls``
builds the wall particles from nothing else, so a terrain's height field or a structure's mesh
becomes a wall by giving the same two things.

A half-space's distance is exact. A paraboloid's is its vertical gap times the cosine of the
surface's slope, exact to first order in the distance over the radius of curvature.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def _unit(vector) -> np.ndarray:
    v = np.asarray(vector, dtype=np.float64)
    v = v / np.abs(v).max()  # first: neither a tiny nor a huge vector's norm under- or overflows
    return v / np.linalg.norm(v)


@dataclass(frozen=True)
class HalfSpace:
    """The solid behind a plane: the points x with (x - point) . normal < 0; ``normal`` points
    into the fluid. A bed, a side wall or an end wall at any angle."""

    point: tuple[float, float, float]
    normal: tuple[float, float, float]

    def distance(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n = _unit(self.normal)
        d = (points - np.asarray(self.point, dtype=np.float64)) @ n
        return d, np.broadcast_to(n, points.shape)


@dataclass(frozen=True)
class Paraboloid:
    """The solid below the surface z = z_v + ((x - x_v)^2 + (y - y_v)^2) / (2 R) of a bowl,
    ``vertex`` (x_v, y_v, z_v) its lowest point and ``radius`` R its radius of curvature
    there."""

    vertex: tuple[float, float, float]
    radius: float

    def distance(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        x = points - np.asarray(self.vertex, dtype=np.float64)
        slope_x = x[:, 0] / self.radius
        slope_y = x[:, 1] / self.radius
        height = (x[:, 0] ** 2 + x[:, 1] ** 2) / (2.0 * self.radius)
        stretch = np.hypot(1.0, np.hypot(slope_x, slope_y))
        normal = np.stack([-slope_x, -slope_y, np.ones_like(slope_x)], axis=1) / stretch[:, None]
        return (x[:, 2] - height) / stretch, normal
