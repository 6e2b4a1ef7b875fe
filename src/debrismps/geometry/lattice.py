"""Cubic lattices of particles: the building block of every geometry.

A lattice may be turned against the geometry's axes by a rotation whose matrix is rational, the
rotation of an integer quaternion q = (w, x, y, z): its entries are integers over
m = w^2 + x^2 + y^2 + z^2, so the turned lattice repeats itself over m d0 along every axis and a
box periodic over whole multiples of m d0 holds it without a seam. A plane of the geometry then
crosses the lattice at the angle the rotation gives, as a terrain's surface does; the positions
are formed and compared in integers, so no particle is lost or doubled at a periodic face.
"""

from __future__ import annotations

import math

import numpy as np

Quaternion = tuple[int, int, int, int]


def lattice_counts(size: tuple[float, float, float], d0: float) -> tuple[int, int, int]:
    """Particles per axis for a box of ``size``; the box is snapped to whole particles."""
    return tuple(max(1, int(round(s / d0))) for s in size)


def cell_centres(index_ranges: tuple[range, range, range], d0: float) -> np.ndarray:
    """Positions (i + 1/2) d0 for every index triple in the ranges."""
    axes = [(np.asarray(r, dtype=np.float64) + 0.5) * d0 for r in index_ranges]
    grid = np.meshgrid(*axes, indexing="ij")
    return np.stack([g.ravel() for g in grid], axis=1)


def rotation_matrix(q: Quaternion) -> tuple[np.ndarray, int]:
    """(integer matrix M, m) with M / m the rotation of the quaternion q (m = |q|^2 in lowest
    terms)."""
    w, x, y, z = (int(c) for c in q)
    m = w * w + x * x + y * y + z * z
    matrix = np.array([
        [w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), w * w - x * x + y * y - z * z, 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z]],
        dtype=np.int64)
    common = math.gcd(m, *matrix.ravel().tolist())  # in lowest terms m is odd: no point on a face
    return matrix // common, m // common


def lattice_period(q: Quaternion) -> int:
    """The lattice turned by q repeats itself over this many d0 along each axis."""
    return rotation_matrix(q)[1]


def turned_cell_centres(q: Quaternion, counts_xy: tuple[int, int], z_range: range,
                        d0: float) -> np.ndarray:
    """The points of the lattice (i + 1/2) d0 turned by q that lie in the box
    [0, nx d0) x [0, ny d0) x [z_range.start d0, z_range.stop d0), with nx, ny whole multiples of
    the period: one point per d0^3 of the box, exactly.

    The points are M (2 i + 1) d0 / (2 m), so the box's faces are compared in units of d0 / 2m."""
    matrix, m = rotation_matrix(q)
    nx, ny = counts_xy
    scale = 2 * m
    lower = np.array([0, 0, z_range.start * scale])
    upper = np.array([nx * scale, ny * scale, z_range.stop * scale])
    # the lattice indices whose turned points can reach the box: M^T / m maps the box back
    corners = np.array([[a, b, c] for a in (lower[0], upper[0]) for b in (lower[1], upper[1])
                        for c in (lower[2], upper[2])], dtype=np.float64)
    back = corners @ matrix.astype(np.float64) / (m * scale)  # rows: M^T x / m in units of d0
    first = np.floor(back.min(axis=0)).astype(np.int64) - 1
    last = np.ceil(back.max(axis=0)).astype(np.int64) + 1
    chunks = []
    for i in range(first[0], last[0] + 1):  # one slab of indices at a time: bounded memory
        j, k = np.meshgrid(np.arange(first[1], last[1] + 1), np.arange(first[2], last[2] + 1),
                           indexing="ij")
        odd = np.stack([np.full(j.size, 2 * i + 1), 2 * j.ravel() + 1, 2 * k.ravel() + 1])
        point = (matrix @ odd).T  # in units of d0 / 2m
        inside = np.all((point >= lower) & (point < upper), axis=1)
        chunks.append(point[inside])
    points = np.concatenate(chunks).astype(np.float64) * (d0 / scale)
    return points[np.lexsort((points[:, 2], points[:, 1], points[:, 0]))]
