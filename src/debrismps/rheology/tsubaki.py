"""The Tsubaki et al. (1982) stony-debris-flow law (the paper's Eq. 2, METHOD §4).

    tau = (pi/6) beta^2 k_M sigma d_m^2 [(C/C*)^2 / (1 - C/C*)] (du/dz)^2 A = K0 (du/dz)^2 A

evaluated at every fluid and no-slip wall particle from its own shear rate g = du_x/dz (the
bed-normal gradient of the downslope velocity), with the sign of the shear kept:
tau_xz = tau_zx = K0 A_xz |g| g, tau_xx = K0 A_xx g^2, tau_zz = K0 A_zz g^2, every y
component 0 (the law is written for the x-z plane). The acceleration is (1/rho) div(tau) plus a
background Newtonian viscosity nu_w for what the law leaves out.

How the divergence of the shear stress is discretised (``shear``):

* ``"viscosity"`` (default): tau_xz = mu_eff g with mu_eff = K0 |A_xz| |g|, and the shear part of
  div(tau) is the compact MPS Laplacian with a variable viscosity, div(nu grad u); the normal
  stresses go through the MPS tensor divergence. The compact Laplacian couples neighbouring
  particle layers directly.
* ``"tensor"``: the whole tau goes through the tensor divergence, as the paper writes it. The
  chain "velocity gradient, then divergence" cannot see a velocity that alternates from one
  particle layer to the next, so such modes are not damped; in the uniform-flow case they grow
  until the run fails (docs/tsubaki.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from ..kinds import FLUID, WALL_NOSLIP, WALL_SLIP
from ..operators.kernel import DIMENSIONS
from ..operators.pair import weighted_pair
from ..operators.shear_rate import shear_rate
from ..operators.wall_rules import neighbour_stress, neighbour_velocity
from ..state import ParticleState
from .base import Neighbourhood, Rheology

PRESETS = ("coulomb", "collision-angle", "shear-only", "custom")
SHEAR_FORMS = ("viscosity", "tensor")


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


@njit(inline="always", cache=True)
def is_stressed_at(kind, start, neighbours, i):
    """Whether particle i needs a stress: fluid, or a no-slip wall particle with a fluid
    particle in its neighbour list (the list holds every pair the step can bring within re)."""
    if kind[i] == FLUID:
        return True
    if kind[i] == WALL_NOSLIP:
        for k in range(start[i], start[i + 1]):
            if kind[neighbours[k]] == FLUID:
                return True
    return False


@njit(parallel=True, cache=True)
def stressed_particles(kind, start, neighbours):
    """The particles that need a stress (``is_stressed_at``)."""
    n = kind.shape[0]
    keep = np.zeros(n, dtype=np.bool_)
    for i in prange(n):
        keep[i] = is_stressed_at(kind, start, neighbours, i)
    return np.flatnonzero(keep)


@njit(inline="always", fastmath=True, cache=True)
def stress_at(rate, kind, k0, a_xz, a_xx, a_zz, gamma_dot_max, include_shear, density,
              background, stress, viscosity, i):
    """Write particle i's stress and kinematic viscosity nu = K0 |A_xz| |g| / rho + nu_w from
    its shear rate; returns (1 if the cap was used else 0, |g| if i is fluid else 0)."""
    g = rate[i]
    capped = 0
    if abs(g) > gamma_dot_max:
        g = gamma_dot_max if g > 0 else -gamma_dot_max
        capped = 1
    t_xz, t_xx, t_zz = tsubaki_stress(g, k0, a_xz, a_xx, a_zz)
    stress[i, 0, 0] = t_xx
    stress[i, 2, 2] = t_zz
    if include_shear:
        stress[i, 0, 2] = t_xz
        stress[i, 2, 0] = t_xz
    viscosity[i] = k0 * abs(a_xz) * abs(g) / density + background
    return capped, (abs(g) if kind[i] == FLUID else 0.0)


@njit(parallel=True, fastmath=True, cache=True)
def stress_from_shear(rate, kind, k0, a_xz, a_xx, a_zz, gamma_dot_max, include_shear, density,
                      background, targets, stress, viscosity):
    """Stress and kinematic viscosity (``stress_at``) of the particles ``targets`` from their
    shear rate; returns (cap uses, largest |g| of a fluid particle).

    Without ``include_shear`` tau_xz is left out of ``stress``: it then acts through
    ``viscosity`` in the compact Laplacian.
    """
    n = targets.shape[0]
    capped = np.zeros(n, dtype=np.int64)
    fluid_rate = np.zeros(n)
    for t in prange(n):
        capped[t], fluid_rate[t] = stress_at(rate, kind, k0, a_xz, a_xx, a_zz, gamma_dot_max,
                                             include_shear, density, background, stress,
                                             viscosity, targets[t])
    return capped.sum(), (fluid_rate.max() if n > 0 else 0.0)


@njit(inline="always", fastmath=True, cache=True)
def stress_pair(stress, kind, normal, i, j, dx, dy, dz, sign, own_xx, own_xz, own_zz):
    """(tau_ij . r_ij) for one pair; tau_ij = tau_j + sign tau_i, with y components zero
    except where a slip wall mirrors the stress. ``own_*`` are tau_i's components."""
    if kind[j] == WALL_SLIP:
        out0 = 0.0
        out1 = 0.0
        out2 = 0.0
        for b in range(3):
            d = dx if b == 0 else (dy if b == 1 else dz)
            out0 += (neighbour_stress(stress, kind, normal, i, j, 0, b) + sign * stress[i, 0, b]) * d
            out1 += (neighbour_stress(stress, kind, normal, i, j, 1, b) + sign * stress[i, 1, b]) * d
            out2 += (neighbour_stress(stress, kind, normal, i, j, 2, b) + sign * stress[i, 2, b]) * d
        return out0, out1, out2
    t_xx = stress[j, 0, 0] + sign * own_xx
    t_xz = stress[j, 0, 2] + sign * own_xz
    t_zz = stress[j, 2, 2] + sign * own_zz
    return t_xx * dx + t_xz * dz, 0.0, t_xz * dx + t_zz * dz


