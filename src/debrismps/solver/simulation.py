"""A simulation: a stepper, a stop time and scheduled actions (output writers, callbacks).

Modelled on Oceananigans' ``Simulation``: the loop advances the stepper, fires each scheduled
action when its interval has passed, watches the state's health and always ends with a final
round of output, whether the run completed, failed or was interrupted.

Ctrl-C (SIGINT) and SIGTERM only ask the loop to stop: it stops after the step in progress, so
the final checkpoint holds a whole step and a resumed run continues bit for bit. A second
signal stops at once; the state may then be half a step old, and no final output is written
from it (the last regular checkpoint stays the newest).
"""

from __future__ import annotations

import math
import signal
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..kinds import Kind
from ..progress import ProgressDisplay
from .stepper import ExplicitMPS


class SimulationFailure(RuntimeError):
    """The state became unphysical; the message names the step, time and particles."""


class Interrupted(Exception):
    """Raised to stop the loop at a signal (SIGINT, SIGTERM)."""


STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StopRequest:
    """Signal handler: the first signal asks for a stop, a second one stops at once."""

    def __init__(self):
        self.requested = False

    def __call__(self, signum, frame):
        if self.requested:
            raise Interrupted()
        self.requested = True


@dataclass
class Scheduled:
    interval: float
    action: Callable[["Simulation"], None]
    next_time: float = 0.0
    last_time: float = -math.inf


@dataclass
class Outcome:
    status: str  # completed | failed | interrupted
    message: str = ""
    whole_step: bool = True  # False: stopped inside a step; the state is not fit to write


@dataclass
class Simulation:
    stepper: ExplicitMPS
    stop_time: float
    max_speed: float = math.inf  # a fluid speed above this is a failure, m/s
    max_particles: int = 0  # more fluid particles than this is a failure (0: no bound)
    progress: ProgressDisplay | None = None
    scheduled: list[Scheduled] = field(default_factory=list)
    finalizers: list[Callable[["Simulation", Outcome], None]] = field(default_factory=list)
    wall_time_s: float = 0.0  # of the whole run, earlier segments of a resumed run included
    wall_time_before_s: float = 0.0  # spent by the segments before a resume
    _started: float | None = field(default=None, init=False, repr=False)

    @property
    def time(self) -> float:
        return self.stepper.time

    @property
    def state(self):
        return self.stepper.state

    def every(self, interval: float, action: Callable[["Simulation"], None]) -> None:
        """Call ``action(self)`` now and whenever ``interval`` has passed (0: every step).

        A simulation resumed at time t > 0 starts the schedule where an uninterrupted run
        would have it after t (the times are replayed, so they are the same floats)."""
        next_time = 0.0
        if interval > 0:
            while next_time <= self.time + 1e-12 and self.time > 0:
                next_time += interval
        else:
            next_time = self.time
        self.scheduled.append(Scheduled(interval, action, next_time=next_time))

    def at_times(self, times, action: Callable[["Simulation"], None]) -> None:
        """Call ``action(self)`` at the first step that reaches each of ``times``."""
        pending = sorted(t for t in times if self.time < t <= self.stop_time or t == self.time == 0)

        def fire(sim: "Simulation") -> None:
            while pending and sim.time >= pending[0] * (1 - 1e-9):
                pending.pop(0)
                action(sim)

        self.every(0.0, fire)

    def at_end(self, action: Callable[["Simulation", Outcome], None]) -> None:
        self.finalizers.append(action)

    def _fire(self, final: bool = False) -> None:
        for item in self.scheduled:
            due = self.time >= item.next_time - 1e-12
            if (due or final) and item.last_time != self.time:
                item.action(self)
                item.last_time = self.time
                while item.interval > 0 and item.next_time <= self.time + 1e-12:
                    item.next_time += item.interval

    def _check_health(self) -> None:
        counters = self.stepper.counters
        if counters.removed_outside > self._escaped_before:
            ids, where = self.stepper.escaped
            raise SimulationFailure(
                f"{counters.removed_outside - self._escaped_before} fluid particle(s) left the "
                f"domain through or over a wall at step {counters.steps}, t = {self.time:.6g} s: "
                f"ids {ids[:5].tolist()} at {np.round(where[:3], 4).tolist()}; the walls are too "
                f"thin for the flow or the time step too large (numerics.courant_*)")
        fluid = self.state.count(Kind.FLUID)
        if self.max_particles and fluid > self.max_particles:
            raise SimulationFailure(
                f"{fluid} fluid particles at step {counters.steps}, t = {self.time:.6g} s, more "
                f"than the {self.max_particles} the case can hold: the inflow is out of control")
        max_speed, _ = self.stepper.speed_stats()
        if math.isfinite(max_speed) and max_speed <= self.max_speed:
            return
        s = self.state
        speed = np.linalg.norm(s.velocity, axis=1)
        bad = (s.kind == Kind.FLUID) & ~(np.isfinite(speed) & (speed <= self.max_speed))
        ids = s.id[bad][:5].tolist()
        what = "non-finite velocity" if not math.isfinite(max_speed) else \
            f"fluid speed {max_speed:.3g} m/s above the bound {self.max_speed:.3g} m/s"
        raise SimulationFailure(
            f"{what} at step {self.stepper.counters.steps}, t = {self.time:.6g} s, in "
            f"{int(bad.sum())} particle(s), ids {ids}; reduce the time step (numerics.courant_*) "
            f"or check the case")

    def elapsed_wall_s(self) -> float:
        """Wall time of the run so far, earlier segments of a resumed run included."""
        if self._started is None:
            return self.wall_time_s
        return self.wall_time_before_s + time.perf_counter() - self._started

    def run(self) -> Outcome:
        self._started = time.perf_counter()
        outcome = Outcome("completed", "reached the stop time")
        self._escaped_before = self.stepper.counters.removed_outside
        stop = StopRequest()
        previous = {}
        try:
            for number in STOP_SIGNALS:
                previous[number] = signal.signal(number, stop)
        except ValueError:  # not in the main thread: signals go to the main thread's handlers
            previous = {}
        between_steps = True
        try:
            self._fire()
            while self.time < self.stop_time * (1 - 1e-12) and not stop.requested:
                dt = min(self.stepper.next_dt(), self.stop_time - self.time)
                between_steps = False
                self.stepper.step(dt)
                between_steps = True
                self._check_health()
                self._fire()
                if self.progress is not None:
                    self.progress.update(self.time, self.stepper.counters.steps, self.state.counts)
            if stop.requested:
                raise Interrupted()
        except (KeyboardInterrupt, Interrupted):
            outcome = Outcome("interrupted", f"interrupted at t = {self.time:.6g} s",
                              whole_step=between_steps)
            if not between_steps:
                outcome.message += (" inside a step; the newest checkpoint is the last regular "
                                    "one")
        except SimulationFailure as failure:
            outcome = Outcome("failed", str(failure))
        finally:
            for number, handler in previous.items():
                signal.signal(number, handler)
            self.wall_time_s = self.elapsed_wall_s()
            self._started = None
            if self.progress is not None:
                self.progress.update(self.time, self.stepper.counters.steps, self.state.counts,
                                     force=True)
                self.progress.close()
        if outcome.status != "failed" and outcome.whole_step:
            self._fire(final=True)
        for action in self.finalizers:
            action(self, outcome)
        return outcome

