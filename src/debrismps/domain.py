"""The computational box: its bounds and which axes are periodic."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Domain:
    """Axis-aligned box ``[lower, upper)``.

    On a periodic axis particles are wrapped back into the box and interact through the
    minimum image. On a non-periodic axis a particle that leaves the box is removed (and
    counted): the box is the region where the simulation is meaningful.
    """

    lower: tuple[float, float, float]
    upper: tuple[float, float, float]
    periodic: tuple[bool, bool, bool] = (False, False, False)

    @property
    def length(self) -> np.ndarray:
        return np.asarray(self.upper) - np.asarray(self.lower)

    @property
    def period(self) -> np.ndarray:
        """Per-axis period for the kernels, 0 on non-periodic axes."""
        return np.where(self.periodic, self.length, 0.0).astype(np.float64)

    def wrap(self, position: np.ndarray) -> None:
        """Move particles on periodic axes back into the box, in place."""
        lower = np.asarray(self.lower)
        for axis in range(3):
            if self.periodic[axis]:
                span = self.upper[axis] - self.lower[axis]
                position[:, axis] = lower[axis] + np.mod(position[:, axis] - lower[axis], span)

    def outside(self, position: np.ndarray) -> np.ndarray:
        """Mask of particles outside the box along a non-periodic axis."""
        mask = np.zeros(position.shape[0], dtype=bool)
        for axis in range(3):
            if not self.periodic[axis]:
                mask |= position[:, axis] < self.lower[axis]
                mask |= position[:, axis] >= self.upper[axis]
        return mask
