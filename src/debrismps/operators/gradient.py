"""MPS gradient <grad phi>_i = Ds/n0 sum_j (phi_j - phi_ref) r_ij/|r_ij|^2 w_ij (METHOD §1).

The pressure gradient uses one of three reference choices:

* ``MIN_PRESSURE`` (default, Koshizuka): phi_j - phi_hat_i with phi_hat_i = min(phi_i, min_j phi_j),
  which keeps every pair repulsive and stabilises the explicit scheme;
* ``SUM``: phi_j + phi_i (symmetric, momentum-conserving in pairs);
* ``SUM_MINUS_MIN``: phi_j + phi_i - 2 phi_hat_i.

``DIFFERENCE`` (phi_j - phi_i) is the plain consistent form, exact for a linear field on a full
lattice; it is what the operator checks use.
"""

from numba import njit, prange

from .kernel import DIMENSIONS
from .pair import gradient_pair, lesser

DIFFERENCE = 0
MIN_PRESSURE = 1
SUM = 2
SUM_MINUS_MIN = 3

FORMS = {"difference": DIFFERENCE, "min_pressure": MIN_PRESSURE, "sum": SUM,
         "sum_minus_min": SUM_MINUS_MIN}


@njit(inline="always", fastmath=True, cache=True)
def gradient_at(position, field, start, neighbours, re, n0, period, form, i):
    """Gradient of ``field`` at particle i in the chosen reference form.

    One neighbour loop for every form: with e_j = r_ij w_ij/|r_ij|^2, the sum
    sum_j (phi_j - phi_ref) e_j is accumulated as sum_j phi_j e_j - phi_ref sum_j e_j, so the
    minimum that ``MIN_PRESSURE`` needs is found in the same loop instead of a pass before.
    """
    re2 = re * re
    lowest = field[i]
    gx = 0.0
    gy = 0.0
    gz = 0.0
    ex = 0.0
    ey = 0.0
    ez = 0.0
    for k in range(start[i], start[i + 1]):
        j = neighbours[k]
        dx, dy, dz, r2, _, f = gradient_pair(position, i, j, period, re)
        phi = field[j]
        gx += phi * f * dx
        gy += phi * f * dy
        gz += phi * f * dz
        ex += f * dx
        ey += f * dy
        ez += f * dz
        # A select, not a branch: whether a listed pair lies within re is unpredictable. A
        # pair beyond re offers phi_i, which the minimum already holds.
        lowest = lesser(lowest, phi if r2 < re2 else field[i])
    if form == MIN_PRESSURE:
        shift = -lowest
    elif form == SUM:
        shift = field[i]
    elif form == SUM_MINUS_MIN:
        shift = field[i] - 2.0 * lowest
    else:
        shift = -field[i]
    scale = DIMENSIONS / n0
    return scale * (gx + shift * ex), scale * (gy + shift * ey), scale * (gz + shift * ez)


@njit(parallel=True, fastmath=True, cache=True)
def gradient(position, field, start, neighbours, re, n0, period, form, out):
    """Gradient of a scalar field at every particle."""
    for i in prange(position.shape[0]):
        gx, gy, gz = gradient_at(position, field, start, neighbours, re, n0, period, form, i)
        out[i, 0] = gx
        out[i, 1] = gy
        out[i, 2] = gz