@njit(inline="always", fastmath=True, cache=True)
def tsubaki_acceleration_at(position, velocity, kind, normal, start, neighbours, re, period,
                            stress, form_sign, viscosity, divergence_scale, laplacian_scale, i):
    """divergence_scale div(tau)_i + laplacian_scale div(nu grad u)_i at particle i, in one
    neighbour loop: the MPS tensor divergence and the compact variable-viscosity Laplacian
    (nu_ij: mean of two fluid particles, the fluid particle's own against a wall)."""
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    v0 = 0.0
    v1 = 0.0
    v2 = 0.0
    own_xx = stress[i, 0, 0]
    own_xz = stress[i, 0, 2]
    own_zz = stress[i, 2, 2]
    own_nu = viscosity[i]
    u0 = velocity[i, 0]
    u1 = velocity[i, 1]
    u2 = velocity[i, 2]
    for k in range(start[i], start[i + 1]):
        j = neighbours[k]
        dx, dy, dz, r2, w = weighted_pair(position, i, j, period, re)
        if r2 == 0.0:  # coincident: no direction (never in a sane run)
            continue
        c0, c1, c2 = stress_pair(stress, kind, normal, i, j, dx, dy, dz, form_sign,
                                 own_xx, own_xz, own_zz)
        f = w / r2
        s0 += f * c0
        s1 += f * c1
        s2 += f * c2
        nu = 0.5 * (own_nu + viscosity[j]) if kind[j] == FLUID else own_nu
        ux, uy, uz = neighbour_velocity(velocity, kind, normal, i, j)
        v0 += nu * (ux - u0) * w
        v1 += nu * (uy - u1) * w
        v2 += nu * (uz - u2) * w
    return (divergence_scale * s0 + laplacian_scale * v0,
            divergence_scale * s1 + laplacian_scale * v1,
            divergence_scale * s2 + laplacian_scale * v2)


@njit(parallel=True, fastmath=True, cache=True)
def add_tsubaki_acceleration(position, velocity, kind, normal, start, neighbours, re, n0, lam,
                             period, stress, form_sign, inverse_density, viscosity, targets, out):
    """out_i += (1/rho) div(tau)_i + div(nu grad u)_i for the particles ``targets``
    (``tsubaki_acceleration_at``)."""
    divergence_scale = inverse_density * DIMENSIONS / n0
    laplacian_scale = 2.0 * DIMENSIONS / (lam * n0)
    for t in prange(targets.shape[0]):
        i = targets[t]
        a0, a1, a2 = tsubaki_acceleration_at(position, velocity, kind, normal, start,
                                             neighbours, re, period, stress, form_sign,
                                             viscosity, divergence_scale, laplacian_scale, i)
        out[i, 0] += a0
        out[i, 1] += a1
        out[i, 2] += a2


