"""What a stepper is made of (``Parts``) and the fluid's model constants (``FluidModel``)."""

from __future__ import annotations

from dataclasses import dataclass

from ..domain import Domain
from ..operators.kernel import KernelConstants
from ..operators.gradient import WALL_GRADIENTS
from ..physics.collision import FLUID_RULES, WALL_RULES
from ..rheology.base import Rheology
from ..state import ParticleState
from .timestep import TimeStepLimits


@dataclass(frozen=True)
class FluidModel:
    density: float
    sound_speed: float
    body_force: tuple[float, float, float]
    pressure_gradient: str = "min_pressure"
    collision_distance: float = 0.9  # in d0
    restitution: float = 0.2
    wall_collision: str = "normal"  # physics.collision.WALL_RULES
    wall_pressure: str = "normal"  # operators.gradient.WALL_GRADIENTS
    fluid_collision: str = "velocity"  # physics.collision.FLUID_RULES
    wall_particle_pressure: str = "density"  # or "fluid": continued from the fluid's

    @property
    def wall_rule(self) -> int:
        return WALL_RULES[self.wall_collision]

    @property
    def fluid_rule(self) -> int:
        return FLUID_RULES[self.fluid_collision]

    @property
    def wall_gradient(self) -> int:
        return WALL_GRADIENTS[self.wall_pressure]


@dataclass(frozen=True)
class Parts:
    """What a stepper is made of; ``time`` is where it starts."""

    state: ParticleState
    domain: Domain
    kernel: KernelConstants
    rheology: Rheology
    model: FluidModel
    limits: TimeStepLimits
    boundaries: tuple = ()
    skin: float = 0.3  # of the neighbour list, in d0
    time: float = 0.0
    forces: tuple = ()  # plug-ins adding accelerations after the law's: the bed's friction
    wall_names: tuple = ()  # the named walls ``state.wall`` indexes (``geometry.wall_names``)
    wall_shapes: tuple = ()  # each named wall's shape or None (``geometry.wall_shapes``)
    surfaces: object = None  # the walls by their surfaces (``boundaries.wall_surfaces``)
