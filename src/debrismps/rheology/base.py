"""The interface every rheology (constitutive law) implements.

A law declares the passes that add the acceleration its stress gives the fluid particles,
(1/rho) div(tau), into ``acceleration`` (``step.declare``: the particle sets and fields its
passes need come with them); the step runs them on either backend. After each step it is
given what its passes reduced, and asked for the largest kinematic viscosity it used (the
viscous time-step limit) and a few numbers to report. ``rheology/__init__.py`` registers the
laws by the name a case file gives.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from ..step.declare import PlugIn


class Rheology(PlugIn, ABC):
    name: str = "rheology"
    settings: type  # its [rheology] section (a ``sections.Section`` with a ``law`` literal)
    # The constants that turn the law's pair sums into their equal-and-opposite form, with
    # which the wall loads are measured (``analysis.wall_loads``); none for a law whose pair
    # terms already are (a Laplacian's u_j - u_i).
    symmetric_constants: dict = {}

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


class VariableViscosity(Rheology, ABC):
    """A law whose viscosity varies from particle to particle: the pass named ``tracked_pass``
    reduces (the cap's uses, the largest kinematic viscosity of the fluid), and the largest
    one of the last step is the next step's viscous limit (``max_kinematic_viscosity``)."""

    tracked_pass: str

    def start_tracking(self, viscosity: float) -> None:
        """No cap used yet; ``viscosity`` the limit of the first step, m^2/s."""
        self.capped_total = 0
        self.largest_viscosity = float(viscosity)

    def after_step(self, results: dict) -> None:
        capped, self.largest_viscosity = results[self.tracked_pass]
        self.capped_total += int(capped)

    def max_kinematic_viscosity(self) -> float:
        return self.largest_viscosity

    def checkpoint_state(self) -> dict:
        return {"capped_total": self.capped_total, "largest_viscosity": self.largest_viscosity}

    def restore_state(self, data: dict) -> None:
        self.capped_total = int(data["capped_total"])
        self.largest_viscosity = float(data["largest_viscosity"])
