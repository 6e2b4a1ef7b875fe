"""The names of a case's walls: ``ParticleState.wall`` of a wall particle indexes them."""

from __future__ import annotations

from .channel import CHANNEL_WALLS
from .flume import FLUME_WALLS
from .tank import TANK_WALLS
from .terrain import TERRAIN_WALLS


def base_wall_names(case) -> tuple[str, ...]:
    """The names of the geometry's own walls."""
    kind = case.geometry.type
    if kind == "walls":
        return tuple(w.name for w in case.geometry.walls)
    if kind == "terrain":
        return TERRAIN_WALLS
    if kind in ("channel", "slope_layer"):
        return CHANNEL_WALLS
    return FLUME_WALLS if kind == "flume" else TANK_WALLS
