"""Laws with an effective viscosity: tau = 2 mu(gamma_dot) D, the viscosity a function of the
shear rate's invariant gamma_dot = sqrt(2 D:D) (``operators.strain_rate``).

A law of this family is its viscosity rule and its parameters. The rule, run by the law's
``viscosity`` pass over the fluid, computes gamma_dot at particle i, writes the kinematic
viscosity nu_i = mu_i / rho into the law's ``viscosity`` field and returns (1 if a cap was
used else 0, nu_i). The shared ``VARIABLE_VISCOUS`` pass then adds div(nu grad u), the compact
variable-viscosity Laplacian (``operators.laplacian``), which for a flow sheared along one
direction is div(tau) exactly and elsewhere leaves out the part grad(nu) . (grad u)^T
(docs/rheology.md). Two neighbour loops per step, as Tsubaki's law.

The largest nu of the last step is the viscous time-step limit's; before the first step it is
the law's viscosity at rest (``viscosity_at(0)``), the largest a yield-stress law reaches.
"""

from __future__ import annotations

from abc import abstractmethod

from numba import njit

from ..fastmath import FAST_MATH
from ..operators.kernel import DIMENSIONS
from ..operators.laplacian import NOT_THE_LAWS, variable_viscous_acceleration_at
from ..step.declare import ParticleField, ParticlePass
from .base import VariableViscosity


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def add_variable_viscous_acceleration_at(neighbourhood, velocity, viscosity,
                                         arithmetic_pair_mean, laplacian_scale, acceleration, i):
    """a_i += div(nu grad u)_i (``variable_viscous_acceleration_at``)."""
    ax, ay, az = variable_viscous_acceleration_at(neighbourhood, velocity, viscosity,
                                                  arithmetic_pair_mean, laplacian_scale, i)
    acceleration[i, 0] += ax
    acceleration[i, 1] += ay
    acceleration[i, 2] += az


VARIABLE_VISCOUS = ParticlePass("variable_viscous", add_variable_viscous_acceleration_at, "fluid")


def viscosity_pass_of(rule) -> ParticlePass:
    """A law's ``viscosity`` pass over the fluid; reduced: the cap's uses, the largest nu."""
    return ParticlePass("viscosity", rule, "fluid", reduce=("sum", "max"))


class GeneralizedNewtonian(VariableViscosity):
    """What the laws of the family share; a law gives ``viscosity_pass``, its constants
    (``law_constants``) and ``viscosity_at``, the same formula in Python."""

    fields = (ParticleField("viscosity", fill=NOT_THE_LAWS),)
    tracked_pass = "viscosity"
    viscosity_pass: ParticlePass
    # How a pair's viscosity is taken from the two particles': 0 their harmonic mean, which
    # carries the stress across a yield surface as two materials in series would; 1 their
    # arithmetic mean, for a law whose viscosity comes to 0 where the pressure does
    # (docs/rheology.md).
    arithmetic_pair_mean = 0

    def __init__(self, density: float):
        self.density = float(density)
        self.start_tracking(self.viscosity_at(0.0))

    @property
    def passes(self) -> tuple[ParticlePass, ...]:
        return (self.viscosity_pass, VARIABLE_VISCOUS)

    @abstractmethod
    def law_constants(self) -> dict:
        """The constants the law's viscosity rule takes by name."""

    @abstractmethod
    def viscosity_at(self, shear_rate: float) -> float:
        """The kinematic viscosity nu = mu / rho at a shear rate, m^2/s."""

    def constants(self, kernel, domain, cutoff: float) -> dict:
        return {"rate_scale": DIMENSIONS / kernel.n0,
                "laplacian_scale": 2.0 * DIMENSIONS / (kernel.lam * kernel.n0),
                "arithmetic_pair_mean": self.arithmetic_pair_mean,
                **self.law_constants()}

    def report(self) -> dict:
        return {"law": self.name, "density": self.density,
                "viscosity_capped": self.capped_total,
                "max_viscosity_last_step": self.largest_viscosity}
