"""The particle state on the device, its reordering at a rebuild, and its lazy host copy.

Layout: one device array per ``ParticleState`` field, with the CPU's shapes and dtypes
((N, 3) float64 rows for vectors), so the shared per-particle functions index them as they
index the host arrays. Every array holds exactly the live particles; removing particles
(which only a rebuild does) reallocates them.
"""

from __future__ import annotations

import math
from dataclasses import fields

import numpy as np
from numba import cuda

from ..domain import Domain
from ..kinds import FLUID, REMOVED
from ..neighbours import cell_of
from ..state import ParticleState
from .device import THREADS, blocks, shared
from .sort import CountingSort

FIELDS = tuple(f.name for f in fields(ParticleState))
MOVING_FIELDS = ("position", "velocity", "pressure", "number_density")  # change every step

_cell_of = shared(cell_of)


@cuda.jit(device=True)
def _wrapped(x, lower, span):
    """lower + (x - lower) mod span, as numpy's float remainder computes it."""
    r = math.fmod(x - lower, span)
    if r < 0.0:
        r += span
    elif r == 0.0:
        r = 0.0  # numpy gives +0 for a remainder of -0
    return lower + r


@cuda.jit
def _classify(position, kind, lower, upper, periodic, grid_lower, cell_size, shape, cells,
              key, tally):
    """Sort key of each particle: (not fluid, cell) for the ones that stay, ``2 cells`` for
    the ones that go (left the box, or removed); periodic axes wrapped in place; fluid
    particles that left the box counted in ``tally[0]``."""
    i = cuda.grid(1)
    if i < position.shape[0]:
        outside = False
        for a in range(3):
            if periodic[a]:
                position[i, a] = _wrapped(position[i, a], lower[a], upper[a] - lower[a])
            elif position[i, a] < lower[a] or position[i, a] >= upper[a]:
                outside = True
        if outside and kind[i] == FLUID:
            cuda.atomic.add(tally, 0, 1)
        if outside or kind[i] == REMOVED:
            key[i] = 2 * cells
        else:
            group = 0 if kind[i] == FLUID else 1
            key[i] = group * cells + _cell_of(position, grid_lower, cell_size, shape, i)


@cuda.jit
def _gather_rows(order, source, target):
    p = cuda.grid(1)
    if p < target.shape[0]:
        j = order[p]
        for a in range(source.shape[1]):
            target[p, a] = source[j, a]


@cuda.jit
def _gather(order, source, target):
    p = cuda.grid(1)
    if p < target.shape[0]:
        target[p] = source[order[p]]


@cuda.jit
def _zero_idle(active, number_density, pressure):
    i = cuda.grid(1)
    if i < active.shape[0] and not active[i]:
        number_density[i] = 0.0
        pressure[i] = 0.0


class DeviceParticles:
    """Device arrays of a particle state plus the work buffers of the double-buffered step."""

    def __init__(self, state: ParticleState):
        self.arrays = {name: cuda.to_device(np.ascontiguousarray(getattr(state, name)))
                       for name in FIELDS}
        self._allocate_work()
        self.layout_version = 0  # bumped when particles are reordered, added or removed
        self.step_version = 0  # bumped when the moving fields change

    @property
    def size(self) -> int:
        return self.arrays["position"].shape[0]

    def __getattr__(self, name):
        # The fields read as attributes (particles.position), like a ParticleState's.
        arrays = self.__dict__.get("arrays")
        if arrays is not None and name in arrays:
            return arrays[name]
        raise AttributeError(name)

    def _allocate_work(self) -> None:
        n = self.size
        self.position_work = cuda.device_array((n, 3))
        self.velocity_work = cuda.device_array((n, 3))
        self.acceleration = cuda.to_device(np.zeros((n, 3)))  # predict leaves it zero
        self._key = cuda.device_array(n, np.int64)

    def extend(self, added: ParticleState) -> None:
        """Append particles (a small host batch: a new inflow slice) after the present ones;
        the present ones are copied on the device, only the batch crosses the bus."""
        n, m = self.size, added.size
        for name in FIELDS:
            source = self.arrays[name]
            target = cuda.device_array((n + m,) + source.shape[1:], source.dtype)
            target[:n].copy_to_device(source)
            target[n:].copy_to_device(np.ascontiguousarray(getattr(added, name),
                                                           dtype=source.dtype))
            self.arrays[name] = target
        self._allocate_work()
        self.layout_version += 1

    def swap(self, name: str) -> None:
        """The field ``name`` and its work array change places (the double buffer)."""
        work = f"{name}_work"
        self.arrays[name], self.__dict__[work] = self.__dict__[work], self.arrays[name]

    def host_field(self, name: str) -> np.ndarray:
        return self.arrays[name].copy_to_host()


