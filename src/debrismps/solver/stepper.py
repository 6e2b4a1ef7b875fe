"""The explicit MPS time step (METHOD §2), composed from the particle passes.

One step: neighbour list (rebuilt only when the skin may be closed), the rheology's viscous
acceleration, prediction, collisions with number density and pressure, pressure-gradient
correction. Fields are double-buffered: a pass reads one set of arrays and writes the other.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..kinds import Kind
from ..neighbours import NeighbourList
from ..operators.gradient import GRADIENT_FORMS
from ..physics.pressure_gradient import correct
from ..rheology.base import Neighbourhood
from ..state import ParticleState
from .parts import Parts
from .passes import collide_and_compress, fluid_speed_stats, predict

PHASES = ("neighbours", "viscosity", "predict", "collision_density", "pressure_gradient")


@dataclass
class StepCounters:
    steps: int = 0
    pair_visits: int = 0
    collisions: int = 0
    removed_outside: int = 0
    phase_seconds: dict = field(default_factory=lambda: {p: 0.0 for p in PHASES})


class ExplicitMPS:
    """Advances a particle state in time; holds nothing but the state and its work arrays."""

    def __init__(self, parts: Parts):
        self.state = parts.state
        self.domain = parts.domain
        self.kernel = parts.kernel
        self.rheology = parts.rheology
        self.model = parts.model
        self.limits = parts.limits
        self.time = parts.time
        self.neighbour_list = NeighbourList(self.domain, self.kernel.re,
                                            parts.skin * self.kernel.d0)
        self.counters = StepCounters()
        self.body_force = np.asarray(self.model.body_force, dtype=np.float64)
        self.form = GRADIENT_FORMS[self.model.pressure_gradient]
        # Open boundaries (inflow, outflow): each has ``apply(stepper) -> bool``, called after
        # every step; True means it added, removed or re-kinded particles.
        self.boundaries = list(parts.boundaries)
        self.escaped = (np.zeros(0, dtype=np.int64), np.zeros((0, 3)))  # last ids, positions
        self._rebuild()
        self._update_density()

    @property
    def parts(self) -> Parts:
        """The parts of this stepper now: a backend makes its twin at this state and time."""
        return Parts(self.state, self.domain, self.kernel, self.rheology, self.model,
                     self.limits, tuple(self.boundaries),
                     skin=self.neighbour_list.skin / self.kernel.d0, time=self.time)

    # --- bookkeeping ------------------------------------------------------------------------

    def _allocate(self) -> None:
        n = self.state.size
        self._position_work = np.empty((n, 3))
        self._velocity_work = np.empty((n, 3))
        self._acceleration = np.zeros((n, 3))

    def _rebuild(self) -> None:
        """Drop particles that left the box, wrap periodic axes, sort by cell, list pairs."""
        state = self.state
        outside = self.domain.outside(state.position)
        if outside.any():
            escaped = outside & (state.kind == Kind.FLUID)
            self.counters.removed_outside += int(np.count_nonzero(escaped))
            self.escaped = (state.id[escaped], state.position[escaped])
        gone = outside | (state.kind == Kind.REMOVED)
        if gone.any():
            state.take(np.flatnonzero(~gone))
        self.domain.wrap(state.position)
        state.take(self.neighbour_list.sort_order(state.position, state.kind != Kind.FLUID))
        moving = (state.kind == Kind.FLUID) | (state.kind == Kind.INLET)
        self.neighbour_list.build(state.position, moving=moving, kind=state.kind)
        self.fluid = np.flatnonzero(state.kind == Kind.FLUID)
        self.listed = np.flatnonzero(self.neighbour_list.active)
        idle = ~self.neighbour_list.active  # beyond reach of the flow: in no sum until a rebuild
        state.number_density[idle] = 0.0
        state.pressure[idle] = 0.0
        self._allocate()
        self._rebuilt = True

    def fluid_changed(self) -> None:
        """Particles stopped being fluid without a rebuild (retired at an outflow)."""
        self.fluid = np.flatnonzero(self.state.kind == Kind.FLUID)

    @property
    def neighbourhood(self) -> Neighbourhood:
        nl = self.neighbour_list
        return Neighbourhood(nl.start, nl.neighbours, self.kernel.re, self.kernel.n0,
                             self.kernel.lam, nl.period, self.fluid, self._rebuilt)

    def _update_density(self) -> None:
        """Number density and pressure of the current positions (for output at t = 0)."""
        s = self.state
        nb = self.neighbourhood
        m = self.model
        collide_and_compress(s.position, s.velocity, s.kind, s.normal, nb.start, nb.neighbours,
                             nb.re, nb.n0, nb.period, 0.0, m.restitution, m.wall_rule,
                             m.density, m.sound_speed, self.listed, self._velocity_work,
                             s.number_density, s.pressure)

    def speed_stats(self) -> tuple[float, float]:
        return fluid_speed_stats(self.state.velocity, self.state.kind)

    def next_dt(self) -> float:
        return self._dt_for(self.speed_stats()[0])

    def _dt_for(self, max_speed: float) -> float:
        return self.limits(max_speed, self.rheology.max_kinematic_viscosity())

    # --- the step ---------------------------------------------------------------------------

    def step(self, dt: float | None = None) -> float:
        clock = time.perf_counter
        seconds = self.counters.phase_seconds
        max_speed, _ = self.speed_stats()
        if dt is None:
            dt = self._dt_for(max_speed)

        t0 = clock()
        if self.neighbour_list.needs_rebuild(self.state.position, 2.0 * dt * max_speed,
                                             self.state.kind):
            self._rebuild()
        s = self.state
        nb = self.neighbourhood
        m = self.model
        t1 = clock()

        acceleration = self._acceleration
        acceleration[:] = 0.0
        self.rheology.add_acceleration(s, nb, acceleration)
        self._rebuilt = False
        t2 = clock()

        predict(s.position, s.velocity, s.kind, acceleration, self.body_force, dt,
                self._position_work, self._velocity_work)
        self._swap_position()
        self._swap_velocity()
        t3 = clock()

        np.copyto(self._velocity_work, s.velocity)
        self.counters.collisions += collide_and_compress(
            s.position, s.velocity, s.kind, s.normal, nb.start, nb.neighbours, nb.re, nb.n0,
            nb.period, m.collision_distance * self.kernel.d0, m.restitution, m.wall_rule,
            m.density, m.sound_speed, self.listed, self._velocity_work, s.number_density,
            s.pressure)
        self._swap_velocity()
        t4 = clock()

        np.copyto(self._position_work, s.position)  # particles that are not fluid keep x*, u*
        np.copyto(self._velocity_work, s.velocity)
        correct(s.position, s.velocity, s.pressure, s.normal, nb.start, nb.neighbours, nb.re,
                nb.n0, nb.period, self.form, m.along_wall_normals, m.density, dt, self.fluid,
                self._position_work, self._velocity_work)
        self._swap_position()
        self._swap_velocity()
        t5 = clock()

        self.counters.steps += 1
        self.counters.pair_visits += self.neighbour_list.pair_count * self.passes_per_step
        self.time += dt
        self.last_dt = dt
        changed = False
        for boundary in self.boundaries:
            changed |= bool(boundary.apply(self))
        if changed:
            self._rebuild()
        t6 = clock()
        for name, seconds_spent in zip(PHASES, (t1 - t0 + t6 - t5, t2 - t1, t3 - t2, t4 - t3,
                                                t5 - t4)):
            seconds[name] += seconds_spent
        return dt

    # --- checkpoints (``io.checkpoint`` composes the sections) -----------------------------

    def checkpoint_state(self) -> dict:
        """The stepper's section: time, counters and the list's reference positions."""
        return stepper_section(self, self.neighbour_list.reference)

    def restore(self, state: dict, section: dict) -> None:
        """Continue from the ``state`` and ``stepper`` sections of a checkpoint of the same
        case (either backend's)."""
        self.state = ParticleState.from_checkpoint(state)
        # The list is rebuilt from the positions it was built from, in the stored particle
        # order: the same list, so the run continues bit for bit.
        kind = self.state.kind
        # Removed particles were fluid when the list was built (a rebuild drops them).
        moving = (kind == Kind.FLUID) | (kind == Kind.INLET) | (kind == Kind.REMOVED)
        self.neighbour_list.build(np.ascontiguousarray(section["list_reference"]),
                                  moving=moving, kind=kind)
        self.fluid = np.flatnonzero(kind == Kind.FLUID)
        self.listed = np.flatnonzero(self.neighbour_list.active)
        self._allocate()
        self._rebuilt = True
        restore_stepper_section(self, section)

    @property
    def passes_per_step(self) -> int:
        """Neighbour-list passes per step: the rheology's, collision+density, pressure."""
        return 2 + self.rheology.neighbour_passes

    def _swap_position(self) -> None:
        self.state.position, self._position_work = self._position_work, self.state.position

    def _swap_velocity(self) -> None:
        self.state.velocity, self._velocity_work = self._velocity_work, self.state.velocity


def stepper_section(stepper, list_reference: np.ndarray) -> dict:
    """A stepper's checkpoint section (either backend): time, counters, the positions the
    neighbour list was built from and how many builds there were."""
    c = stepper.counters
    return {"time": np.array(stepper.time),
            "counters": np.array([c.steps, c.pair_visits, c.collisions, c.removed_outside],
                                 dtype=np.int64),
            "list_reference": list_reference,  # a rebuild replaces it, never changes it
            "list_builds": np.array(stepper.neighbour_list.builds)}


def restore_stepper_section(stepper, section: dict) -> None:
    """Take back what ``stepper_section`` wrote, except the list, which each backend
    rebuilds from ``list_reference`` itself."""
    stepper.time = float(section["time"])
    steps, pairs, collisions, removed = (int(v) for v in section["counters"])
    stepper.counters = StepCounters(steps, pairs, collisions, removed)
    stepper.neighbour_list.builds = int(section["list_builds"])
