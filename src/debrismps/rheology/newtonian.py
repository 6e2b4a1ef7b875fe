"""Newtonian fluid: the standard MPS viscous term nu lap(u)."""

from __future__ import annotations

import numpy as np

from ..operators.laplacian import add_viscous_acceleration
from ..state import ParticleState
from .base import Neighbourhood, Rheology


class Newtonian(Rheology):
    name = "newtonian"

    def __init__(self, kinematic_viscosity: float):
        self.kinematic_viscosity = float(kinematic_viscosity)

    def add_acceleration(self, state: ParticleState, neighbourhood: Neighbourhood,
                         acceleration: np.ndarray) -> None:
        if self.kinematic_viscosity == 0.0:
            return
        nb = neighbourhood
        add_viscous_acceleration(state.position, state.velocity, state.kind, state.normal,
                                 nb.start, nb.neighbours, nb.re, nb.n0, nb.lam, nb.period,
                                 self.kinematic_viscosity, nb.fluid, acceleration)

    def max_kinematic_viscosity(self) -> float:
        return self.kinematic_viscosity

    @property
    def neighbour_passes(self) -> int:
        return 1 if self.kinematic_viscosity > 0 else 0

    def report(self) -> dict:
        return {"law": self.name, "kinematic_viscosity": self.kinematic_viscosity}