@dataclass(frozen=True)
class TsubakiParameters:
    k0: float  # Pa s^2
    a_xz: float
    a_xx: float
    a_zz: float
    density: float  # bulk density that divides div(tau), kg/m^3
    background_viscosity: float = 1e-6  # m^2/s
    form: int = 0  # tensor-divergence pair form: 0 tau_j - tau_i, 1 tau_j + tau_i
    gamma_dot_max: float = math.inf  # 1/s
    shear: str = "viscosity"  # see the module docstring


class Tsubaki(Rheology):
    name = "tsubaki"

    def __init__(self, parameters: TsubakiParameters):
        if parameters.shear not in SHEAR_FORMS:
            raise ValueError(f"shear = {parameters.shear!r}; choose from {SHEAR_FORMS}")
        self.parameters = parameters
        self.capped_total = 0
        self.max_shear_rate = 0.0
        self._size = -1

    def _allocate(self, state: ParticleState, nb: Neighbourhood) -> None:
        n = state.size
        self._rate = np.zeros(n)
        self._stress = np.zeros((n, 3, 3))
        self._viscosity = np.full(n, self.parameters.background_viscosity)
        self._stressed = stressed_particles(state.kind, nb.start, nb.neighbours)
        self._size = n

    def add_acceleration(self, state: ParticleState, neighbourhood: Neighbourhood,
                         acceleration: np.ndarray) -> None:
        p = self.parameters
        nb = neighbourhood
        if nb.rebuilt or self._size != state.size:
            self._allocate(state, nb)  # the particles were reordered: start from clean arrays
        shear_rate(state.position, state.velocity, state.kind, state.normal, nb.start,
                   nb.neighbours, nb.re, nb.n0, nb.period, self._stressed, self._rate)
        tensor = p.shear == "tensor"
        capped, self.max_shear_rate = stress_from_shear(
            self._rate, state.kind, p.k0, p.a_xz, p.a_xx, p.a_zz, p.gamma_dot_max, tensor,
            p.density, 0.0 if tensor else p.background_viscosity, self._stressed,
            self._stress, self._viscosity)
        if tensor:
            self._viscosity[:] = p.background_viscosity
        self.capped_total += int(capped)
        add_tsubaki_acceleration(state.position, state.velocity, state.kind, state.normal,
                                 nb.start, nb.neighbours, nb.re, nb.n0, nb.lam, nb.period,
                                 self._stress, -1.0 if p.form == 0 else 1.0, 1.0 / p.density,
                                 self._viscosity, nb.fluid, acceleration)

    def effective_viscosity(self, shear_rate: float) -> float:
        """nu_eff = K0 |A_xz| |du/dz| / rho, m^2/s."""
        p = self.parameters
        return p.k0 * abs(p.a_xz) * shear_rate / p.density

    def max_kinematic_viscosity(self) -> float:
        return self.effective_viscosity(self.max_shear_rate) + self.parameters.background_viscosity

    @property
    def neighbour_passes(self) -> int:
        return 2  # shear rate; stress divergence fused with the viscous term

    def checkpoint_state(self) -> dict:
        return {"capped_total": self.capped_total, "max_shear_rate": self.max_shear_rate}

    def restore_state(self, data: dict) -> None:
        self.capped_total = int(data["capped_total"])
        self.max_shear_rate = float(data["max_shear_rate"])
        self._size = -1

    def report(self) -> dict:
        p = self.parameters
        return {"law": self.name, "shear": p.shear, "K0": p.k0, "A_xz": p.a_xz, "A_xx": p.a_xx,
                "A_zz": p.a_zz, "density": p.density,
                "background_viscosity": p.background_viscosity,
                "gamma_dot_max": None if math.isinf(p.gamma_dot_max) else p.gamma_dot_max,
                "gamma_dot_capped": self.capped_total,
                "max_shear_rate_last_step": self.max_shear_rate}
