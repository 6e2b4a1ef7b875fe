"""When a callback or an output writer acts: schedules after Oceananigans' ``TimeInterval``,
``SpecifiedTimes`` and ``IterationInterval``.

A schedule answers three questions of the time loop: is it due now (``due``), when is it due
next (``next_time``, which the loop clips the time step to land on), and what it should do
after firing (``fired``). ``start`` puts a schedule where an uninterrupted run would have it at
a given time, so a resumed run acts at the very same times: the actuation times are made by
the same repeated additions, hence the same floats.
"""

from __future__ import annotations

import math
from typing import Protocol

# A time within this of an actuation time counts as on it: a step clipped to land on t_k ends
# at t_k up to the rounding of t + (t_k - t), far below this and far below any time step.
TIME_TOLERANCE = 1e-12


class Schedule(Protocol):
    final: bool  # whether the loop's final round fires it (an output's last state)

    def start(self, time: float, steps: int) -> None: ...

    def due(self, time: float, steps: int) -> bool: ...

    def fired(self, time: float, steps: int) -> None: ...

    def next_time(self) -> float: ...


class TimeInterval:
    """Due at t = 0, interval, 2 interval, ...; fired once more at the end of a run."""

    final = True

    def __init__(self, interval: float):
        if not interval > 0:
            raise ValueError(f"a time interval must be positive, not {interval!r}")
        self.interval = float(interval)
        self._next = 0.0

    def start(self, time: float, steps: int) -> None:
        self._next = 0.0
        if time > 0:
            self.fired(time, steps)

    def due(self, time: float, steps: int) -> bool:
        return time >= self._next - TIME_TOLERANCE

    def fired(self, time: float, steps: int) -> None:
        while self._next <= time + TIME_TOLERANCE:
            self._next += self.interval

    def next_time(self) -> float:
        return self._next


class SpecifiedTimes:
    """Due at each of the given times (t = 0 included if listed); not in the final round."""

    final = False

    def __init__(self, times):
        self.times = sorted({float(t) for t in times})
        self._pending = list(self.times)

    def start(self, time: float, steps: int) -> None:
        self._pending = [t for t in self.times if t > time + TIME_TOLERANCE or t == time == 0]

    def due(self, time: float, steps: int) -> bool:
        return bool(self._pending) and time >= self._pending[0] - TIME_TOLERANCE

    def fired(self, time: float, steps: int) -> None:
        while self._pending and self._pending[0] <= time + TIME_TOLERANCE:
            self._pending.pop(0)

    def next_time(self) -> float:
        return self._pending[0] if self._pending else math.inf


class IterationInterval:
    """Due at every ``steps``-th step (1: every step), step 0 included; takes no part in the
    landing of the time step."""

    final = True

    def __init__(self, steps: int = 1):
        if steps < 1:
            raise ValueError(f"an iteration interval must be at least 1, not {steps!r}")
        self.steps = int(steps)

    def start(self, time: float, steps: int) -> None:
        pass

    def due(self, time: float, steps: int) -> bool:
        return steps % self.steps == 0

    def fired(self, time: float, steps: int) -> None:
        pass

    def next_time(self) -> float:
        return math.inf
