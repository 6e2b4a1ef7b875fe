"""The Verlet neighbour list on the device, built like ``debrismps.neighbours.NeighbourList``.

The same cell grid (half-cutoff cells), the same candidate search (``scan_cells_at``, which
runs ``_scan_range`` of the CPU build) and the same rule for which fixed particles get a list,
so the list holds the same pairs, in the same order, as the CPU's. One build:

1. cell of every particle, a stable counting sort by cell (``CountingSort``): ``by_cell``,
   ``cell_start`` and the positions in cell order;
2. count pass: moving particles count their neighbours and mark the fixed ones they reach;
   then the reached fixed particles count theirs;
3. prefix sum of the counts: ``start`` (compressed rows, as on the CPU);
4. fill pass into a scratch list with one spare slot per particle (the search writes one
   candidate past the last neighbour), then a copy into the packed list, the moving
   neighbours first, then the no-slip and the free-slip walls (``pack_walls_last``, as the
   CPU's fill);
5. each fixed particle's fixed neighbours left out and their share of its number density
   summed (``fixed_part_at``), a prefix sum of the counts kept, and the kept lists copied
   (``keep_in_row``). The CPU gets the same lists by searching only the moving particles
   for a fixed target, and sums the fixed share once per run (``NeighbourList.build``); on
   the device the whole search and the compaction are kept, as a few kernels per build.

The host reads back two numbers per build, the pair counts before and after step 5, to size
the lists.
"""

from __future__ import annotations

import numpy as np
from numba import cuda

from ..domain import Domain
from ..neighbours import (COUNT, FILL, MARK, ListGeometry, cell_of, fixed_part_at,
                          is_fixed_at, keep_in_row, pack_walls_last, scan_cells_at)
from .device import THREADS, blocks, shared
from .scan import Scan
from .sort import CountingSort, fill

_cell_of = shared(cell_of)
_scan_cells_at = shared(scan_cells_at)
_pack_walls_last = shared(pack_walls_last)
_fixed_part_at = shared(fixed_part_at)
_is_fixed_at = shared(is_fixed_at)
_keep_in_row = shared(keep_in_row)


@cuda.jit
def _cells(position, lower, cell_size, shape, cell):
    i = cuda.grid(1)
    if i < position.shape[0]:
        cell[i] = _cell_of(position, lower, cell_size, shape, i)


@cuda.jit
def _in_cell_order(position, by_cell, cell_position):
    m = cuda.grid(1)
    if m < position.shape[0]:
        j = by_cell[m]
        for a in range(3):
            cell_position[m, a] = position[j, a]


@cuda.jit(device=True)
def _is_moving(kind, i):
    # Retired particles (REMOVED) were fluid when the list was built: a rebuild from a
    # checkpoint's reference lists them as then (the CPU's ``restore`` does the same).
    return not _is_fixed_at(kind, i)


@cuda.jit
def _count_moving(position, kind, cell, cell_start, by_cell, cell_position, shape, offsets,
                  offset_count, period, cutoff2, no_buffer, reached, count):
    i = cuda.grid(1)
    if i < position.shape[0] and _is_moving(kind, i):
        count[i] = _scan_cells_at(position, cell, cell_start, by_cell, cell_position, shape,
                                  offsets, offset_count, period, cutoff2, MARK, no_buffer, 0,
                                  reached, i)


@cuda.jit
def _count_fixed(position, kind, cell, cell_start, by_cell, cell_position, shape, offsets,
                 offset_count, period, cutoff2, no_buffer, reached, count, active):
    """Count for the fixed particles a moving one reached; every other fixed one gets no
    list (it cannot come within re of anything before the next build)."""
    i = cuda.grid(1)
    if i < position.shape[0]:
        moving = _is_moving(kind, i)
        if not moving:
            count[i] = 0
            if reached[i]:
                count[i] = _scan_cells_at(position, cell, cell_start, by_cell, cell_position,
                                          shape, offsets, offset_count, period, cutoff2, COUNT,
                                          no_buffer, 0, reached, i)
        active[i] = 1 if moving or reached[i] else 0


@cuda.jit
def _fill(position, cell, cell_start, by_cell, cell_position, shape, offsets, offset_count,
          period, cutoff2, start, active, no_marks, scratch):
    i = cuda.grid(1)
    if i < position.shape[0] and active[i]:
        _scan_cells_at(position, cell, cell_start, by_cell, cell_position, shape, offsets,
                       offset_count, period, cutoff2, FILL, scratch, start[i] + i, no_marks, i)


@cuda.jit
def _pack(kind, start, scratch, neighbours):
    i = cuda.grid(1)
    if i < start.shape[0] - 1:
        first = start[i]
        _pack_walls_last(kind, scratch, first + i, start[i + 1] - first, neighbours, first)


@cuda.jit
def _fixed_parts(position, kind, start, neighbours, re, period, fixed_density, kept):
    i = cuda.grid(1)
    if i < kind.shape[0]:
        fixed_density[i], kept[i] = _fixed_part_at(position, kind, start, neighbours, re,
                                                   period, i)


