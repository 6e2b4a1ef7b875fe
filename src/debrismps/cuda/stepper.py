"""``CudaExplicitMPS``: the explicit MPS step of ``ExplicitMPS`` with every pass on the device.

The interface is the CPU stepper's (``step``, ``time``, ``state``, ``counters``,
``next_dt``, ``speed_stats``, ``neighbourhood``, ``checkpoint_state``, ``restore``, ...), so
``Simulation``, the output writers and the checkpoints take either. The step runs as a
sequence of kernels on one stream; the host reads back one small summary per step (what the
time step and the health check need) and, at a rebuild of the neighbour list, the particle
and pair counts that size the arrays. ``state`` is a host copy, made field by field when read.
"""

from __future__ import annotations

import time as clock

import numpy as np
from numba import cuda

from ..boundaries.inflow import Inflow
from ..boundaries.outflow import Outflow, parking_offset
from ..case import CaseError
from ..kinds import Kind
from ..neighbours import skin_may_close, spread_of_displacements
from ..operators.gradient import GRADIENT_FORMS
from ..operators.kernel import DIMENSIONS, KernelConstants
from ..rheology import Newtonian, Rheology, Tsubaki
from ..rheology.base import Neighbourhood
from ..solver.parts import Parts
from ..solver.stepper import PHASES, StepCounters, restore_stepper_section, stepper_section
from ..state import ParticleState
from . import kernels
from .device import SIMULATED, THREADS, blocks, require_device
from .neighbours import DeviceNeighbourList
from .particles import DeviceParticles, HostState, Reorder, zero_idle


class _DeviceNewtonian:
    """nu lap(u) on the device for a ``Newtonian`` law."""

    def __init__(self, law: Newtonian, kernel: KernelConstants):
        self.law = law
        self.scale = law.kinematic_viscosity * 2.0 * DIMENSIONS / (kernel.lam * kernel.n0)

    def reset(self, particles: DeviceParticles, nl: DeviceNeighbourList) -> None:
        pass

    def add_acceleration(self, particles, nl, re, period, summary) -> None:
        if self.law.kinematic_viscosity == 0.0:
            return  # the acceleration array stays zero
        p = particles
        kernels.viscous[blocks(p.size), THREADS](p.position, p.velocity, p.kind, p.normal,
                                                 nl.start, nl.neighbours, re, period,
                                                 self.scale, p.acceleration)

    def after_step(self, summary: np.ndarray) -> None:
        pass


class _DeviceTsubaki:
    """The Tsubaki law on the device: shear rate and stress, then the stress divergence with
    the variable-viscosity Laplacian (``Tsubaki.add_acceleration``)."""

    def __init__(self, law: Tsubaki, kernel: KernelConstants):
        p = law.parameters
        self.law = law
        self.p = p
        self.rate_scale = DIMENSIONS / kernel.n0
        self.divergence_scale = (1.0 / p.density) * DIMENSIONS / kernel.n0
        self.laplacian_scale = 2.0 * DIMENSIONS / (kernel.lam * kernel.n0)
        self.coefficients = law.coefficients
        self._size = -1

    def reset(self, particles: DeviceParticles, nl: DeviceNeighbourList) -> None:
        n = particles.size
        if n != self._size:
            self.rate = cuda.device_array(n)
            self.stressed = cuda.device_array(n, np.uint8)
            self._size = n
        kernels.stressed_flags[blocks(n), THREADS](particles.kind, nl.start, nl.neighbours,
                                                   self.stressed)

    def add_acceleration(self, particles, nl, re, period, summary) -> None:
        p, law, n = particles, self.p, particles.size
        kernels.tsubaki_shear_rate[blocks(n), THREADS](
            p.position, p.velocity, p.kind, p.normal, nl.start, nl.neighbours, re, period,
            self.rate_scale, self.stressed, law.gamma_dot_max, self.rate, summary)
        kernels.tsubaki_acceleration[blocks(n), THREADS](
            p.position, p.velocity, p.kind, p.normal, nl.start, nl.neighbours, re, period,
            self.rate, self.coefficients, -1.0 if law.form == 0 else 1.0,
            self.divergence_scale, self.laplacian_scale, p.acceleration)

    def after_step(self, summary: np.ndarray) -> None:
        self.law.capped_total += int(summary[kernels.CAPPED])
        self.law.max_shear_rate = float(summary[kernels.MAX_SHEAR_RATE])


