"""The particle passes of one step as CUDA kernels, one thread per particle.

Each kernel is a thin launcher around the per-particle function the CPU ``prange`` kernel
calls (``predict_at``, ``collide_and_compress_at``, ...): the physics is written once. Where
the CPU kernel runs over a list of targets (fluid, listed) a thread tests its particle's kind
or flag instead, and a particle that is not a target copies its input where the CPU copies
whole arrays before the pass.

The numbers the host needs after a step (largest speed, kinetic energy, largest displacement
since the list was built, largest shear rate, cap uses, collisions) are reduced on the
device into one small ``summary`` array that the host reads once per step.
"""

from __future__ import annotations

from numba import cuda, float64

from ..boundaries.inflow import release_at
from ..boundaries.outflow import retire_at
from ..kinds import FLUID, REMOVED
from ..neighbours import displacement_at
from ..operators.laplacian import viscous_acceleration_at
from ..rheology.tsubaki import capped_shear_rate_at, is_stressed_at, tsubaki_acceleration_at
from ..physics.pressure_gradient import correct_at
from ..solver.passes import collide_and_compress_at, fluid_speed2_at, predict_at
from .device import THREADS, shared

# Slots of the per-step summary.
MAX_SPEED2 = 0  # largest |u|^2 of a fluid particle (inf if one is not finite)
SPEED2_SUM = 1  # sum of |u|^2 over fluid particles
MAX_MOVED2 = 2  # largest squared displacement since the neighbour list was built
MAX_SHEAR_RATE = 3  # largest |du_x/dz| of a fluid particle (Tsubaki)
CAPPED = 4  # shear-rate cap uses (Tsubaki)
COLLISIONS = 5  # collisions that changed a velocity
RELEASED = 6  # inlet particles released into the flow at the inflow plane in this step
RETIRED = 7  # fluid particles retired at the outflow in this step
MOVED_LOW = 8  # 8, 9, 10: minus the lowest displacement per axis since the list was built
MOVED_HIGH = 11  # 11, 12, 13: the highest (the box of displacements holds 0, as on the CPU)
SUMMARY_SIZE = 14

_predict_at = shared(predict_at)
_collide_and_compress_at = shared(collide_and_compress_at)
_correct_at = shared(correct_at)
_fluid_speed2_at = shared(fluid_speed2_at)
_displacement_at = shared(displacement_at)
_viscous_acceleration_at = shared(viscous_acceleration_at)
_capped_shear_rate_at = shared(capped_shear_rate_at)
_is_stressed_at = shared(is_stressed_at)
_tsubaki_acceleration_at = shared(tsubaki_acceleration_at)
_retire_at = shared(retire_at)
_release_at = shared(release_at)


@cuda.jit(device=True)
def _block_max_and_sum(top, total, largest, summand, add=True):
    """(largest of ``largest``, sum of ``summand``; without ``add`` its largest) over the
    block's threads, in one tree: ``top`` and ``total`` are shared arrays of THREADS entries.
    Every thread of the block must call it."""
    t = cuda.threadIdx.x
    top[t] = largest
    total[t] = summand
    cuda.syncthreads()
    half = THREADS // 2
    while half > 0:
        if t < half:
            top[t] = max(top[t], top[t + half])
            total[t] = total[t] + total[t + half] if add else max(total[t], total[t + half])
        cuda.syncthreads()
        half //= 2
    return top[0], total[0]


@cuda.jit
def clear_summary(summary):
    if cuda.grid(1) == 0:
        for k in range(summary.shape[0]):
            summary[k] = 0.0


@cuda.jit
def viscous(position, velocity, kind, normal, start, neighbours, re, period, scale,
            acceleration):
    """Newtonian nu lap(u) into ``acceleration`` (0 for particles that are not fluid)."""
    i = cuda.grid(1)
    if i < position.shape[0]:
        ax, ay, az = 0.0, 0.0, 0.0
        if kind[i] == FLUID:
            ax, ay, az = _viscous_acceleration_at(position, velocity, kind, normal, start,
                                                  neighbours, re, period, scale, i)
        acceleration[i, 0] = ax
        acceleration[i, 1] = ay
        acceleration[i, 2] = az


@cuda.jit
def stressed_flags(kind, start, neighbours, stressed):
    i = cuda.grid(1)
    if i < kind.shape[0]:
        stressed[i] = 1 if _is_stressed_at(kind, start, neighbours, i) else 0


@cuda.jit
def tsubaki_shear_rate(position, velocity, kind, normal, start, neighbours, re, period,
                       rate_scale, stressed, gamma_dot_max, rate, summary):
    """Capped shear rate of the stressed particles (the CPU's ``capped_shear_rate``); the
    others get rate 0, as the CPU's fresh array after a rebuild: no stress, background
    viscosity."""
    rates = cuda.shared.array(THREADS, float64)
    caps = cuda.shared.array(THREADS, float64)
    i = cuda.grid(1)
    fluid_rate = 0.0
    capped = 0.0
    if i < position.shape[0]:
        if stressed[i]:
            used, fluid_rate = _capped_shear_rate_at(position, velocity, kind, normal, start,
                                                     neighbours, re, period, rate_scale,
                                                     gamma_dot_max, rate, i)
            capped = float(used)
        else:
            rate[i] = 0.0
    top, total = _block_max_and_sum(rates, caps, fluid_rate, capped)
    if cuda.threadIdx.x == 0:
        cuda.atomic.max(summary, MAX_SHEAR_RATE, top)
        if total > 0.0:
            cuda.atomic.add(summary, CAPPED, total)


