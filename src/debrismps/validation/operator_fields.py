"""The MPS operators over whole arrays, for the operator checks (``validation.operators``)
and the tests: each a parallel loop over the particles around the operator's per-particle
rule in ``operators/`` (the step's passes use the rules alone, ``step.plan``).

* ``number_density``: n_i = sum_j w(|r_ij|) (METHOD §1);
* ``gradient``: of a scalar field (``operators.gradient.gradient_at``);
* ``laplacian_scalar``: 2 Ds/(lambda n0) sum_j (phi_j - phi_i) w_ij;
* ``tensor_divergence``: of a tensor field (``operators.divergence.divergence_at``);
* ``velocity_gradient``: (grad u)_{i,ab} = Ds/n0 sum_j (u_ja - u_ia) r_ij,b/|r_ij|^2 w_ij, row a
  the velocity component, column b the derivative (walls through their velocity rule);
* ``shear_rate``: du_x/dz alone (``operators.shear_rate.shear_rate_at``).
"""

import numpy as np
from numba import njit, prange

from ..fastmath import FAST_MATH
from ..operators.divergence import divergence_at
from ..operators.gradient import WALL_NORMAL, WALL_RENORMALISED, gradient_at, renormalised_gradient_at
from ..operators.kernel import DIMENSIONS, weight
from ..operators.pair import gradient_pair, pair_vector
from ..operators.shear_rate import shear_rate_at
from ..operators.wall_rules import neighbour_velocity


@njit(parallel=True, fastmath=FAST_MATH, cache=True)
def number_density(neighbourhood, out):
    position, _, _, start, neighbours, re, period = neighbourhood
    for i in prange(position.shape[0]):
        total = 0.0
        for k in range(start[i], start[i + 1]):
            _, _, _, r2 = pair_vector(position, i, neighbours[k], period)
            total += weight(np.sqrt(r2), re)
        out[i] = total

@njit(parallel=True, fastmath=FAST_MATH, cache=True)
def gradient(neighbourhood, field, n0, form, wall_gradient, out):
    """Gradient of a scalar field at every particle, the walls entering as ``wall_gradient``
    (``operators.gradient.WALL_GRADIENTS``) says."""
    for i in prange(field.shape[0]):
        if wall_gradient == WALL_RENORMALISED:
            gx, gy, gz = renormalised_gradient_at(neighbourhood, field, n0, form, i)
        else:
            gx, gy, gz = gradient_at(neighbourhood, field, n0, form, wall_gradient == WALL_NORMAL,
                                     i)
        out[i, 0] = gx
        out[i, 1] = gy
        out[i, 2] = gz

@njit(parallel=True, fastmath=FAST_MATH, cache=True)
def laplacian_scalar(neighbourhood, field, n0, lam, out):
    """Laplacian of a scalar field at every particle (used for operator checks)."""
    position, _, _, start, neighbours, re, period = neighbourhood
    scale = 2.0 * DIMENSIONS / (lam * n0)
    for i in prange(position.shape[0]):
        total = 0.0
        for k in range(start[i], start[i + 1]):
            j = neighbours[k]
            _, _, _, r2 = pair_vector(position, i, j, period)
            total += (field[j] - field[i]) * weight(np.sqrt(r2), re)
        out[i] = scale * total

@njit(parallel=True, fastmath=FAST_MATH, cache=True)
def tensor_divergence(neighbourhood, tensor, n0, form, out):
    for i in prange(tensor.shape[0]):
        d0_, d1_, d2_ = divergence_at(neighbourhood, tensor, n0, form, i)
        out[i, 0] = d0_
        out[i, 1] = d1_
        out[i, 2] = d2_

@njit(parallel=True, fastmath=FAST_MATH, cache=True)
def velocity_gradient(neighbourhood, velocity, n0, out):
    position, kind, normal, start, neighbours, re, period = neighbourhood
    scale = DIMENSIONS / n0
    for i in prange(position.shape[0]):
        for a in range(3):
            for b in range(3):
                out[i, a, b] = 0.0
        for k in range(start[i], start[i + 1]):
            j = neighbours[k]
            dx, dy, dz, _, _, f = gradient_pair(position, i, j, period, re)
            vx, vy, vz = neighbour_velocity(velocity, kind, normal, i, j)
            f *= scale
            du0 = vx - velocity[i, 0]
            du1 = vy - velocity[i, 1]
            du2 = vz - velocity[i, 2]
            out[i, 0, 0] += f * du0 * dx
            out[i, 0, 1] += f * du0 * dy
            out[i, 0, 2] += f * du0 * dz
            out[i, 1, 0] += f * du1 * dx
            out[i, 1, 1] += f * du1 * dy
            out[i, 1, 2] += f * du1 * dz
            out[i, 2, 0] += f * du2 * dx
            out[i, 2, 1] += f * du2 * dy
            out[i, 2, 2] += f * du2 * dz

@njit(parallel=True, fastmath=FAST_MATH, cache=True)
def shear_rate(neighbourhood, velocity, n0, targets, out):
    """out[i] = (du_x/dz)_i for the particles ``targets``."""
    scale = DIMENSIONS / n0
    for t in prange(targets.shape[0]):
        i = targets[t]
        out[i] = shear_rate_at(neighbourhood, velocity, scale, i)
