"""Friction on the bed: Voellmy's law, and Coulomb's as its limit xi -> infinity
(docs/bed.md), on the fluid next to the bed, with any law in the bulk:

    tau_b = mu sigma_n + rho g |u_t|^2 / xi,   against the sliding velocity u_t.

The bed is every free-slip wall particle whose normal has a component against gravity (it
carries the flow's weight): the bed of a flume or a slope, later a terrain; a side wall
(normal across gravity) is not. A fluid particle is on the bed if its height above the centre
of its nearest bed particle, (x_i - x_k) . n_k, is below 1.5 d0: the first particle layer,
which sits d0 above the bed's first layer and d0/2 above the bed surface, half-way between.

* sigma_n is the particle's pressure floored at 0, continued hydrostatically the d0/2 (more
  exactly s - d0/2) down to the bed surface: max(p, 0) + rho (-g . n)(s - d0/2); with
  with ``normal_stress = "overburden"`` (the default), in a flow one or two particles thin
  (no fluid particle on i higher than THIN d0 above it) the weight of the fluid standing on
  the bed there instead, rho (-g . n) (s - d0/2 + n_z (h + d0/2)), h the height of the highest
  fluid particle on i (``operators.overburden``): such a flow has almost no pressure (n < n0
  at a free surface), and without its weight slid on nearly without friction. Deeper, the
  pressure stands: the larger of the two would take the weight whenever the first layer's
  pressure dips as it bounces on the bed's lattice (docs/bed.md: the Voellmy layer's error
  3.4 -> 9.0 %).
* u_t = u - (u . n) n, the wall being at rest.
* The stress acts on the layer as a force per mass tau_b / (rho d0): a particle stands for a
  column d0^2 in plan and d0 thick.
* Friction stops a particle, it never turns it back: the velocity the step would give it
  without friction, u + dt (a + g) with the law's acceleration a, keeps its direction along
  the bed, and the friction takes at most all of its bed-parallel part. So a layer below its
  Coulomb friction stays at rest (static friction), and a large dt cannot overshoot.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..case import CaseError
from ..fastmath import FAST_MATH
from ..kinds import Kind
from ..operators.overburden import highest_fluid_above
from ..operators.wall_rules import nearer_plane, slip_neighbours_from
from ..step.declare import ParticlePass, PlugIn

BAND = 1.5  # d0: the first fluid layer is on the bed (``nearest_bed_plane``)
# d0: a particle with no fluid this far above it is in a flow one or two particles thin
THIN = 1.5
FACING = 1e-9  # n . up above this: the wall carries weight; a side wall's is 0


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def nearest_bed_plane(position, kind, normal, neighbours, first, last, period, up, i):
    """(s, n): particle i's height above the centre of its nearest bed particle, the least
    (x_i - x_k) . n_k over its free-slip wall neighbours k with n_k . up > FACING, and that
    particle's normal; (inf, 0) where it has none."""
    height = math.inf
    n0 = 0.0
    n1 = 0.0
    n2 = 0.0
    for m in range(slip_neighbours_from(kind, neighbours, first, last), last):
        k = neighbours[m]
        if normal[k, 0] * up[0] + normal[k, 1] * up[1] + normal[k, 2] * up[2] > FACING:
            height, n0, n1, n2 = nearer_plane(position, normal, period, i, k, height, n0, n1, n2)
    return height, n0, n1, n2


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def bed_friction_at(neighbourhood, velocity, pressure, body_force, dt, bed_parameters, up,
                    acceleration, i):
    """a_i -= the bed's friction on fluid particle i (the module docstring); returns (1 if i is
    on the bed else 0, the friction force on it, N). ``bed_parameters`` = (mu, 1/xi, g, rho,
    d0, 1 to take the weight standing on the bed as sigma_n in a thin flow else 0)."""
    position, kind, normal, start, neighbours, _, period = neighbourhood
    mu, inverse_xi, g, rho, d0, overburden = bed_parameters
    s, n0, n1, n2 = nearest_bed_plane(position, kind, normal, neighbours, start[i],
                                      start[i + 1], period, up, i)
    if not s < BAND * d0:
        return 0, 0.0
    weight_normal = g * (n0 * up[0] + n1 * up[1] + n2 * up[2])  # -g . n, per unit mass
    below = max(s - 0.5 * d0, 0.0)  # from the centre down to the bed surface
    sigma_n = max(pressure[i], 0.0) + rho * weight_normal * below
    # the column is scanned only where the weight is asked for
    above = highest_fluid_above(neighbourhood, d0, i) if overburden else math.inf
    thin = above < THIN * d0
    sigma_n = rho * weight_normal * (below + n2 * (above + 0.5 * d0)) if thin else sigma_n
    u0 = velocity[i, 0]
    u1 = velocity[i, 1]
    u2 = velocity[i, 2]
    un = u0 * n0 + u1 * n1 + u2 * n2
    sliding2 = (u0 - un * n0) ** 2 + (u1 - un * n1) ** 2 + (u2 - un * n2) ** 2
    capacity = (mu * sigma_n + rho * g * sliding2 * inverse_xi) / (rho * d0)
    # the bed-parallel velocity the step would give i without friction
    w0 = u0 + dt * (acceleration[i, 0] + body_force[0])
    w1 = u1 + dt * (acceleration[i, 1] + body_force[1])
    w2 = u2 + dt * (acceleration[i, 2] + body_force[2])
    wn = w0 * n0 + w1 * n1 + w2 * n2
    t0 = w0 - wn * n0
    t1 = w1 - wn * n1
    t2 = w2 - wn * n2
    trial = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
    if not trial > 0.0:
        return 1, 0.0
    friction = min(capacity, trial / dt)
    acceleration[i, 0] -= friction * t0 / trial
    acceleration[i, 1] -= friction * t1 / trial
    acceleration[i, 2] -= friction * t2 / trial
    return 1, friction * rho * d0 ** 3