class Reorder:
    """Drop the particles that left the box (or were removed), wrap periodic axes and sort
    by (fluid first, cell), stably: the CPU stepper's ``_rebuild`` order."""

    def __init__(self, domain: Domain, grid):
        self.domain = domain
        self.cells = int(np.prod(grid.shape))
        self._domain = tuple(cuda.to_device(np.asarray(a, dtype=dtype)) for a, dtype in
                             ((domain.lower, np.float64), (domain.upper, np.float64),
                              (domain.periodic, np.uint8)))
        self._grid = tuple(cuda.to_device(np.ascontiguousarray(a)) for a in
                           (grid.lower, grid.cell_size, grid.shape))
        self._sort = CountingSort(2 * self.cells + 1, 0)
        self._tally = cuda.device_array(1, np.int64)

    def __call__(self, particles: DeviceParticles) -> tuple[np.ndarray, np.ndarray] | None:
        """Reorder ``particles`` in place; returns (ids, positions) of the fluid particles
        that left the box, or None if none did."""
        n = particles.size
        gone = 2 * self.cells
        self._tally.copy_to_device(np.zeros(1, dtype=np.int64))
        key = particles._key
        _classify[blocks(n), THREADS](particles.position, particles.kind, *self._domain,
                                      *self._grid, self.cells, key, self._tally)
        self._sort.sort(key, unsorted_key=gone)
        start = self._sort.bucket_start
        kept = int(start[gone:gone + 1].copy_to_host()[0])
        escaped_count = int(self._tally.copy_to_host()[0])
        escaped = None
        if escaped_count:  # rare (the run is failing): find them on the host
            position = particles.host_field("position")
            leaving = self.domain.outside(position) & (particles.host_field("kind") == FLUID)
            escaped = (particles.host_field("id")[leaving], position[leaving])
        order = self._sort.order[:kept]
        for name in FIELDS:
            source = particles.arrays[name]
            target = cuda.device_array((kept,) + source.shape[1:], source.dtype)
            if source.ndim == 2:
                _gather_rows[blocks(kept), THREADS](order, source, target)
            else:
                _gather[blocks(kept), THREADS](order, source, target)
            particles.arrays[name] = target
        if kept != n:
            particles._allocate_work()
        particles.layout_version += 1
        return escaped


def zero_idle(particles: DeviceParticles, active) -> None:
    """Particles beyond reach of the flow take part in no sum until the next rebuild."""
    _zero_idle[blocks(particles.size), THREADS](active, particles.number_density,
                                                particles.pressure)


class _Fetched:
    """A ``ParticleState`` field of a ``HostState``: copied from the device when read."""

    def __init__(self, name: str):
        self.name = name

    def __get__(self, view, owner=None):
        if view is None:
            return self
        return view._fetch(self.name)

    def __set__(self, view, value):
        raise AttributeError(f"{self.name} of a CUDA stepper's state is read-only: it is a copy "
                             f"of the device state")


class HostState(ParticleState):
    """Read-only host copy of a ``DeviceParticles``, copied field by field when a field is
    read after it changed on the device (once per step at most): output writers and health
    checks that read a few fields, or none, cost no copy of the rest.

    The arrays are read-only: changing them would not change the device state.
    """

    def __init__(self, particles: DeviceParticles):
        self._particles = particles
        self._cache: dict[str, tuple[tuple[int, int], np.ndarray]] = {}

    def _fetch(self, name: str) -> np.ndarray:
        p = self._particles
        version = (p.layout_version, p.step_version if name in MOVING_FIELDS else 0)
        cached = self._cache.get(name)
        if cached is None or cached[0] != version:
            array = p.host_field(name)
            array.flags.writeable = False
            cached = (version, array)
            self._cache[name] = cached
        return cached[1]

    @property
    def size(self) -> int:
        return self._particles.size

    def take(self, index: np.ndarray) -> None:
        raise TypeError("the state of a CUDA stepper is a read-only copy of the device state")

    def __repr__(self) -> str:
        return f"HostState({self.size} particles on the device)"


for _name in FIELDS:
    setattr(HostState, _name, _Fetched(_name))
