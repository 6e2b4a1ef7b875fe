"""From a validated case to the parts of a solver, for either backend.

``assemble(case)`` builds what a stepper is made of: the particle state (geometry, and the
inlet conveyor of an inflow), the domain, the kernel constants, the constitutive law, the fluid
model, the time-step limits, the open boundaries and the neighbour-list skin. A backend
(``backends``) makes its stepper from these parts alone, so both backends start from
the very same state.
"""

from __future__ import annotations

import numpy as np

from ..boundaries import Inflow, Outflow
from ..boundaries.bed_friction import BedFriction
from ..boundaries.open_edges import OpenEdges
from ..boundaries.wall_surfaces import WallSurfaces
from ..case import Case
from ..domain import Domain
from ..geometry import build, wall_names, wall_shapes
from ..geometry.shapes import surface_parts
from ..operators.kernel import KernelConstants
from ..rheology import Rheology
from ..rheology.registry import registered_laws
from ..state import ParticleState
from ..step.parts import FluidModel, Parts
from ..step.timestep import TimeStepLimits


def assemble(case: Case) -> Parts:
    state, domain = build(case)
    shapes = wall_shapes(case)
    surfaces = build_surfaces(case, shapes)
    if surfaces is not None:
        state.take(np.flatnonzero(surfaces.clearance(state, case.particles.d0)))
    state, boundaries = build_boundaries(case, state, domain)
    d0 = case.particles.d0
    n = case.numerics
    model = FluidModel(density=case.bulk_density(), sound_speed=n.sound_speed,
                       body_force=case.gravity.vector(), pressure_gradient=n.pressure_gradient,
                       collision_distance=n.collision_distance, restitution=n.restitution,
                       wall_collision=n.wall_collision, wall_pressure=n.wall_pressure,
                       fluid_collision=n.fluid_collision,
                       wall_particle_pressure=n.wall_particle_pressure)
    limits = TimeStepLimits(d0, n.sound_speed, n.courant_acoustic, n.courant_advective,
                            n.courant_viscous, n.fixed_dt)
    return Parts(state, domain, KernelConstants.for_lattice(d0, case.particles.re),
                 build_rheology(case), model, limits, boundaries, skin=n.neighbour_skin,
                 forces=build_forces(case, state), wall_names=wall_names(case),
                 wall_shapes=shapes, surfaces=surfaces)


def build_surfaces(case: Case, shapes: tuple) -> WallSurfaces | None:
    """The walls by their surfaces (``shapes``, the case's ``wall_shapes``; a union's parts
    each), where ``[numerics] wall_model = "surface"``."""
    if case.numerics.wall_model != "surface":
        return None
    parts = [(k, part) for k, s in enumerate(shapes) if s is not None
             for part in surface_parts(s)]
    return WallSurfaces([part for _, part in parts], [k for k, _ in parts])


def build_rheology(case: Case) -> Rheology:
    return registered_laws()[case.rheology.law].from_case(case)


def build_forces(case: Case, state: ParticleState) -> tuple:
    """The plug-ins that add accelerations after the law's: the ``[bed]`` friction."""
    bed = BedFriction.from_case(case, state)
    return (bed,) if bed is not None else ()


def build_boundaries(case: Case, state: ParticleState,
                     domain: Domain) -> tuple[ParticleState, tuple]:
    """Inflow and outflow of a flume, a terrain's open edges; returns (state with the inlet
    conveyor, boundaries)."""
    if case.geometry.type == "terrain":
        (west, south, _), (east, north, _) = domain.lower, domain.upper
        return state, (OpenEdges(west, east, south, north, case.particles.d0 ** 3),)
    if case.inflow is None:
        return state, ()
    d0 = case.particles.d0
    width = round(case.geometry.width / d0) * d0
    length = round(case.geometry.length / d0) * d0
    inflow = Inflow(case.inflow_hydrograph(), case.inflow.velocity, width, d0,
                    layers=case.inflow.layers)
    state = state.extended(inflow.initial_particles(first_id=state.size))
    return state, (inflow, Outflow(length))
