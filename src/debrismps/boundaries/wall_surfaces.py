"""The walls by their surfaces (``[numerics] wall_model = "surface"``): the plug-in that gives
the step's density and pressure passes the walls' shapes (``physics.wall_surface``)."""

from __future__ import annotations

import numpy as np

from ..geometry.shapes import shape_table
from ..geometry.tank import TIE
from ..kinds import Kind
from ..physics.wall_surface import MOST_WALLS
from ..step.declare import PlugIn


class WallSurfaces(PlugIn):
    """The shapes of the walls (``geometry.shapes``), each with the index of its named wall
    (``ParticleState.wall``)."""

    def __init__(self, shapes, walls):
        self.shapes = tuple(shapes)
        if len(self.shapes) > MOST_WALLS:
            raise ValueError(f"{len(self.shapes)} walls by their surface: at most {MOST_WALLS}")
        self.walls = tuple(int(w) for w in walls)
        self.code, self.parameters = shape_table(self.shapes)

    def clearance(self, state, d0: float) -> np.ndarray:
        """Which particles may stay: all but the fluid nearer than d0/2 to a surface. A
        lattice point next to a surface that crosses the lattice may lie anywhere in (0, d0)
        in front of it, where the virtual wall points would press it from the first step;
        the first fluid layer of a wall along the lattice lies d0/2 in front of it and stays."""
        fluid = np.flatnonzero(state.kind == Kind.FLUID)
        distance = np.min([s.distance(state.position[fluid])[0] for s in self.shapes], axis=0)
        keep = np.ones(state.size, dtype=bool)
        keep[fluid[distance < (0.5 - TIE) * d0]] = False
        return keep

    def constants(self, kernel, domain, cutoff: float) -> dict:
        return {"surface_code": self.code, "surface_parameters": self.parameters}