@cuda.jit
def tsubaki_acceleration(position, velocity, kind, normal, start, neighbours, re, period,
                         rate, coefficients, form_sign, divergence_scale, laplacian_scale,
                         acceleration):
    i = cuda.grid(1)
    if i < position.shape[0]:
        ax, ay, az = 0.0, 0.0, 0.0
        if kind[i] == FLUID:
            ax, ay, az = _tsubaki_acceleration_at(position, velocity, kind, normal, start,
                                                  neighbours, re, period, rate, coefficients,
                                                  form_sign, divergence_scale,
                                                  laplacian_scale, i)
        acceleration[i, 0] = ax
        acceleration[i, 1] = ay
        acceleration[i, 2] = az


@cuda.jit
def predict(position, velocity, kind, acceleration, body_force, dt, position_out,
            velocity_out):
    i = cuda.grid(1)
    if i < position.shape[0]:
        _predict_at(position, velocity, kind, acceleration, body_force, dt, position_out,
                    velocity_out, i)


@cuda.jit
def collide_and_compress(position, velocity, kind, normal, active, start, neighbours, re, n0,
                         period, limit2, restitution, wall_rule, density, sound_speed,
                         velocity_out, number_density, pressure, collisions):
    """Collisions, number density and pressure of the listed particles; the others keep u*
    (and their zero density and pressure)."""
    i = cuda.grid(1)
    if i < position.shape[0]:
        collisions[i] = 0
        if active[i]:
            _collide_and_compress_at(position, velocity, kind, normal, start, neighbours, re,
                                     n0, period, limit2, restitution, wall_rule, density,
                                     sound_speed, velocity_out, number_density, pressure,
                                     collisions, i, i)
        else:
            for a in range(3):
                velocity_out[i, a] = velocity[i, a]


@cuda.jit
def correct(position, velocity, pressure, kind, normal, start, neighbours, re, n0, period, form,
            along_wall_normals, density, dt, position_out, velocity_out):
    """Pressure-gradient correction of the fluid particles; the others keep x* and u*."""
    i = cuda.grid(1)
    if i < position.shape[0]:
        if kind[i] == FLUID:
            _correct_at(position, velocity, pressure, normal, start, neighbours, re, n0, period,
                        form, along_wall_normals, density, dt, position_out, velocity_out, i)
        else:
            for a in range(3):
                position_out[i, a] = position[i, a]
                velocity_out[i, a] = velocity[i, a]


@cuda.jit
def measure(position, reference, velocity, kind, collisions, period, summary):
    """Speeds, displacement since the list was built (retired particles, parked, left out)
    and collisions, into ``summary``."""
    top_speed = cuda.shared.array(THREADS, float64)
    speed_sum = cuda.shared.array(THREADS, float64)
    top_moved = cuda.shared.array(THREADS, float64)
    hit_sum = cuda.shared.array(THREADS, float64)
    i = cuda.grid(1)
    speed2 = 0.0
    hits = 0.0
    d0, d1, d2 = 0.0, 0.0, 0.0
    if i < position.shape[0]:
        speed2 = _fluid_speed2_at(velocity, kind, i)
        if kind[i] != REMOVED:
            d0, d1, d2 = _displacement_at(position, reference, period, i)
        hits = float(collisions[i])
    moved2 = d0 * d0 + d1 * d1 + d2 * d2
    block_top_speed, block_speed_sum = _block_max_and_sum(top_speed, speed_sum, speed2, speed2)
    block_top_moved, block_hits = _block_max_and_sum(top_moved, hit_sum, moved2, hits)
    if cuda.threadIdx.x == 0:
        cuda.atomic.max(summary, MAX_SPEED2, block_top_speed)
        cuda.atomic.add(summary, SPEED2_SUM, block_speed_sum)
        cuda.atomic.max(summary, MAX_MOVED2, block_top_moved)
        cuda.atomic.add(summary, COLLISIONS, block_hits)
    for axis, d in enumerate((d0, d1, d2)):  # the box of displacements, for the skin rule
        low, high = _block_max_and_sum(top_moved, hit_sum, -d, d, False)
        if cuda.threadIdx.x == 0:
            cuda.atomic.max(summary, MOVED_LOW + axis, low)
            cuda.atomic.max(summary, MOVED_HIGH + axis, high)


@cuda.jit
def release_crossed(position, kind, x_in, summary):
    """The inflow plane on the device (``boundaries.inflow.release_at``), counted in
    ``summary``."""
    i = cuda.grid(1)
    if i < position.shape[0]:
        if _release_at(position, kind, x_in, i):
            cuda.atomic.add(summary, RELEASED, 1.0)


@cuda.jit
def retire_past(position, velocity, kind, number_density, pressure, x_end, offset, summary):
    """The outflow on the device (``boundaries.outflow.retire_at``), counted in ``summary``."""
    i = cuda.grid(1)
    if i < position.shape[0]:
        if _retire_at(position, velocity, kind, number_density, pressure, x_end, offset, i):
            cuda.atomic.add(summary, RETIRED, 1.0)