def _open_boundaries(boundaries: list) -> tuple[Inflow | None, Outflow | None]:
    """The inflow and the outflow among ``boundaries`` (each at most once)."""
    inflow = [b for b in boundaries if isinstance(b, Inflow)]
    outflow = [b for b in boundaries if isinstance(b, Outflow)]
    other = [b for b in boundaries if not isinstance(b, (Inflow, Outflow))]
    if other or len(inflow) > 1 or len(outflow) > 1:
        raise CaseError("the CUDA backend supports one inflow and one outflow; use "
                        "backend = 'cpu'")
    return (inflow[0] if inflow else None), (outflow[0] if outflow else None)


def _device_rheology(rheology: Rheology, kernel: KernelConstants):
    if isinstance(rheology, Newtonian):
        return _DeviceNewtonian(rheology, kernel)
    if isinstance(rheology, Tsubaki):
        return _DeviceTsubaki(rheology, kernel)
    raise CaseError(f"the CUDA backend does not support the {rheology.name!r} rheology; use "
                    f"backend = 'cpu'")


class _PhaseClock:
    """Time between marks of the step on the device's timeline (CUDA events), read after
    the step's one synchronisation; host clocks on the simulator, which runs synchronously."""

    def __init__(self, marks: int):
        self._events = None if SIMULATED else [cuda.event() for _ in range(marks)]
        self._times = [0.0] * marks

    def mark(self, k: int) -> None:
        if self._events is None:
            self._times[k] = clock.perf_counter()
        else:
            self._events[k].record()

    def seconds(self, a: int, b: int) -> float:
        """Seconds from mark a to mark b (both recorded and completed)."""
        if self._events is None:
            return self._times[b] - self._times[a]
        return cuda.event_elapsed_time(self._events[a], self._events[b]) / 1e3


