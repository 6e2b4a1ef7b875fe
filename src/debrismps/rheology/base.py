"""The interface every rheology (constitutive law) implements.

A law declares the passes that add the acceleration its stress gives the fluid particles,
(1/rho) div(tau), into ``acceleration`` (``solver.declare``: the particle sets and fields its
passes need come with them); the step runs them on either backend. After each step it is
given what its passes reduced, and asked for the largest kinematic viscosity it used (the
viscous time-step limit) and a few numbers to report. ``rheology/__init__.py`` registers the
laws by the name a case file gives.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from ..solver.declare import PlugIn


class Rheology(PlugIn, ABC):
    name: str = "rheology"
    settings: type  # its [rheology] section (a ``sections.Section`` with a ``law`` literal)

    @classmethod
    @abstractmethod
    def from_case(cls, case) -> "Rheology":
        """The law of a validated case."""

    def after_step(self, results: dict) -> None:
        """What the law's passes reduced in the step just taken (by pass name)."""

    @abstractmethod
    def max_kinematic_viscosity(self) -> float:
        """The largest (effective) kinematic viscosity of the last evaluation, m^2/s."""

    def checkpoint_state(self) -> dict:
        """State carried from step to step, for checkpoints (none by default)."""
        return {}

    def restore_state(self, data: dict) -> None:
        """Take back what ``checkpoint_state`` gave."""

    def report(self) -> dict:
        """Numbers worth keeping in ``summary.json``."""
        return {"law": self.name}
