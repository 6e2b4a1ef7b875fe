"""Tank-like geometries: a box with a wall on the bed and the sides, open at the top.

The lattice has spacing d0 with particle centres at (i + 1/2) d0, so the wall surfaces lie
half a spacing outside the outermost fluid layer: the bed at z = 0, the side walls at x = 0,
x = length, y = 0 and y = width. Wall particles fill three layers outside that surface.
"""

from __future__ import annotations

import numpy as np

from ..domain import Domain
from ..kinds import Kind
from ..state import ParticleState
from .lattice import cell_centres, lattice_counts

WALL_LAYERS = 3
TIE = 1e-9  # in d0: depths closer than this are a tie
# The tank's named walls (``ParticleState.wall`` indexes them); the faces x-, x+, y-, y+, z-
# of ``wall_faces`` are walls 1, 2, 3, 4, 0.
TANK_WALLS = ("bed", "wall_x_min", "wall_x_max", "wall_y_min", "wall_y_max")
FACE_WALL = np.array([1, 2, 3, 4, 0, -1])


def wall_faces(position: np.ndarray, inner_upper: np.ndarray, walled: tuple[bool, ...],
               d0: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(unit normal into the fluid, face index, surface area) of the wall face each wall
    particle lies behind.

    ``walled`` says which of the six faces (x-, x+, y-, y+, z-, z+) carry a wall. A particle in
    a corner takes the face it lies deepest behind, the first of them where it lies as deep
    behind two. A particle of the first layer, d0/2 behind
    its face and behind no other, stands for d0^2 of the face; an edge's, whose surface point
    lies behind the other face, and the deeper layers' for none.
    """
    depth = np.stack([-position[:, 0], position[:, 0] - inner_upper[0],
                      -position[:, 1], position[:, 1] - inner_upper[1],
                      -position[:, 2], position[:, 2] - inner_upper[2]], axis=1)
    depth[:, ~np.asarray(walled)] = -np.inf
    # as deep behind two faces, to within float noise, is a tie, which the first face takes
    face = np.argmax(depth >= depth.max(axis=1, keepdims=True) - TIE * d0, axis=1)
    normals = np.zeros_like(position)
    axis = face // 2
    sign = np.where(face % 2 == 0, 1.0, -1.0)
    normals[np.arange(len(position)), axis] = sign
    behind = np.count_nonzero(depth > 0.0, axis=1)
    first = (depth.max(axis=1) < d0) & (behind == 1)
    return normals, face, np.where(first, d0 * d0, 0.0)


def build_tank(length: float, width: float, height: float,
               fluid_size: tuple[float, float, float], d0: float, periodic_y: bool,
               wall: str) -> tuple[ParticleState, Domain]:
    nx, ny, nz = lattice_counts((length, width, height), d0)
    fx, fy, fz = lattice_counts(fluid_size, d0)
    fy = ny if periodic_y else min(fy, ny)
    fluid = cell_centres((range(fx), range(fy), range(fz)), d0)

    t = WALL_LAYERS
    y_range = range(ny) if periodic_y else range(-t, ny + t)
    shell = cell_centres((range(-t, nx + t), y_range, range(-t, nz)), d0)
    interior = ((shell[:, 0] > 0) & (shell[:, 0] < nx * d0) & (shell[:, 2] > 0)
                & (shell[:, 1] > 0) & (shell[:, 1] < ny * d0))
    walls = shell[~interior]
    wall_kind = Kind.WALL_SLIP if wall == "slip" else Kind.WALL_NOSLIP
    inner_upper = np.array([nx * d0, ny * d0, np.inf])
    normals, faces, areas = wall_faces(walls, inner_upper, (True, True, not periodic_y,
                                                           not periodic_y, True, False), d0)

    state = ParticleState.concatenate([
        ParticleState.from_arrays(fluid, np.full(len(fluid), Kind.FLUID)),
        ParticleState.from_arrays(walls, np.full(len(walls), wall_kind), normal=normals,
                                  wall=FACE_WALL[faces], wall_area=areas),
    ])
    margin = (t + 1) * d0
    lower = (-margin, 0.0 if periodic_y else -margin, -margin)
    upper = (nx * d0 + margin, ny * d0 if periodic_y else ny * d0 + margin,
             max(2.0 * nz * d0, nz * d0 + 4 * margin))
    return state, Domain(lower, upper, (False, periodic_y, False))
