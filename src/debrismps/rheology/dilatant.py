"""The dilatant family: stony-debris-flow laws whose stress grows with the square of the
bed-normal shear rate g = du_x/dz, written for the x-z plane of a flume (Tsubaki et al. 1982,
Takahashi 1978, Egashira et al. 1997; docs/rheology.md):

    tau_xz = K A_xz |g| g,   tau_xx = K A_xx g^2,   tau_zz = K A_zz g^2,   every y component 0,

with the sign of the shear kept, plus a yield stress proportional to the normal load that the
grain skeleton carries, tau_y = c_y (p - tau_zz) (Egashira's static part; c_y = 0 for the
others), p the particle's pressure floored at 0. A law of the family is how it computes K, A
and c_y from its parameters; the passes below are shared. The acceleration is (1/rho) div(tau)
plus a background Newtonian viscosity nu_w for what the law leaves out.

The law's pass ``shear_rate`` writes each stressed particle's capped g into ``rate`` and its
kinematic viscosity into ``viscosity``:

    nu = K |A_xz| |g| / rho + nu_w + (c_y / rho) (p - tau_zz) (1 - exp(-m |g|)) / |g|

(the yield part regularised as Papanastasiou's, ``yield_regularisation``). How the divergence
of the shear stress is discretised (``shear``):

* ``"viscosity"`` (default): tau_xz acts through nu, and the shear part of div(tau) is the
  compact MPS Laplacian with a variable viscosity, div(nu grad u); the normal stresses go
  through the MPS tensor divergence. The compact Laplacian couples neighbouring particle
  layers directly.
* ``"tensor"``: the whole tau goes through the tensor divergence, as the paper writes it (the
  yield part still acts through nu). The chain "velocity gradient, then divergence" cannot
  see a velocity that alternates from one particle layer to the next, so such modes are not
  damped; in the uniform-flow case they grow until the run fails (docs/tsubaki.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numba import njit
from pydantic import Field, model_validator

from ..fastmath import FAST_MATH
from ..kinds import FLUID
from ..operators.divergence import DIVERGENCE_FORMS
from ..operators.kernel import DIMENSIONS
from ..operators.laplacian import NOT_THE_LAWS, pair_viscosity
from ..operators.pair import gradient_pair
from ..operators.shear_rate import shear_rate_at
from ..operators.wall_rules import mirrored_velocity, slip_neighbours_from
from ..sections import Positive, Section
from ..step.declare import ParticleField, ParticlePass
from .base import VariableViscosity
from .shear_rate import STRESSED, capped
from .yield_regularisation import yielded_fraction

SHEAR_FORMS = ("viscosity", "tensor")


def law_coefficients(k0: float, a_xz: float, a_xx: float, a_zz: float, density: float,
                     background: float, include_shear: bool, yield_coefficient: float = 0.0,
                     regularisation: float = 1.0) -> tuple:
    """(c_xx, c_xz, c_zz, c_nu, nu_w, c_y / rho, m): tau_xx = c_xx g^2, tau_xz = c_xz |g| g,
    tau_zz = c_zz g^2, and nu = c_nu |g| + nu_w plus the yield part (``dilatant_viscosity``)
    for a shear rate g.

    Without ``include_shear`` (the ``viscosity`` form) tau_xz acts through nu in the compact
    Laplacian: c_xz = 0 and c_nu = K0 |A_xz| / rho. With it (the ``tensor`` form) tau_xz is in
    the stress and nu is the background viscosity and the yield part alone.
    """
    shear = (k0 * a_xz, 0.0, background) if include_shear \
        else (0.0, k0 * abs(a_xz) / density, background)
    return (k0 * a_xx, shear[0], k0 * a_zz, shear[1], shear[2], yield_coefficient / density,
            regularisation)


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def stress_components(g, coefficients):
    """(tau_xx, tau_xz, tau_zz) at shear rate g (``law_coefficients``); tau_zx = tau_xz, every
    y component 0."""
    g2 = g * g
    return coefficients[0] * g2, coefficients[1] * abs(g) * g, coefficients[2] * g2


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def dilatant_viscosity(g, pressure, coefficients):
    """nu at shear rate g and pressure p (the module docstring), m^2/s."""
    m = coefficients[6]
    load = max(pressure, 0.0) - coefficients[2] * g * g  # p - tau_zz
    return coefficients[3] * abs(g) + coefficients[4] \
        + coefficients[5] * load * m * yielded_fraction(m * abs(g))


@njit(fastmath=FAST_MATH, cache=True)  # called, not inlined: the parallel loop compiles faster
def dilatant_rate_at(neighbourhood, velocity, pressure, rate_scale, gamma_dot_max,
                     coefficients, rate, viscosity, i):
    """Write particle i's shear rate du_x/dz, limited to +-gamma_dot_max, into ``rate`` and,
    if i is fluid, its viscosity into ``viscosity`` (a stressed wall particle keeps
    ``NOT_THE_LAWS``: its fluid neighbours take their own viscosity against it); returns (1 if
    the cap was used else 0, nu_i if i is fluid else 0)."""
    g, used = capped(shear_rate_at(neighbourhood, velocity, rate_scale, i), gamma_dot_max)
    rate[i] = g
    kind = neighbourhood[1]
    nu = dilatant_viscosity(g, pressure[i], coefficients) if kind[i] == FLUID else NOT_THE_LAWS
    viscosity[i] = nu
    return used, max(nu, 0.0)


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def mirrored_stress_dot(t_xx, t_xz, t_zz, n0, n1, n2, dx, dy, dz):
    """(R tau R) . d with R = I - 2 n n, for tau = [[t_xx, 0, t_xz], [0, 0, 0], [t_xz, 0, t_zz]]:
    the stress a free-slip wall particle with normal n contributes (``wall_rules``)."""
    # (R tau R) d = tau d - 2 n (tau n . d) - 2 (tau n)(n . d) + 4 n (n . d)(n . tau n)
    tn0 = t_xx * n0 + t_xz * n2
    tn2 = t_xz * n0 + t_zz * n2
    tn_d = tn0 * dx + tn2 * dz
    n_d = n0 * dx + n1 * dy + n2 * dz
    n_tn = n0 * tn0 + n2 * tn2
    return (t_xx * dx + t_xz * dz - 2.0 * n0 * tn_d - 2.0 * tn0 * n_d + 4.0 * n0 * n_d * n_tn,
            -2.0 * n1 * tn_d + 4.0 * n1 * n_d * n_tn,
            t_xz * dx + t_zz * dz - 2.0 * n2 * tn_d - 2.0 * tn2 * n_d + 4.0 * n2 * n_d * n_tn)


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def dilatant_sums(neighbourhood, velocity, first, last, rate, viscosity, coefficients,
                  form_sign, mirrored, i):
    """The stress-divergence and Laplacian sums of ``dilatant_acceleration_at`` over
    ``neighbours[first:last]``; with ``mirrored`` they are free-slip wall particles, which
    show i its own stress and velocity mirrored (``wall_rules``) and take its viscosity."""
    position, kind, normal, _, neighbours, re, period = neighbourhood
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    v0 = 0.0
    v1 = 0.0
    v2 = 0.0
    own_xx, own_xz, own_zz = stress_components(rate[i], coefficients)
    own_nu = viscosity[i]
    u0 = velocity[i, 0]
    u1 = velocity[i, 1]
    u2 = velocity[i, 2]
    for k in range(first, last):
        j = neighbours[k]
        dx, dy, dz, _, w, f = gradient_pair(position, i, j, period, re)
        if mirrored:
            c0, c1, c2 = mirrored_stress_dot(own_xx, own_xz, own_zz, normal[j, 0],
                                             normal[j, 1], normal[j, 2], dx, dy, dz)
            nu = own_nu
            ux, uy, uz = mirrored_velocity(velocity, normal, i, j)
        else:
            t_xx, t_xz, t_zz = stress_components(rate[j], coefficients)
            c0 = t_xx * dx + t_xz * dz
            c1 = 0.0
            c2 = t_xz * dx + t_zz * dz
            nu = pair_viscosity(own_nu, viscosity[j])
            ux = velocity[j, 0]
            uy = velocity[j, 1]
            uz = velocity[j, 2]
        s0 += f * (c0 + form_sign * (own_xx * dx + own_xz * dz))
        s1 += f * c1
        s2 += f * (c2 + form_sign * (own_xz * dx + own_zz * dz))
        v0 += nu * (ux - u0) * w
        v1 += nu * (uy - u1) * w
        v2 += nu * (uz - u2) * w
    return s0, s1, s2, v0, v1, v2


@njit(fastmath=FAST_MATH, cache=True)  # called, not inlined: the parallel loop compiles faster
def dilatant_acceleration_at(neighbourhood, velocity, rate, viscosity, coefficients, form_sign,
                             divergence_scale, laplacian_scale, i):
    """divergence_scale div(tau)_i + laplacian_scale div(nu grad u)_i at particle i: the MPS
    tensor divergence with tau_ij = tau_j + form_sign tau_i, and the compact variable-viscosity
    Laplacian (nu_ij: mean of two fluid particles, the fluid particle's own against a wall),
    both in one loop over the neighbours (``dilatant_sums``) and one over the free-slip wall
    neighbours, which the list holds last."""
    _, kind, _, start, neighbours, _, _ = neighbourhood
    first = start[i]
    last = start[i + 1]
    split = slip_neighbours_from(kind, neighbours, first, last)
    a0, a1, a2, b0, b1, b2 = dilatant_sums(neighbourhood, velocity, first, split, rate,
                                           viscosity, coefficients, form_sign, False, i)
    c0, c1, c2, d0, d1, d2 = dilatant_sums(neighbourhood, velocity, split, last, rate,
                                           viscosity, coefficients, form_sign, True, i)
    return (divergence_scale * (a0 + c0) + laplacian_scale * (b0 + d0),
            divergence_scale * (a1 + c1) + laplacian_scale * (b1 + d1),
            divergence_scale * (a2 + c2) + laplacian_scale * (b2 + d2))


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def add_dilatant_acceleration_at(neighbourhood, velocity, rate, viscosity, coefficients,
                                 form_sign, divergence_scale, laplacian_scale, acceleration, i):
    """a_i += (1/rho) div(tau)_i + div(nu grad u)_i (``dilatant_acceleration_at``)."""
    a0, a1, a2 = dilatant_acceleration_at(neighbourhood, velocity, rate, viscosity,
                                          coefficients, form_sign, divergence_scale,
                                          laplacian_scale, i)
    acceleration[i, 0] += a0
    acceleration[i, 1] += a1
    acceleration[i, 2] += a2


# The capped shear rate of the stressed particles and the viscosity of the fluid; the others
# keep rate 0 (no stress) and viscosity NOT_THE_LAWS. Reduced: the cap's uses, the largest nu
# of a fluid particle.
SHEAR_RATE = ParticlePass("shear_rate", dilatant_rate_at, "stressed", reduce=("sum", "max"))
# The stress divergence fused with the viscous term.
STRESS = ParticlePass("stress", add_dilatant_acceleration_at, "fluid")


class DilatantLaw(Section):
    """What every dilatant law's ``[rheology]`` has; a law adds its ``law`` literal and its
    own coefficients."""

    sigma: Positive = Field(2650.0, description="kg/m^3")  # grain density
    d_m: float | None = Field(None, gt=0, description="m")  # mean grain diameter; default d0
    C: float = Field(0.4, gt=0, lt=1, description="-")  # solids concentration
    C_star: float = Field(0.55, gt=0, lt=1, description="-")  # packing concentration
    density: Literal["mixture", "water"] = "mixture"  # bulk density for div(tau) and pressure
    background_viscosity: float = Field(1e-6, ge=0, description="m^2/s")
    stress_pair: Literal["difference", "sum"] = "difference"  # tau_j - tau_i or tau_i + tau_j
    shear: Literal["viscosity", "tensor"] = "viscosity"  # how the shear stress is discretised
    gamma_dot_max: float | None = Field(None, gt=0, description="1/s")  # cap on |du/dz|; off

    @model_validator(mode="after")
    def _below_packing(self):
        if self.C >= self.C_star:
            raise ValueError(f"C = {self.C} must be below C_star = {self.C_star} "
                             f"(the laws' stresses diverge at C = C_star)")
        return self

    def bulk_density(self, fluid_density: float) -> float:
        """The density of the flowing material: the fluid's, or the grain-water mixture's."""
        if self.density == "mixture":
            return self.sigma * self.C + fluid_density * (1.0 - self.C)
        return fluid_density

    def grain_diameter(self, d0: float) -> float:
        return self.d_m if self.d_m is not None else d0


def uniform_flow_velocity(z, depth: float, gravity_along: float, k_over_rho: float):
    """The steady uniform flow of tau_xz = K (du/dz)^2 down a slope on a no-slip bed
    (METHOD §5): u(z) = (2/3) G [h^1.5 - (h - z)^1.5], G = sqrt(g' / (K/rho)), with z and the
    depth h from the no-slip plane and g' the part of the weight's slope component that the
    collisional stress carries (g sin(theta) without a yield part); u_s = u(h), and the mean is
    0.6 u_s. No flow where g' <= 0."""
    g_factor = math.sqrt(max(gravity_along, 0.0) / k_over_rho)
    z = np.asarray(z, dtype=np.float64)
    return 2.0 / 3.0 * g_factor * (depth**1.5 - np.clip(depth - z, 0.0, None) ** 1.5)


@dataclass(frozen=True)
class DilatantParameters:
    k0: float  # Pa s^2
    a_xz: float
    a_xx: float
    a_zz: float
    density: float  # bulk density that divides div(tau), kg/m^3
    background_viscosity: float = 1e-6  # m^2/s
    form: int = 0  # tensor-divergence pair form: 0 tau_j - tau_i, 1 tau_j + tau_i
    gamma_dot_max: float = math.inf  # 1/s
    shear: str = "viscosity"  # see the module docstring
    yield_coefficient: float = 0.0  # c_y: tau_y = c_y (p - tau_zz)
    regularisation: float = 1.0  # Papanastasiou's m of the yield part, s

    @classmethod
    def of(cls, law: DilatantLaw, case, k0: float, a: tuple[float, float, float],
           yield_coefficient: float = 0.0, regularisation: float = 1.0) -> "DilatantParameters":
        """A case's parameters, the law's K0, (A_xz, A_xx, A_zz) and yield part given."""
        return cls(k0=k0, a_xz=a[0], a_xx=a[1], a_zz=a[2], density=case.bulk_density(),
                   background_viscosity=law.background_viscosity,
                   form=DIVERGENCE_FORMS[law.stress_pair],
                   gamma_dot_max=law.gamma_dot_max if law.gamma_dot_max is not None else math.inf,
                   shear=law.shear, yield_coefficient=yield_coefficient,
                   regularisation=regularisation)


class Dilatant(VariableViscosity):
    """What the laws of the family share; a law file gives its settings and ``from_case``."""

    passes = (SHEAR_RATE, STRESS)
    sets = (STRESSED,)
    symmetric_constants = {"form_sign": 1.0}  # tau_i + tau_j
    fields = (ParticleField("rate"), ParticleField("viscosity", fill=NOT_THE_LAWS))
    tracked_pass = "shear_rate"

    def __init__(self, parameters: DilatantParameters):
        if parameters.shear not in SHEAR_FORMS:
            raise ValueError(f"shear = {parameters.shear!r}; choose from {SHEAR_FORMS}")
        self.parameters = parameters
        self.start_tracking(parameters.background_viscosity)

    @property
    def coefficients(self) -> tuple:
        p = self.parameters
        return law_coefficients(p.k0, p.a_xz, p.a_xx, p.a_zz, p.density,
                                p.background_viscosity, p.shear == "tensor",
                                p.yield_coefficient, p.regularisation)

    def constants(self, kernel, domain, cutoff: float) -> dict:
        p = self.parameters
        return {"rate_scale": DIMENSIONS / kernel.n0, "gamma_dot_max": p.gamma_dot_max,
                "coefficients": self.coefficients, "form_sign": -1.0 if p.form == 0 else 1.0,
                "divergence_scale": (1.0 / p.density) * DIMENSIONS / kernel.n0,
                "laplacian_scale": 2.0 * DIMENSIONS / (kernel.lam * kernel.n0)}

    @property
    def k_over_rho(self) -> float:
        """K/rho = K0 A_xz / rho, m^2: what a uniform flow's profile identifies
        (``uniform_flow_velocity``)."""
        return self.parameters.k0 * self.parameters.a_xz / self.parameters.density

    def collisional_gravity(self, gravity: float, slope_deg: float) -> float:
        """g' = g (sin(theta) - c_y cos(theta)): what is left of the weight's slope component,
        per unit mass, for the collisional stress of a uniform flow, once the yield part
        c_y rho g cos(theta) (h - z) has taken its share (the normal load of a uniform flow is
        rho g cos(theta) (h - z)), m/s^2."""
        theta = math.radians(slope_deg)
        return gravity * (math.sin(theta) - self.parameters.yield_coefficient * math.cos(theta))

    def uniform_flow(self, z, depth: float, gravity: float, slope_deg: float):
        """The law's uniform-flow velocity at heights z above the no-slip plane, m/s."""
        return uniform_flow_velocity(z, depth, self.collisional_gravity(gravity, slope_deg),
                                     self.k_over_rho)

    def report(self) -> dict:
        p = self.parameters
        return {"law": self.name, "shear": p.shear, "K0": p.k0, "A_xz": p.a_xz, "A_xx": p.a_xx,
                "A_zz": p.a_zz, "density": p.density, "K_over_rho": self.k_over_rho,
                "background_viscosity": p.background_viscosity,
                "yield_coefficient": p.yield_coefficient, "regularisation": p.regularisation,
                "gamma_dot_max": None if math.isinf(p.gamma_dot_max) else p.gamma_dot_max,
                "gamma_dot_capped": self.capped_total,
                "max_viscosity_last_step": self.largest_viscosity}
