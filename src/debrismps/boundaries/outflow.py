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
        state = stepper.state
        past = (state.kind == Kind.FLUID) & (state.position[:, 0] > self.x_end)
        count = int(np.count_nonzero(past))
        if count:
            state.kind[past] = Kind.REMOVED
            self.removed += count
        return count > 0
