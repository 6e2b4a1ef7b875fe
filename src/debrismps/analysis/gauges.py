"""Gauge stations and velocity profiles across the flow (bed-aligned frame).

A station at x looks at the fluid particles with |x_p - x| < d0 (a window two particles long,
the full width). There:
* the flow depth is the volume of those particles over the window's plan area,
  h = N d0^3 / (2 d0 W), which does not depend on a free-surface detection;
* the depth-averaged velocity is the mean u_x of those particles;
* the velocity profile u_x(z) is their mean u_x in layers one d0 thick (z = 0 is the nominal
  bed), and the free-surface level is the highest particle centre plus d0/2.
"""

from __future__ import annotations

import numpy as np

from ..kinds import Kind
from ..state import ParticleState


def _window(state: ParticleState, x: float, d0: float) -> np.ndarray:
    return (state.kind == Kind.FLUID) & (np.abs(state.position[:, 0] - x) < d0)


def gauge_reading(state: ParticleState, x: float, d0: float, width: float) -> tuple[float, float]:
    """(depth [m], depth-averaged velocity [m/s]) at station x; (0, NaN) if it is dry."""
    inside = _window(state, x, d0)
    count = int(inside.sum())
    if count == 0:
        return 0.0, float("nan")
    return count * d0**3 / (2 * d0 * width), float(state.velocity[inside, 0].mean())


def velocity_profile(state: ParticleState, x: float, d0: float, max_depth: float):
    """(layer centres z, mean u_x per layer (NaN if empty), particles per layer, surface z)."""
    inside = _window(state, x, d0)
    edges = np.arange(0.0, max_depth + d0, d0)
    z = state.position[inside, 2]
    index = np.clip(np.floor(z / d0).astype(int), 0, len(edges) - 2)
    count = np.bincount(index, minlength=len(edges) - 1)
    total = np.bincount(index, weights=state.velocity[inside, 0], minlength=len(edges) - 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(count > 0, total / np.maximum(count, 1), np.nan)
    surface = float(z.max() + 0.5 * d0) if z.size else 0.0
    return 0.5 * (edges[1:] + edges[:-1]), mean, count, surface
