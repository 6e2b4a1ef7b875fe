"""The Tsubaki et al. (1982) stony-debris-flow law (the paper's Eq. 2, METHOD §4).

    tau = (pi/6) beta^2 k_M sigma d_m^2 [(C/C*)^2 / (1 - C/C*)] (du/dz)^2 A = K0 (du/dz)^2 A

evaluated at every fluid and no-slip wall particle from its own shear rate du_x/dz (the
bed-normal gradient of the downslope velocity), with the sign of the shear kept:
tau_xz = tau_zx = K0 A_xz |g| g, tau_xx = K0 A_xx g^2, tau_zz = K0 A_zz g^2, every y
component 0. Its divergence (MPS tensor divergence) divided by the bulk density is the
acceleration; a background Newtonian viscosity covers what the law leaves out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from ..kinds import FLUID, WALL_NOSLIP
from ..operators.divergence import add_divergence_acceleration
from ..operators.laplacian import add_viscous_acceleration
from ..operators.velocity_gradient import velocity_gradient
from ..state import ParticleState
from .base import Neighbourhood, Rheology

PRESETS = ("coulomb", "collision-angle", "shear-only", "custom")


def tensor_coefficients(preset: str, mu: float,
                        custom: tuple[float, float, float] | None = None) -> tuple[float, float, float]:
    """(A_xz, A_xx, A_zz) of a preset (METHOD §4; the paper does not print A)."""
    if preset == "coulomb":
        return 1.0, -1.0 / mu, -1.0 / mu
    if preset == "collision-angle":
        alpha = math.atan(mu)
        return math.sin(alpha), -math.cos(alpha), -math.cos(alpha)
    if preset == "shear-only":
        return 1.0, 0.0, 0.0
    if preset == "custom":
        if custom is None:
            raise ValueError("the custom preset needs A_custom = [A_xz, A_xx, A_zz]")
        return tuple(float(a) for a in custom)
    raise ValueError(f"unknown A preset {preset!r}; choose from {', '.join(PRESETS)}")


def concentration_factor(c: float, c_star: float) -> float:
    """f(C) = (C/C*)^2 / (1 - C/C*)."""
    ratio = c / c_star
    return ratio**2 / (1.0 - ratio)


def stress_coefficient(beta: float, k_m: float, sigma: float, d_m: float, c: float,
                       c_star: float) -> float:
    """K0 = (pi/6) beta^2 k_M sigma d_m^2 f(C), Pa s^2."""
    return math.pi / 6.0 * beta**2 * k_m * sigma * d_m**2 * concentration_factor(c, c_star)


@njit(inline="always", fastmath=True, cache=True)
def tsubaki_stress(gamma_dot, k0, a_xz, a_xx, a_zz):
    """(tau_xz, tau_xx, tau_zz) for a signed shear rate gamma_dot = du_x/dz."""
    g2 = gamma_dot * gamma_dot
    return k0 * a_xz * abs(gamma_dot) * gamma_dot, k0 * a_xx * g2, k0 * a_zz * g2


@njit(parallel=True, fastmath=True, cache=True)
def stress_from_shear(grad_u, kind, k0, a_xz, a_xx, a_zz, gamma_dot_max, stress):
    """Fill ``stress`` for fluid and no-slip wall particles; returns (cap uses, max |g| fluid)."""
    n = kind.shape[0]
    capped = np.zeros(n, dtype=np.int64)
    fluid_rate = np.zeros(n)
    for i in prange(n):
        for a in range(3):
            for b in range(3):
                stress[i, a, b] = 0.0
        if kind[i] != FLUID and kind[i] != WALL_NOSLIP:
            continue
        g = grad_u[i, 0, 2]
        if abs(g) > gamma_dot_max:
            g = gamma_dot_max if g > 0 else -gamma_dot_max
            capped[i] = 1
        t_xz, t_xx, t_zz = tsubaki_stress(g, k0, a_xz, a_xx, a_zz)
        stress[i, 0, 2] = t_xz
        stress[i, 2, 0] = t_xz
        stress[i, 0, 0] = t_xx
        stress[i, 2, 2] = t_zz
        if kind[i] == FLUID:
            fluid_rate[i] = abs(g)
    return capped.sum(), (fluid_rate.max() if n > 0 else 0.0)


@dataclass(frozen=True)
class TsubakiParameters:
    k0: float  # Pa s^2
    a_xz: float
    a_xx: float
    a_zz: float
    density: float  # bulk density that divides div(tau), kg/m^3
    background_viscosity: float = 1e-6  # m^2/s
    form: int = 0  # tensor-divergence pair form (operators.divergence.FORMS)
    gamma_dot_max: float = math.inf  # 1/s


class Tsubaki(Rheology):
    name = "tsubaki"

    def __init__(self, parameters: TsubakiParameters):
        self.parameters = parameters
        self.capped_total = 0
        self.max_shear_rate = 0.0
        self._grad_u = np.zeros((0, 3, 3))
        self._stress = np.zeros((0, 3, 3))

    def add_acceleration(self, state: ParticleState, neighbourhood: Neighbourhood,
                         acceleration: np.ndarray) -> None:
        p = self.parameters
        nb = neighbourhood
        if self._grad_u.shape[0] != state.size:
            self._grad_u = np.empty((state.size, 3, 3))
            self._stress = np.empty((state.size, 3, 3))
        velocity_gradient(state.position, state.velocity, state.kind, state.normal, nb.start,
                          nb.neighbours, nb.re, nb.n0, nb.period, self._grad_u)
        capped, self.max_shear_rate = stress_from_shear(self._grad_u, state.kind, p.k0, p.a_xz,
                                                        p.a_xx, p.a_zz, p.gamma_dot_max,
                                                        self._stress)
        self.capped_total += int(capped)
        add_divergence_acceleration(state.position, self._stress, state.kind, state.normal,
                                    nb.start, nb.neighbours, nb.re, nb.n0, nb.period, p.form,
                                    1.0 / p.density, nb.fluid, acceleration)
        if p.background_viscosity > 0.0:
            add_viscous_acceleration(state.position, state.velocity, state.kind, state.normal,
                                     nb.start, nb.neighbours, nb.re, nb.n0, nb.lam, nb.period,
                                     p.background_viscosity, nb.fluid, acceleration)

    def effective_viscosity(self, shear_rate: float) -> float:
        """nu_eff = K0 |A_xz| |du/dz| / rho, m^2/s."""
        p = self.parameters
        return p.k0 * abs(p.a_xz) * shear_rate / p.density

    def max_kinematic_viscosity(self) -> float:
        return self.effective_viscosity(self.max_shear_rate) + self.parameters.background_viscosity

    @property
    def neighbour_passes(self) -> int:
        # velocity gradient, stress divergence and, if any, the background viscosity
        return 2 + (1 if self.parameters.background_viscosity > 0 else 0)

    def report(self) -> dict:
        p = self.parameters
        return {"law": self.name, "K0": p.k0, "A_xz": p.a_xz, "A_xx": p.a_xx, "A_zz": p.a_zz,
                "density": p.density, "background_viscosity": p.background_viscosity,
                "gamma_dot_max": None if math.isinf(p.gamma_dot_max) else p.gamma_dot_max,
                "gamma_dot_capped": self.capped_total,
                "max_shear_rate_last_step": self.max_shear_rate}
