"""The inclined flume of the paper (its Figure 1): a straight channel of rectangular section.

In the bed-aligned frame the bed is the plane z = 0 (three no-slip particle layers below it),
the side walls are the planes y = 0 and y = width (three layers each, free-slip by default),
the inflow plane is x = 0 and the downstream end x = length, past which particles leave. The
bed and side walls reach upstream under the inlet conveyor (from ``x_back``) and three layers
beyond it. The slope enters through gravity only.
"""

from __future__ import annotations

import numpy as np

from ..domain import Domain
from ..kinds import Kind
from ..state import ParticleState
from .lattice import cell_centres, lattice_counts
from .tank import WALL_LAYERS

FLUME_WALLS = ("bed", "wall_y_min", "wall_y_max")  # the bed and the side walls at y = 0, width


def build_flume(length: float, width: float, side_wall_height: float, d0: float, x_back: float,
                bed: str = "noslip", side_walls: str = "slip", initial_depth: float = 0.0,
                initial_velocity: float = 0.0) -> tuple[ParticleState, Domain]:
    """Walls of the flume, and with ``initial_depth`` > 0 a fluid layer that deep over its
    whole length moving down the flume at ``initial_velocity`` (a flume already running)."""
    nx, ny, nz = lattice_counts((length, width, side_wall_height), d0)
    t = WALL_LAYERS
    first = int(np.floor(x_back / d0)) - t
    x_range = range(first, nx)
    bed_points = cell_centres((x_range, range(-t, ny + t), range(-t, 0)), d0)
    left = cell_centres((x_range, range(-t, 0), range(0, nz)), d0)
    right = cell_centres((x_range, range(ny, ny + t), range(0, nz)), d0)
    bed_kind = Kind.WALL_SLIP if bed == "slip" else Kind.WALL_NOSLIP
    side_kind = Kind.WALL_SLIP if side_walls == "slip" else Kind.WALL_NOSLIP

    bed_normal = np.zeros_like(bed_points)
    bed_normal[:, 2] = 1.0
    left_normal = np.zeros_like(left)
    right_normal = np.zeros_like(right)
    left_normal[:, 1] = 1.0
    right_normal[:, 1] = -1.0
    # the first layers stand for d0^2 of their wall's surface each (``ParticleState.wall_area``);
    # the bed's under the side walls for none
    bed_area = np.where((bed_points[:, 2] > -d0) & (bed_points[:, 1] > 0)
                        & (bed_points[:, 1] < ny * d0), d0 * d0, 0.0)
    left_area = np.where(left[:, 1] > -d0, d0 * d0, 0.0)
    right_area = np.where(right[:, 1] < (ny + 1) * d0, d0 * d0, 0.0)
    layers = int(round(min(initial_depth, side_wall_height) / d0))
    fluid = cell_centres((range(0, nx), range(0, ny), range(0, layers)), d0)
    fluid_velocity = np.zeros_like(fluid)
    fluid_velocity[:, 0] = initial_velocity
    state = ParticleState.concatenate([
        ParticleState.from_arrays(fluid, np.full(len(fluid), Kind.FLUID),
                                  velocity=fluid_velocity),
        ParticleState.from_arrays(bed_points, np.full(len(bed_points), bed_kind), normal=bed_normal,
                                  wall=0, wall_area=bed_area),
        ParticleState.from_arrays(left, np.full(len(left), side_kind), normal=left_normal, wall=1,
                                  wall_area=left_area),
        ParticleState.from_arrays(right, np.full(len(right), side_kind), normal=right_normal,
                                  wall=2, wall_area=right_area),
    ])
    margin = (t + 1) * d0
    lower = (first * d0 - margin, -t * d0 - margin, -t * d0 - margin)
    # as a tank's: room above the side walls for a jet up a structure's face to fall back
    upper = (nx * d0 + margin, (ny + t) * d0 + margin, max(2.0 * nz * d0, nz * d0 + 4 * margin))
    return state, Domain(lower, upper, (False, False, False))