# After the law's passes (their acceleration is in the trial velocity), before the prediction.
BED_FRICTION = ParticlePass("bed_friction", bed_friction_at, "fluid", reduce=("sum", "sum"))


class BedFriction(PlugIn):
    """The ``[bed]`` section's law as a plug-in of the step (``step.plan``)."""

    name = "bed"
    passes = (BED_FRICTION,)

    def __init__(self, law: str, mu: float, xi: float, gravity: float, up, density: float,
                 d0: float, normal_stress: str = "overburden"):
        self.law = law
        self.normal_stress = normal_stress
        self.mu = float(mu)
        self.xi = float(xi)
        self.gravity = float(gravity)
        self.up = tuple(float(a) for a in up)
        self.density = float(density)
        self.d0 = float(d0)
        self.on_bed = 0
        self.force = 0.0

    @classmethod
    def from_case(cls, case, state) -> "BedFriction | None":
        bed = case.bed
        if bed is None:
            return None
        theta = math.radians(case.gravity.slope_deg)
        up = (-math.sin(theta), 0.0, math.cos(theta))  # against gravity, in the bed frame
        slip = state.kind == Kind.WALL_SLIP
        if not np.any(state.normal[slip] @ np.array(up) > FACING):
            raise CaseError(f'bed.law = "{bed.law}": this case has no free-slip wall facing '
                            f'up, no bed for the friction to act on')
        return cls(bed.law, bed.mu, bed.xi if bed.xi is not None else math.inf,
                   case.gravity.magnitude, up, case.bulk_density(), case.particles.d0,
                   bed.normal_stress)

    def constants(self, kernel, domain, cutoff: float) -> dict:
        return {"bed_parameters": (self.mu, 1.0 / self.xi, self.gravity, self.density,
                                   self.d0, float(self.normal_stress == "overburden")),
                "up": self.up}

    def after_step(self, results: dict) -> None:
        on_bed, self.force = results["bed_friction"]
        self.on_bed = int(on_bed)

    def report(self) -> dict:
        return {"law": self.law, "mu": self.mu,
                "xi": None if math.isinf(self.xi) else self.xi,
                "normal_stress": self.normal_stress,
                "particles_on_bed_last_step": self.on_bed,
                "bed_force_last_step_N": self.force}