@cuda.jit
def _keep_in_rows(kind, start, neighbours, kept_start, kept):
    i = cuda.grid(1)
    if i < kind.shape[0]:
        _keep_in_row(kind, start, neighbours, kept_start, kept, i)


@cuda.jit
def _copy_rows(source, target):
    i = cuda.grid(1)
    if i < source.shape[0]:
        for a in range(source.shape[1]):
            target[i, a] = source[i, a]


class DeviceNeighbourList(ListGeometry):
    """Device counterpart of ``NeighbourList``: ``start``, ``neighbours``, ``active`` and
    ``reference`` are device arrays; ``host()`` copies the list to the host."""

    def __init__(self, domain: Domain, re: float, skin: float):
        super().__init__(domain, re, skin)
        self.cells = int(np.prod(self.grid.shape))
        self.builds = 0
        self.pair_count = 0
        g = self.grid
        self._grid = tuple(cuda.to_device(np.ascontiguousarray(a)) for a in
                           (g.lower, g.cell_size, g.shape, g.offsets, g.offset_count))
        self._period = cuda.to_device(self.period)
        self._sort = CountingSort(self.cells, 0)
        self._scan = Scan()
        self._no_buffer = cuda.device_array(1, np.int32)
        self._no_marks = cuda.device_array(1, np.uint8)
        self._size = -1
        self.neighbours = cuda.device_array(0, np.int32)
        self._full = cuda.device_array(0, np.int32)  # the lists before the fixed pairs go
        self._scratch = cuda.device_array(0, np.int32)
        self._host: tuple | None = None

    def _allocate(self, n: int) -> None:
        self.cell = cuda.device_array(n, np.int64)
        self.cell_position = cuda.device_array((n, 3))
        self.count = cuda.device_array(n, np.int32)
        self.reached = cuda.device_array(n, np.uint8)
        self.active = cuda.device_array(n, np.uint8)
        self.start = cuda.device_array(n + 1, np.int64)
        self.full_start = cuda.device_array(n + 1, np.int64)
        self.fixed_density = cuda.device_array(n)
        self.reference = cuda.device_array((n, 3))
        self._size = n

    def build(self, position, kind) -> None:
        """Build the list for ``position`` (device arrays; any order, cell order is faster)."""
        n = position.shape[0]
        if n != self._size:
            self._allocate(n)
        lower, cell_size, shape, offsets, offset_count = self._grid
        grid, threads = blocks(n), THREADS
        _cells[grid, threads](position, lower, cell_size, shape, self.cell)
        self._sort.sort(self.cell)
        by_cell = self._sort.order[:n]
        cell_start = self._sort.bucket_start
        _in_cell_order[grid, threads](position, by_cell, self.cell_position)
        search = (position, kind, self.cell, cell_start, by_cell, self.cell_position, shape,
                  offsets, offset_count, self._period, self.cutoff * self.cutoff,
                  self._no_buffer)
        fill_zero(self.reached)
        _count_moving[grid, threads](*search, self.reached, self.count)
        _count_fixed[grid, threads](*search, self.reached, self.count, self.active)
        full_start = self.full_start
        self._scan(self.count, n, full_start)
        pairs = int(full_start[n:].copy_to_host()[0])  # read back to size the list
        if self._full.shape[0] < pairs:
            self._full = cuda.device_array(int(pairs * 1.2) + 1, np.int32)
        if self._scratch.shape[0] < pairs + n:
            self._scratch = cuda.device_array(int((pairs + n) * 1.2) + 1, np.int32)
        _fill[grid, threads](position, self.cell, cell_start, by_cell, self.cell_position, shape,
                             offsets, offset_count, self._period, self.cutoff * self.cutoff,
                             full_start, self.active, self._no_marks, self._scratch)
        _pack[grid, threads](kind, full_start, self._scratch, self._full)
        # A fixed particle keeps its moving neighbours; the fixed ones give a number density
        # that stays as it is until the next build (``NeighbourList.fixed_density``).
        _fixed_parts[grid, threads](position, kind, full_start, self._full, self.re,
                                    self._period, self.fixed_density, self.count)
        self._scan(self.count, n, self.start)
        kept = int(self.start[n:].copy_to_host()[0])  # and the pairs kept
        if self.neighbours.shape[0] < kept:
            self.neighbours = cuda.device_array(int(kept * 1.2) + 1, np.int32)
        _keep_in_rows[grid, threads](kind, full_start, self._full, self.start, self.neighbours)
        _copy_rows[grid, threads](position, self.reference)
        self.pair_count = kept
        self.builds += 1
        self._host = None

    @property
    def listed_neighbours(self):
        """The packed list (a view of the first ``pair_count`` entries)."""
        return self.neighbours[:self.pair_count]

    def host(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(start, neighbours, active) on the host, copied once per build."""
        if self._host is None:
            self._host = (self.start.copy_to_host(), self.listed_neighbours.copy_to_host(),
                          self.active.copy_to_host().astype(bool))
        return self._host


def fill_zero(array) -> None:
    fill[blocks(array.shape[0]), THREADS](array, 0)