class CudaExplicitMPS:
    """Advances a particle state in time on a CUDA device; the CPU ``ExplicitMPS``'s
    interface and results (to round-off)."""

    def __init__(self, parts: Parts):
        self.device = require_device()
        self.domain = domain = parts.domain
        self.kernel = kernel = parts.kernel
        self.rheology = rheology = parts.rheology
        self.model = model = parts.model
        self.limits = parts.limits
        self.time = parts.time
        self.boundaries = list(parts.boundaries)
        self._inflow, self._outflow = _open_boundaries(self.boundaries)
        self.counters = StepCounters()
        self.escaped = (np.zeros(0, dtype=np.int64), np.zeros((0, 3)))
        self.last_dt = 0.0
        self.form = GRADIENT_FORMS[model.pressure_gradient]
        self.neighbour_list = DeviceNeighbourList(domain, kernel.re, parts.skin * kernel.d0)
        self._parking = parking_offset(domain.length, self.neighbour_list.cutoff)
        self._reorder = Reorder(domain, self.neighbour_list.grid)
        self._law = _device_rheology(rheology, kernel)
        self._body_force = cuda.to_device(np.asarray(model.body_force, dtype=np.float64))
        self._period = cuda.to_device(domain.period)
        self._summary = cuda.device_array(kernels.SUMMARY_SIZE)
        self._summary_host = np.zeros(kernels.SUMMARY_SIZE)
        self._clock = _PhaseClock(7)
        self._load(parts.state)
        self._rebuild()
        self._update_density()
        self._measure()

    # --- the state on the host -------------------------------------------------------------

    @property
    def state(self) -> ParticleState:
        """Host copy of the particle state (read-only arrays, copied when read)."""
        return self._host

    @state.setter
    def state(self, state: ParticleState) -> None:
        """Replace the particle state: uploaded, then sorted and listed as at the start."""
        self._load(state)
        self._rebuild()
        self._measure()

    def _load(self, state: ParticleState) -> None:
        self._particles = DeviceParticles(state)
        self._host = HostState(self._particles)
        # At least the largest id present (ids are never changed, removal only lowers the
        # maximum), so that new inflow slices continue the ids without a read-back.
        self._max_id = int(state.id.max()) if state.size else -1

    @property
    def fluid(self) -> np.ndarray:
        return np.flatnonzero(self.state.kind == Kind.FLUID)

    @property
    def listed(self) -> np.ndarray:
        return np.flatnonzero(self.neighbour_list.host()[2])

    @property
    def neighbourhood(self) -> Neighbourhood:
        """The neighbour list on the host (copied once per build), for analysis and output."""
        start, neighbours, _ = self.neighbour_list.host()
        k = self.kernel
        return Neighbourhood(start, neighbours, k.re, k.n0, k.lam, self.domain.period,
                             self.fluid, False)

    # --- bookkeeping -----------------------------------------------------------------------

    def _rebuild(self) -> None:
        p = self._particles
        escaped = self._reorder(p)
        if escaped is not None:
            self.counters.removed_outside += len(escaped[0])
            self.escaped = escaped
        self._build_list(p.position)

    def _build_list(self, position) -> None:
        p = self._particles
        nl = self.neighbour_list
        nl.build(position, p.kind)
        zero_idle(p, nl.active)
        self._law.reset(p, nl)

    def _update_density(self) -> None:
        """Number density and pressure of the current positions (for output at t = 0)."""
        self._collide(0.0)
        self._particles.step_version += 1

    def _collide(self, collision_distance: float) -> None:
        p, nl, k, m = self._particles, self.neighbour_list, self.kernel, self.model
        kernels.collide_and_compress[blocks(p.size), THREADS](
            p.position, p.velocity, p.kind, p.normal, nl.active, nl.start, nl.neighbours, k.re,
            k.n0, self._period, collision_distance * collision_distance, m.restitution,
            m.wall_rule, m.density, m.sound_speed, p.velocity_work, p.number_density,
            p.pressure, p.collisions)

    def _measure(self) -> None:
        """Fill the summary from the current state (one read-back)."""
        kernels.clear_summary[1, 1](self._summary)
        self._reduce()
        self._summary.copy_to_host(self._summary_host)

    def _reduce(self) -> None:
        p = self._particles
        kernels.measure[blocks(p.size), THREADS](p.position, self.neighbour_list.reference,
                                                 p.velocity, p.kind, p.collisions, self._period,
                                                 self._summary)

    def speed_stats(self) -> tuple[float, float]:
        """Largest fluid speed and sum of |u|^2 over fluid particles (from the last step)."""
        s = self._summary_host
        return float(np.sqrt(s[kernels.MAX_SPEED2])), float(s[kernels.SPEED2_SUM])

    def next_dt(self) -> float:
        max_speed, _ = self.speed_stats()
        return self.limits(max_speed, self.rheology.max_kinematic_viscosity())

    def _needs_rebuild(self, advance: float) -> bool:
        s = self._summary_host
        spread = spread_of_displacements(
            np.sqrt(s[kernels.MAX_MOVED2]), -s[kernels.MOVED_LOW:kernels.MOVED_LOW + 3],
            s[kernels.MOVED_HIGH:kernels.MOVED_HIGH + 3])
        return skin_may_close(spread, advance, self.neighbour_list.skin)

    # --- the step ---------------------------------------------------------------------------

    def step(self, dt: float | None = None) -> float:
        if dt is None:
            dt = self.next_dt()
        max_speed, _ = self.speed_stats()
        marks = self._clock
        marks.mark(0)
        if self._needs_rebuild(2.0 * dt * max_speed):
            self._rebuild()
        p, nl, k, m = self._particles, self.neighbour_list, self.kernel, self.model
        grid = blocks(p.size)
        kernels.clear_summary[1, 1](self._summary)
        marks.mark(1)

        self._law.add_acceleration(p, nl, k.re, self._period, self._summary)
        marks.mark(2)

        kernels.predict[grid, THREADS](p.position, p.velocity, p.kind, p.acceleration,
                                       self._body_force, dt, p.position_work, p.velocity_work)
        p.swap_position()
        p.swap_velocity()
        marks.mark(3)

        self._collide(m.collision_distance * k.d0)
        p.swap_velocity()
        marks.mark(4)

        kernels.correct[grid, THREADS](p.position, p.velocity, p.pressure, p.kind, p.normal,
                                       nl.start, nl.neighbours, k.re, k.n0, self._period,
                                       self.form, m.along_wall_normals, m.density, dt,
                                       p.position_work, p.velocity_work)
        p.swap_position()
        p.swap_velocity()
        marks.mark(5)

        if self._inflow is not None:
            kernels.release_crossed[grid, THREADS](p.position, p.kind, self._inflow.x_in,
                                                   self._summary)
        if self._outflow is not None:
            kernels.retire_past[grid, THREADS](p.position, p.velocity, p.kind,
                                               p.number_density, p.pressure,
                                               self._outflow.x_end, self._parking,
                                               self._summary)
        self._reduce()
        marks.mark(6)
        self._summary.copy_to_host(self._summary_host)  # the step's one synchronisation
        p.step_version += 1

        summary = self._summary_host
        self._law.after_step(summary)
        c = self.counters
        c.steps += 1
        c.pair_visits += nl.pair_count * self.passes_per_step
        c.collisions += int(summary[kernels.COLLISIONS])
        self.time += dt
        self.last_dt = dt
        seconds = c.phase_seconds
        for name, (a, b) in zip(PHASES, ((0, 1), (1, 2), (2, 3), (3, 4), (4, 5))):
            seconds[name] += marks.seconds(a, b)
        seconds["neighbours"] += marks.seconds(5, 6)
        self._open_boundaries_after_step(dt, summary)
        return dt

    def _open_boundaries_after_step(self, dt: float, summary: np.ndarray) -> None:
        """The counts of the step's release (inflow plane) and retirement (outflow), both
        done on the device; the conveyor moved on, and its new slices, made on the host,
        appended on the device. Released or added particles need a rebuild, as on the CPU."""
        released = int(summary[kernels.RELEASED])
        retired = int(summary[kernels.RETIRED])
        if released or retired:
            self._particles.layout_version += 1  # kinds changed: the host copy is stale
        if self._outflow is not None:
            self._outflow.removed += retired
        if self._inflow is None:
            return
        started = clock.perf_counter()
        inflow = self._inflow
        inflow.released += released
        inflow.advance(dt)
        added = inflow.new_slices(self.time, lambda: self._max_id)
        if added is not None:
            self._particles.extend(added)
            self._max_id = max(self._max_id, int(added.id.max()))
        if released or added is not None:
            self._rebuild()
            self._measure()
        self.counters.phase_seconds["neighbours"] += clock.perf_counter() - started

    @property
    def passes_per_step(self) -> int:
        """Neighbour-list passes per step: the rheology's, collision+density, pressure."""
        return 2 + self.rheology.neighbour_passes

    # --- checkpoints (the CPU stepper's sections: either backend resumes the other's) ------

    def checkpoint_state(self) -> dict:
        return stepper_section(self, self.neighbour_list.reference.copy_to_host())

    def restore(self, state: dict, section: dict) -> None:
        """Continue from the ``state`` and ``stepper`` sections of a checkpoint of the same
        case (either backend's)."""
        self._load(ParticleState.from_checkpoint(state))
        # The list is rebuilt from the positions it was built from, in the stored particle
        # order, as the CPU stepper does: the same list.
        reference = cuda.to_device(np.ascontiguousarray(section["list_reference"]))
        self._build_list(reference)
        restore_stepper_section(self, section)
        self._measure()
