"""The interface every rheology (constitutive law) implements.

The solver asks a rheology for one thing per step: the acceleration its stress gives the fluid
particles, added into an array. It also asks for the largest kinematic viscosity it used, for
the viscous time-step limit, and for a few numbers to report.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from ..state import ParticleState


@dataclass(frozen=True)
class Neighbourhood:
    """What a rheology needs to run MPS operators: the neighbour list and the kernel constants."""

    start: np.ndarray
    neighbours: np.ndarray
    re: float
    n0: float
    lam: float
    period: np.ndarray
    fluid: np.ndarray  # indices of the fluid particles, the ones a rheology accelerates
    rebuilt: bool = False  # True on the first step after the particles were reordered


class Rheology(ABC):
    name: str = "rheology"

    @abstractmethod
    def add_acceleration(self, state: ParticleState, neighbourhood: Neighbourhood,
                         acceleration: np.ndarray) -> None:
        """Add (1/rho) div(tau) of the law to ``acceleration`` for every fluid particle."""

    @abstractmethod
    def max_kinematic_viscosity(self) -> float:
        """The largest (effective) kinematic viscosity of the last evaluation, m^2/s."""

    @property
    def neighbour_passes(self) -> int:
        """How many passes over the neighbour list one evaluation makes (for pair counts)."""
        return 1

    def checkpoint_state(self) -> dict:
        """State carried from step to step, for checkpoints (none by default)."""
        return {}

    def restore_state(self, data: dict) -> None:
        """Take back what ``checkpoint_state`` gave."""

    def report(self) -> dict:
        """Numbers worth keeping in ``summary.json``."""
        return {"law": self.name}
