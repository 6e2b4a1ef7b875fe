"""Outflow: fluid particles past the downstream end are removed and counted."""

from __future__ import annotations

import numpy as np

from ..kinds import Kind


class Outflow:
    def __init__(self, x_end: float):
        self.x_end = x_end
        self.removed = 0

    def checkpoint_state(self) -> dict:
        return {"removed": self.removed}

    def restore_state(self, data: dict) -> None:
        self.removed = int(data["removed"])

    def apply(self, stepper) -> bool:
        """Retire the fluid particles past ``x_end``; returns False: no rebuild is needed
        (``ExplicitMPS.retire``), which at a steady outflow would otherwise come every few
        steps."""
        state = stepper.state
        past = np.flatnonzero((state.kind == Kind.FLUID) & (state.position[:, 0] > self.x_end))
        if past.size:
            stepper.retire(past)
            self.removed += int(past.size)
        return False
