"""Live progress of a run: simulated time, steps/s, ETA and particle counts.

On a terminal it is a rich progress bar; elsewhere (CI logs, pipes) a plain line every few
seconds, so a log shows a long run is alive without filling up.
"""

from __future__ import annotations

import sys
import time

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn


class ProgressDisplay:
    def __init__(self, stop_time: float, label: str = "run", enabled: bool = True,
                 plain_every_s: float = 10.0):
        self.stop_time = stop_time
        self.label = label
        self.enabled = enabled
        self.console = Console(stderr=True)
        self.plain_every_s = plain_every_s
        self._started = time.perf_counter()
        self._origin = None  # (sim_time, steps) at the first update: a resumed run starts late
        self._last = 0.0
        self._progress = None
        if enabled and self.console.is_terminal:
            self._progress = Progress(
                TextColumn("[bold]{task.description}"), BarColumn(),
                TextColumn("{task.fields[status]}"), console=self.console, transient=False)
            self._task = self._progress.add_task(label, total=stop_time, status="")
            self._progress.start()

    def line(self, sim_time: float, steps: int, counts: dict) -> str:
        self._mark_origin(sim_time, steps)
        elapsed = time.perf_counter() - self._started
        done_time, done_steps = sim_time - self._origin[0], steps - self._origin[1]
        rate = done_steps / elapsed if elapsed > 0 else 0.0
        remaining = ((self.stop_time - sim_time) * elapsed / done_time if done_time > 0
                     else float("nan"))
        eta = f"{remaining:6.0f} s" if remaining == remaining else "   ?"
        particles = " ".join(f"{k}={v}" for k, v in counts.items() if v)
        return (f"t={sim_time:.4f}/{self.stop_time:g} s  {steps} steps  {rate:.1f} steps/s  "
                f"ETA {eta}  {particles}")

    def _mark_origin(self, sim_time: float, steps: int) -> None:
        """Rates and the ETA count from the first update, not from t = 0."""
        if self._origin is None:
            self._origin = (sim_time, steps)
            self._started = time.perf_counter()

    def update(self, sim_time: float, steps: int, counts_fn, force: bool = False) -> None:
        self._mark_origin(sim_time, steps)
        if not self.enabled:
            return
        now = time.perf_counter()
        if self._progress is not None:
            if force or now - self._last > 0.25:
                self._last = now
                self._progress.update(self._task, completed=min(sim_time, self.stop_time),
                                      status=self.line(sim_time, steps, counts_fn()))
        elif force or now - self._last > self.plain_every_s:
            self._last = now
            print(f"[{self.label}] " + self.line(sim_time, steps, counts_fn()), file=sys.stderr,
                  flush=True)

    def close(self) -> None:
        if self._progress is not None:
            self._progress.stop()
