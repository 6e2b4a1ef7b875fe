"""Plate geometries, periodic in x and y: fluid between two plates at z = 0 and z = gap
(``channel``), or a layer of fluid on one plate with a free surface (``slope_layer``).

The particles may come from a lattice turned against the plates (``lattice.turned_cell_centres``):
a plate is then the lattice's points within three d0 behind its plane, a staircase under a
smooth surface, and the fluid the points between the planes. Every point of the first d0 behind
a plate stands for d0^2 of its surface, as on the lattice along the plates: a slab d0 thick
holds one point per d0^2 of the periodic box, exactly.
"""

from __future__ import annotations

import numpy as np

from ..domain import Domain
from ..kinds import Kind
from ..state import ParticleState
from .lattice import Quaternion, lattice_counts, turned_cell_centres
from .tank import WALL_LAYERS

CHANNEL_WALLS = ("bed", "lid")  # the plates at z = 0 and z = gap


def build_channel(length: float, width: float, gap: float, d0: float,
                  wall: str, upper_plate: bool = True,
                  lattice_rotation: Quaternion = (1, 0, 0, 0)) -> tuple[ParticleState, Domain]:
    nx, ny, nz = lattice_counts((length, width, gap), d0)
    t = WALL_LAYERS

    def points(z_range: range) -> np.ndarray:
        return turned_cell_centres(lattice_rotation, (nx, ny), z_range, d0)

    fluid = points(range(0, nz))
    lower_plate = points(range(-t, 0))
    upper = points(range(nz, nz + t))
    walls = np.concatenate([lower_plate, upper]) if upper_plate else lower_plate
    wall_kind = Kind.WALL_SLIP if wall == "slip" else Kind.WALL_NOSLIP
    normals = np.zeros_like(walls)
    normals[: len(lower_plate), 2] = 1.0
    normals[len(lower_plate):, 2] = -1.0
    wall = np.where(np.arange(len(walls)) < len(lower_plate), 0, 1)
    first = (walls[:, 2] > -d0) & (walls[:, 2] < (nz + 1) * d0)  # next to the gap
    area = np.where(first, d0 * d0, 0.0)
    state = ParticleState.concatenate([
        ParticleState.from_arrays(fluid, np.full(len(fluid), Kind.FLUID)),
        ParticleState.from_arrays(walls, np.full(len(walls), wall_kind), normal=normals,
                                  wall=wall, wall_area=area),
    ])
    margin = (t + 1) * d0
    top = nz * d0 + margin if upper_plate else 3.0 * nz * d0 + margin  # room for a free surface
    domain = Domain((0.0, 0.0, -margin), (nx * d0, ny * d0, top), (True, True, False))
    return state, domain
