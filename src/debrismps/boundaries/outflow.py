"""Outflow: fluid particles past the downstream end are retired and counted.

A retired particle is not taken out of the arrays at once, which would need a new neighbour
list: it becomes REMOVED, stops and is parked far beyond the domain, where every pair it is
listed in has weight 0, so that no sum sees it; the skin test ignores it and the next regular
rebuild drops it. At a steady outflow this saves a rebuild every few steps.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..kinds import FLUID, REMOVED
from ..step.declare import ParticlePass
from .base import BoundaryChange, OpenBoundary


def parking_offset(domain_length: np.ndarray, cutoff: float) -> float:
    """How far down x a retired particle is moved: farther than the domain is long plus the
    neighbour cutoff, so beyond re of every particle in it."""
    return 10.0 * (float(np.max(domain_length)) + cutoff)


@njit(inline="always", cache=True)
def park(position, velocity, kind, number_density, pressure, offset, i):
    """Retire particle i: REMOVED, at rest, ``offset`` down x, out of every sum."""
    kind[i] = REMOVED
    for a in range(3):
        velocity[i, a] = 0.0
    position[i, 0] += offset
    number_density[i] = 0.0
    pressure[i] = 0.0


@njit(inline="always", cache=True)
def retire_at(position, velocity, kind, number_density, pressure, x_end, offset, i):
    """Retire particle i if it is fluid and past x_end; returns 1 if it was retired."""
    if kind[i] != FLUID or not position[i, 0] > x_end:
        return 0
    park(position, velocity, kind, number_density, pressure, offset, i)
    return 1


RETIRE = ParticlePass("retire", retire_at, "all", renames=(("offset", "parking"),),
                      reduce=("sum",))


class Outflow(OpenBoundary):
    passes = (RETIRE,)

    def __init__(self, x_end: float):
        self.x_end = x_end
        self.removed = 0

    def checkpoint_state(self) -> dict:
        return {"removed": self.removed}

    def restore_state(self, data: dict) -> None:
        self.removed = int(data["removed"])

    def report(self, time: float) -> dict:
        """The outflow's count for the time series and the summary."""
        return {"outflow": self.removed}

    def constants(self, kernel, domain, cutoff: float) -> dict:
        return {"x_end": self.x_end, "parking": parking_offset(domain.length, cutoff)}

    def after_step(self, results: dict, time: float, dt: float, max_id) -> BoundaryChange:
        """The retired particles are counted; they need no rebuild."""
        retired = int(results["retire"][0])
        self.removed += retired
        return BoundaryChange(kinds_changed=retired > 0)
