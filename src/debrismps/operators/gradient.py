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
from .pair import pair_vector, weighted_pair

DIFFERENCE = 0
MIN_PRESSURE = 1
SUM = 2
SUM_MINUS_MIN = 3

FORMS = {"difference": DIFFERENCE, "min_pressure": MIN_PRESSURE, "sum": SUM,
         "sum_minus_min": SUM_MINUS_MIN}


@njit(inline="always", fastmath=True, cache=True)
def neighbourhood_minimum(position, field, start, neighbours, re, period, i):
    lowest = field[i]
    for k in range(start[i], start[i + 1]):
        j = neighbours[k]
        _, _, _, r2 = pair_vector(position, i, j, period)
        if r2 < re * re and field[j] < lowest:
            lowest = field[j]
    return lowest


@njit(inline="always", fastmath=True, cache=True)
def gradient_at(position, field, start, neighbours, re, n0, period, form, i):
    """Gradient of ``field`` at particle i in the chosen reference form."""
    if form == MIN_PRESSURE or form == SUM_MINUS_MIN:
        hat = neighbourhood_minimum(position, field, start, neighbours, re, period, i)
    else:
        hat = field[i]
    gx = 0.0
    gy = 0.0
    gz = 0.0
    for k in range(start[i], start[i + 1]):
        j = neighbours[k]
        dx, dy, dz, r2, w = weighted_pair(position, i, j, period, re)
        if w == 0.0:
            continue
        if form == SUM:
            diff = field[j] + field[i]
        elif form == SUM_MINUS_MIN:
            diff = field[j] + field[i] - 2.0 * hat
        else:
            diff = field[j] - hat
        factor = diff * w / r2
        gx += factor * dx
        gy += factor * dy
        gz += factor * dz
    scale = DIMENSIONS / n0
    return scale * gx, scale * gy, scale * gz


@njit(parallel=True, fastmath=True, cache=True)
def gradient(position, field, start, neighbours, re, n0, period, form, out):
    """Gradient of a scalar field at every particle."""
    for i in prange(position.shape[0]):
        gx, gy, gz = gradient_at(position, field, start, neighbours, re, n0, period, form, i)
        out[i, 0] = gx
        out[i, 1] = gy
        out[i, 2] = gz
