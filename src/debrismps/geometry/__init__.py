"""Case builders: turn a validated case into particles and a computational box."""

from __future__ import annotations

import numpy as np

from ..case import Case, CaseError
from ..domain import Domain
from ..kinds import Kind
from ..state import ParticleState
from .channel import build_channel
from .flume import build_flume
from .lattice import lattice_counts
from .shapes import HalfSpace
from .names import base_wall_names
from .structures import add_structures
from .tank import build_tank
from .terrain import build_terrain, terrain_shape
from .walls import build_walls


def build(case: Case) -> tuple[ParticleState, Domain]:
    """The case's particles and computational box: its geometry, then its structures."""
    state, domain = build_geometry(case)
    if case.structures:
        state = add_structures(state, domain, base_wall_shapes(case), case.structure_solids(),
                               [s.wall for s in case.structures], len(base_wall_names(case)),
                               case.particles.d0)
        _check_structures_built(case, state)
    return state, domain


def build_geometry(case: Case) -> tuple[ParticleState, Domain]:
    g = case.geometry
    d0 = case.particles.d0
    if g.type == "channel":
        return build_channel(g.length, g.width, g.gap, d0, g.wall,
                             lattice_rotation=g.lattice_rotation)
    if g.type == "flume":
        x_back = -case.inflow.layers * d0
        return build_flume(g.length, g.width, g.side_wall_height, d0, x_back, g.bed, g.side_walls,
                           g.initial_depth, case.inflow.velocity)
    if g.type == "walls":
        state, domain = build_walls([w.solid() for w in g.walls], [w.wall for w in g.walls],
                                    g.lower, g.upper, g.fluid_lower, g.fluid_upper, g.periodic,
                                    d0, g.fluid_cylinder)
        _check_walls_built(case, state)
        return state, domain
    if g.type == "terrain":
        releases = case.terrain_releases()
        state, domain = build_terrain(case.terrain_dem(), releases, g.wall, d0, g.headroom)
        _check_releases_filled(case, state, releases)
        return state, domain
    if g.type == "slope_layer":
        state, domain = build_channel(g.length, g.width, g.depth, d0, g.bed, upper_plate=False,
                                      lattice_rotation=g.lattice_rotation)
        state.velocity[state.kind == Kind.FLUID, 0] = g.initial_velocity
        return state, domain
    return build_tank(g.length, g.width, g.height, g.fluid_box(), d0, g.periodic_y, g.wall)


def _check_walls_built(case: Case, state: ParticleState) -> None:
    """A walls geometry with no fluid, or with a wall that has no particle in the box, is a
    mistake in the case file, not a run."""
    g = case.geometry
    if not np.any(state.kind == Kind.FLUID):
        cylinder = "" if g.fluid_cylinder is None else (
            f", within fluid_cylinder (axis {list(g.fluid_cylinder.axis)}, radius "
            f"{g.fluid_cylinder.radius} m),")
        raise CaseError(f"geometry: no fluid particle: the fluid's box [{list(g.fluid_lower)}, "
                        f"{list(g.fluid_upper)}]{cylinder} lies inside the walls, or is less "
                        f"than a particle across, at d0 = {case.particles.d0} m")
    built = np.bincount(state.wall[state.wall >= 0], minlength=len(g.walls))
    for wall, count in zip(g.walls, built):
        if count == 0:
            raise CaseError(f"geometry: wall {wall.name!r} has no particle in the computational "
                            f"box [{list(g.lower)}, {list(g.upper)}]: its surface lies outside "
                            f"the box, or behind another wall")


def _check_structures_built(case: Case, state: ParticleState) -> None:
    """A structure with no particle lies outside the box or inside another wall."""
    first = len(base_wall_names(case))
    built = np.bincount(state.wall[state.wall >= first] - first, minlength=len(case.structures))
    for structure, count in zip(case.structures, built):
        if count == 0:
            raise CaseError(f"structure {structure.name!r} has no wall particle: it lies "
                            f"outside the computational box, or inside the geometry's walls")


def _check_releases_filled(case: Case, state: ParticleState, releases) -> None:
    """A release area that holds no fluid particle is a mistake in the case file."""
    fluid = state.position[state.kind == Kind.FLUID]
    for k, release in enumerate(releases):
        if not np.any(release.contains(fluid[:, 0], fluid[:, 1])):
            raise CaseError(f"release area {k}: no fluid particle: the polygon lies over "
                            f"no ground of the DEM, or is thinner than a particle, or its "
                            f"depth {release.depth} m is less than one at d0 = "
                            f"{case.particles.d0} m")


def wall_shapes(case: Case) -> tuple:
    """The shape of each named wall (``wall_names``; ``shapes``), None for a name that has no
    particles: the walls by their surface (``[numerics] wall_model = "surface"``) take these.
    A flume's or a tank's side walls are whole planes: their top edge is not a surface."""
    return base_wall_shapes(case) + tuple(case.structure_solids())


def base_wall_shapes(case: Case) -> tuple:
    """The shapes of the geometry's own walls (``base_wall_names``)."""
    g = case.geometry
    d0 = case.particles.d0
    if g.type == "walls":
        return tuple(w.solid() for w in g.walls)
    if g.type == "terrain":
        return (terrain_shape(case.terrain_dem()),)
    bed = HalfSpace((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
    if g.type == "slope_layer":
        return (bed, None)
    if g.type == "channel":
        nz = lattice_counts((g.length, g.width, g.gap), d0)[2]
        return (bed, HalfSpace((0.0, 0.0, nz * d0), (0.0, 0.0, -1.0)))
    if g.type == "flume":
        ny = lattice_counts((g.length, g.width, g.side_wall_height), d0)[1]
        return (bed, HalfSpace((0.0, 0.0, 0.0), (0.0, 1.0, 0.0)),
                HalfSpace((0.0, ny * d0, 0.0), (0.0, -1.0, 0.0)))
    nx, ny, _ = lattice_counts((g.length, g.width, g.height), d0)
    sides = (None, None) if g.periodic_y else (HalfSpace((0.0, 0.0, 0.0), (0.0, 1.0, 0.0)),
                                               HalfSpace((0.0, ny * d0, 0.0), (0.0, -1.0, 0.0)))
    return (bed, HalfSpace((0.0, 0.0, 0.0), (1.0, 0.0, 0.0)),
            HalfSpace((nx * d0, 0.0, 0.0), (-1.0, 0.0, 0.0)), *sides)


def wall_names(case: Case) -> tuple[str, ...]:
    """The names of the case's walls: ``ParticleState.wall`` of a wall particle indexes them
    (a name may have no particles, as the y walls of a tank periodic in y): the geometry's,
    then the structures'."""
    return base_wall_names(case) + tuple(s.name for s in case.structures)


__all__ = ["build", "wall_names", "wall_shapes", "base_wall_names", "base_wall_shapes",
           "build_tank", "build_channel", "build_flume",
           "build_walls", "build_terrain"]
