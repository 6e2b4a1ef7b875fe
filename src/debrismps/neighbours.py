"""Neighbour search: a uniform cell list that feeds a Verlet neighbour list with a skin.

Particles are sorted by cell at every rebuild so that neighbours sit close in memory. The list
holds every pair closer than ``re + skin`` and stays valid until some particle has moved far
enough to close the skin; the kernels test ``r < re`` themselves. The list is stored in
compressed-row form: the neighbours of particle i are ``neighbours[start[i]:start[i+1]]``.

Built with the particles' kinds, each particle's list holds its moving neighbours first, then
its no-slip wall neighbours, then its free-slip ones: the kernels that mirror velocity and
stress at free-slip walls take those in a loop of their own
(``operators.wall_rules.slip_neighbours_from``), so that their main loop has no wall branch and
vectorises, and a rule that needs only the no-slip walls (the nearest wall's plane) scans only
them (``operators.wall_rules.noslip_neighbours_from``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from .domain import Domain
from .fastmath import FAST_MATH
from .kinds import REMOVED, WALL_NOSLIP, WALL_SLIP
from .operators.kernel import weight
from .operators.pair import pair_vector, rint, wrap


@dataclass(frozen=True)
class Neighbourhood:
    """A neighbour list on the host with the kernel constants and the fluid particles: what
    the measurements (``analysis``) take from either stepper."""

    start: np.ndarray
    neighbours: np.ndarray
    re: float
    n0: float
    lam: float
    period: np.ndarray
    fluid: np.ndarray  # indices of the fluid particles


@dataclass
class CellGrid:
    lower: np.ndarray
    cell_size: np.ndarray
    shape: np.ndarray
    offsets: np.ndarray  # (3, 2k + 1) candidate cell offsets per axis
    offset_count: np.ndarray  # (3,) how many of the offsets are used per axis

    @classmethod
    def for_domain(cls, domain: Domain, cutoff: float, cells_per_cutoff: int = 2) -> "CellGrid":
        """Cells at least ``cutoff / cells_per_cutoff`` wide, searched ``cells_per_cutoff``
        cells each way. Half-cutoff cells (the default) test 125 (c/2)^3 = 15.6 c^3 of
        volume per particle instead of 27 c^3: 1.7 times fewer candidates."""
        k = cells_per_cutoff
        length = domain.length
        shape = np.maximum(1, np.floor(k * length / cutoff)).astype(np.int64)
        offsets = np.zeros((3, 2 * k + 1), dtype=np.int64)
        count = np.zeros(3, dtype=np.int64)
        for axis in range(3):
            if domain.periodic[axis] and shape[axis] < 2 * k + 1:
                # Too few cells across a periodic axis for distinct offsets: visit each once.
                used = list(range(shape[axis]))
            else:
                used = list(range(-k, k + 1))
            offsets[axis, : len(used)] = used
            count[axis] = len(used)
        return cls(np.asarray(domain.lower, dtype=np.float64), length / shape, shape, offsets, count)


@njit(inline="always", cache=True)
def cell_of(position, lower, cell_size, shape, i):
    """Index of the cell that holds particle i (clamped into the grid)."""
    cx = min(max(int((position[i, 0] - lower[0]) / cell_size[0]), 0), shape[0] - 1)
    cy = min(max(int((position[i, 1] - lower[1]) / cell_size[1]), 0), shape[1] - 1)
    cz = min(max(int((position[i, 2] - lower[2]) / cell_size[2]), 0), shape[2] - 1)
    return (cx * shape[1] + cy) * shape[2] + cz


@njit(parallel=True, cache=True)
def _cell_index(position, lower, cell_size, shape, out):
    for i in prange(position.shape[0]):
        out[i] = cell_of(position, lower, cell_size, shape, i)


@njit(inline="always", cache=True)
def _neighbour_cell(c, offset, n, periodic):
    """Cell index along one axis after an offset, or -1 if it is outside a closed box."""
    c = c + offset
    if periodic:
        return c % n
    if c < 0 or c >= n:
        return -1
    return c


COUNT = 0  # count the neighbours of each target
MARK = 1  # count them and mark every particle reached
FILL = 2  # write them into the list
FILL_AND_MARK = 3  # write them and mark every particle reached (``_scan_pairs`` only)
CANDIDATES = 4  # count the candidates, a bound on the neighbours, without testing them

CHUNK = 256  # particles per work item of the displacement extent
# Targets per scan of the list build: bounds its scratch to about 4 kB per target (each
# holds one slot per candidate, about 3 per neighbour).
BLOCK = 16384


@njit(inline="always", cache=True)
def is_fixed_at(kind, i):
    """Whether particle i is fixed: a wall particle, which keeps its place for the whole run.
    The others move (fluid; inlet, carried at the inflow velocity; retired, parked).

    Both tests are made, not short-circuited: a loop over particles that calls this with
    ``or`` ran 40 times slower (2.0 against 0.05 ms over 123 000 particles)."""
    return (kind[i] == WALL_NOSLIP) | (kind[i] == WALL_SLIP)


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def _scan_range(by_cell, cell_position, first, last, i, xi, yi, zi, period, cutoff2, mode,
                buffer, found, reached):
    """Test the candidates ``first:last`` of the cell order against particle i at (xi, yi,
    zi); returns the new count.

    The candidates' positions are read from ``cell_position``, a copy in cell order, so one
    row of cells is one contiguous read. Counting and filling do not branch on the distance
    test (a hit adds 1 or 0 to the count; the fill writes every candidate to the buffer and
    keeps it only if it is a hit): about three candidates in four are rejected, in no
    predictable order.
    """
    if mode == CANDIDATES:
        return found + (last - first)
    for m in range(first, last):
        dx = wrap(cell_position[m, 0] - xi, period[0])
        dy = wrap(cell_position[m, 1] - yi, period[1])
        dz = wrap(cell_position[m, 2] - zi, period[2])
        j = by_cell[m]
        hit = (dx * dx + dy * dy + dz * dz < cutoff2) & (j != i)
        if mode == FILL:
            buffer[found] = j
        elif mode == MARK:
            if hit:
                reached[j] = 1  # threads may write the same 1 twice: harmless
        found += hit
    return found


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def scan_cells_at(position, cell, cell_start, by_cell, cell_position, shape, offsets,
                  offset_count, period, cutoff2, mode, buffer, found, reached, i):
    """The candidate search of ``_scan_pairs`` for one particle i, for kernels that give each
    particle a thread of its own (the CUDA backend); returns ``found`` advanced by the
    number of neighbours.

    ``FILL`` writes to ``buffer[found:]`` and one slot past the last neighbour, so each
    particle needs a slot more than it has neighbours; ``_scan_pairs`` hands one buffer to
    each chunk of targets.
    """
    c = cell[i]
    cz = c % shape[2]
    cy = (c // shape[2]) % shape[1]
    cx = c // (shape[1] * shape[2])
    xi = position[i, 0]
    yi = position[i, 1]
    zi = position[i, 2]
    for a in range(offset_count[0]):
        nx = _neighbour_cell(cx, offsets[0, a], shape[0], period[0] > 0.0)
        if nx < 0:
            continue
        for b in range(offset_count[1]):
            ny = _neighbour_cell(cy, offsets[1, b], shape[1], period[1] > 0.0)
            if ny < 0:
                continue
            row = (nx * shape[1] + ny) * shape[2]
            if period[2] > 0.0:  # cells along z may wrap: visit them one by one
                for d in range(offset_count[2]):
                    other = row + _neighbour_cell(cz, offsets[2, d], shape[2], True)
                    found = _scan_range(by_cell, cell_position, cell_start[other],
                                        cell_start[other + 1], i, xi, yi, zi, period, cutoff2,
                                        mode, buffer, found, reached)
            else:  # the z cells of one (x, y) row are contiguous: one range
                low = max(cz + offsets[2, 0], 0)
                high = min(cz + offsets[2, offset_count[2] - 1], shape[2] - 1)
                found = _scan_range(by_cell, cell_position, cell_start[row + low],
                                    cell_start[row + high + 1], i, xi, yi, zi, period, cutoff2,
                                    mode, buffer, found, reached)
    return found


@njit(inline="always", cache=True)
def pack_walls_last(kind, source, first, count, target, slot):
    """Copy the neighbours ``source[first:first + count]`` to ``target[slot:]`` in three groups,
    each in search order: the moving particles, the no-slip wall particles, the free-slip
    wall particles."""
    for k in range(first, first + count):
        j = source[k]
        if kind[j] != WALL_SLIP and kind[j] != WALL_NOSLIP:
            target[slot] = j
            slot += 1
    for k in range(first, first + count):
        j = source[k]
        if kind[j] == WALL_NOSLIP:
            target[slot] = j
            slot += 1
    for k in range(first, first + count):
        j = source[k]
        if kind[j] == WALL_SLIP:
            target[slot] = j
            slot += 1


@njit(parallel=True, fastmath=FAST_MATH, cache=True)
def _scan_pairs(position, cell, cell_start, by_cell, cell_position, moving_start,
                moving_by_cell, moving_position, shape, offsets, offset_count, period, cutoff,
                targets, count, mode, reached, kind, capacity, slot, scratch):
    """For each target ``t``, particle ``targets[t]``: count[t] = its candidates
    (``CANDIDATES``) or its neighbours (``COUNT``, ``MARK``: also sets ``reached[j]`` for every
    neighbour j); ``FILL`` and ``FILL_AND_MARK`` also write them to ``scratch[slot[t]:]``,
    the wall particles (by ``kind``) after the moving ones (``pack_walls_last``). Each work
    item of ``CHUNK`` targets searches into one buffer of ``capacity`` slots, more than any of
    its targets has candidates.

    A fixed target (``is_fixed_at``) searches the cells of the ``moving_*`` grid, a moving
    one those of the whole: a wall lists its moving neighbours only, and the walls around
    it, which are most of its candidates, are not searched at every build."""
    cutoff2 = cutoff * cutoff
    fills = mode == FILL or mode == FILL_AND_MARK
    chunks = (targets.shape[0] + CHUNK - 1) // CHUNK
    for chunk in prange(chunks):
        buffer = np.empty(capacity if fills else 1, dtype=np.int32)
        for t in range(chunk * CHUNK, min((chunk + 1) * CHUNK, targets.shape[0])):
            i = targets[t]
            alone = is_fixed_at(kind, i)
            found = scan_cells_at(position, cell, moving_start if alone else cell_start,
                                  moving_by_cell if alone else by_cell,
                                  moving_position if alone else cell_position, shape,
                                  offsets, offset_count, period, cutoff2,
                                  FILL if fills else mode, buffer, 0, reached, i)
            if mode == FILL_AND_MARK:
                # Marked from the list, not in the search: a store per neighbour instead of
                # a branch per candidate.
                for k in range(found):
                    reached[buffer[k]] = 1
            if fills:
                pack_walls_last(kind, buffer, 0, found, scratch, slot[t])
            count[t] = found


@njit(parallel=True, cache=True)
def _copy_lists(scratch, slot, count, place, neighbours):
    """neighbours[place[t]:place[t] + count[t]] = scratch[slot[t]:slot[t] + count[t]]."""
    for t in prange(slot.shape[0]):
        for k in range(count[t]):
            neighbours[place[t] + k] = scratch[slot[t] + k]


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def displacement_at(position, reference, period, i):
    """How far particle i has moved since ``reference`` was taken, as a vector (minimum
    image on periodic axes)."""
    d0 = position[i, 0] - reference[i, 0]
    d1 = position[i, 1] - reference[i, 1]
    d2 = position[i, 2] - reference[i, 2]
    if period[0] > 0.0:
        d0 -= period[0] * rint(d0 / period[0])
    if period[1] > 0.0:
        d1 -= period[1] * rint(d1 / period[1])
    if period[2] > 0.0:
        d2 -= period[2] * rint(d2 / period[2])
    return d0, d1, d2


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def displacement2_at(position, reference, period, i):
    """Squared distance particle i has moved since ``reference`` was taken."""
    d0, d1, d2 = displacement_at(position, reference, period, i)
    return d0 * d0 + d1 * d1 + d2 * d2


# The box of the moving particles' displacements starts empty: each bound at -UNREACHED. A
# finite sentinel, since fast math assumes no infinities.
UNREACHED = 1e300


@njit(parallel=True, fastmath=FAST_MATH, cache=True)
def _chunk_extents(position, reference, period, kind, targets):
    """Per chunk of the particles ``targets``, over the displacements d_i since ``reference``
    was taken: the largest |d_i|^2 (at least 0); -lowest and highest d_i per axis over the
    moving ones (not ``is_fixed_at``; -UNREACHED if the chunk has none); 1 if the chunk holds
    a fixed particle, else 0. Removed particles, parked far from all the others until the
    next rebuild, do not count."""
    n = targets.shape[0]
    chunks = (n + CHUNK - 1) // CHUNK
    # Filled in the loop: an array expression here would compile as a parallel loop of its own.
    extent = np.empty((chunks, 8))
    for c in prange(chunks):
        extent[c, 0] = 0.0
        for k in range(1, 7):
            extent[c, k] = -UNREACHED
        extent[c, 7] = 0.0
        for t in range(c * CHUNK, min((c + 1) * CHUNK, n)):
            i = targets[t]
            if kind[i] != REMOVED:
                d0, d1, d2 = displacement_at(position, reference, period, i)
                extent[c, 0] = max(extent[c, 0], d0 * d0 + d1 * d1 + d2 * d2)
                if is_fixed_at(kind, i):
                    extent[c, 7] = 1.0
                else:
                    extent[c, 1] = max(extent[c, 1], -d0)
                    extent[c, 2] = max(extent[c, 2], -d1)
                    extent[c, 3] = max(extent[c, 3], -d2)
                    extent[c, 4] = max(extent[c, 4], d0)
                    extent[c, 5] = max(extent[c, 5], d1)
                    extent[c, 6] = max(extent[c, 6], d2)
    return extent


def displacement_extent(position, reference, period, kind, targets):
    """(largest |d_i|, lowest d_i per axis and highest d_i per axis over the moving
    particles, whether any particle is fixed) over the displacements d_i of the particles
    ``targets`` since ``reference`` was taken (``_chunk_extents``)."""
    top = _chunk_extents(position, reference, period, kind, targets).max(axis=0,
                                                                          initial=-UNREACHED)
    return np.sqrt(max(top[0], 0.0)), -top[1:4], top[4:7], bool(top[7] > 0.0)


def spread_of_displacements(moved: float, lower, upper) -> float:
    """R such that every moving particle lies within R of one common displacement c.

    Two particles i and j have come closer by at most |d_i - d_j| <= |d_i - c| + |d_j - c|,
    for any vector c. With c = 0, R is the largest displacement ``moved``; with c the centre
    of the box [lower, upper] of the moving particles' displacements, R is the box's
    half-diagonal, far less when the flow moves as a whole. Either bound holds, so the
    smaller; an empty box (no moving particle) gives ``moved``.
    """
    lower = np.asarray(lower, dtype=np.float64)
    upper = np.asarray(upper, dtype=np.float64)
    if np.any(upper < lower):
        return float(moved)
    half = 0.5 * (upper - lower)
    return min(float(moved), float(np.sqrt(np.dot(half, half))))


def skin_may_close(moved: float, lower, upper, fixed: bool, advance: float,
                   skin: float) -> bool:
    """True if two particles could come within ``re`` without being listed, with the
    displacements since the build summed up as in ``displacement_extent`` and ``advance``,
    how far a particle may move farther in the coming step.

    Two moving particles lie within R (``spread_of_displacements``) of a common
    displacement and may both advance: they close by at most 2 (R + advance). A moving
    particle and a fixed one (a wall, d = 0) close by at most ``moved`` + advance: the
    fixed one does not advance. Two fixed ones do not close. One rule 2 (R + advance) for
    every pair, R over all particles, rebuilt the 5 mm water flume every 5.7 steps instead
    of every 7.1 (docs/performance.md).
    """
    spread = spread_of_displacements(moved, lower, upper)
    return (2.0 * (spread + advance) >= skin) or (fixed and moved + advance >= skin)


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def fixed_part_at(position, kind, start, neighbours, re, period, i):
    """For particle i's listed neighbours: the number density its fixed ones give it (0 if
    i moves) and how many of them its list keeps (``keep_in_row``)."""
    density = 0.0
    kept = 0
    fixed_row = is_fixed_at(kind, i)
    for k in range(start[i], start[i + 1]):
        j = neighbours[k]
        _, _, _, r2 = pair_vector(position, i, j, period)
        dropped = fixed_row and is_fixed_at(kind, j)
        density += weight(math.sqrt(r2), re) if dropped else 0.0
        kept += 0 if dropped else 1
    return density, kept


@njit(inline="always", cache=True)
def keep_in_row(kind, start, neighbours, kept_start, kept, i):
    """Copy particle i's list into ``kept[kept_start[i]:]``, in order, leaving out the fixed
    neighbours of a fixed particle."""
    slot = kept_start[i]
    fixed_row = is_fixed_at(kind, i)
    for k in range(start[i], start[i + 1]):
        j = neighbours[k]
        if not (fixed_row and is_fixed_at(kind, j)):
            kept[slot] = j
            slot += 1


@njit(parallel=True, fastmath=FAST_MATH, cache=True)
def _fixed_parts(position, kind, start, neighbours, re, period, targets, fixed_density):
    for t in prange(targets.shape[0]):
        fixed_density[t], _ = fixed_part_at(position, kind, start, neighbours, re, period,
                                            targets[t])


_NO_LIST = np.zeros(0, dtype=np.int32)


class _ListWriter:
    """The neighbour lists written so far, in one array that grows when it must."""

    def __init__(self, size: int):
        self.out = np.empty(size, dtype=np.int32)
        self.used = 0

    def room(self, size: int) -> int:
        """The place of ``size`` more entries, made room for."""
        if self.used + size > self.out.size:
            grown = np.empty(max(2 * self.out.size, self.used + size), dtype=np.int32)
            grown[:self.used] = self.out[:self.used]
            self.out = grown
        place = self.used
        self.used += size
        return place

    def written(self) -> np.ndarray:
        return self.out[:self.used]


def _fill(grid: tuple, targets: np.ndarray, mode: int, reached: np.ndarray, kind: np.ndarray,
          found: np.ndarray, lists: _ListWriter) -> None:
    """List the neighbours of ``targets`` (ascending), after the lists written so far:
    ``found[i]`` gets particle i's count. Each block of targets is searched once, its lists
    written to a scratch of one slot per candidate, then copied behind the others."""
    none = np.zeros(0, dtype=np.int64)
    for first in range(0, targets.size, BLOCK):
        block = targets[first:first + BLOCK]
        candidates = np.empty(block.size, dtype=np.int64)
        _scan_pairs(*grid, block, candidates, CANDIDATES, reached, kind, 1, none, _NO_LIST)
        slot = np.zeros(block.size, dtype=np.int64)
        np.cumsum(candidates[:-1], out=slot[1:])
        scratch = np.empty(int(slot[-1] + candidates[-1]), dtype=np.int32)
        count = np.empty(block.size, dtype=np.int64)
        _scan_pairs(*grid, block, count, mode, reached, kind, int(candidates.max()) + 1, slot,
                    scratch)
        found[block] = count
        place = np.zeros(block.size, dtype=np.int64)
        np.cumsum(count[:-1], out=place[1:])
        place += lists.room(int(count.sum()))
        _copy_lists(scratch, slot, count, place, lists.out)


class ListGeometry:
    """What a Verlet list of either backend is built on: the domain, the cutoff re + skin and
    the cell grid of that cutoff."""

    def __init__(self, domain: Domain, re: float, skin: float):
        self.domain = domain
        self.re = re
        self.skin = skin
        self.cutoff = re + skin
        self.grid = CellGrid.for_domain(domain, self.cutoff)
        self.period = domain.period


class NeighbourList(ListGeometry):
    """Verlet list of all pairs within ``re + skin``, rebuilt when the skin may be closed."""

    def __init__(self, domain: Domain, re: float, skin: float):
        super().__init__(domain, re, skin)
        self.start = np.zeros(1, dtype=np.int64)
        self.neighbours = np.zeros(0, dtype=np.int32)
        self.fixed_density = np.zeros(0)
        self._known = np.zeros(0)  # fixed_density of the fixed particles by identity
        self._known_walls = (0, 0)  # how many fixed particles there were, and their ids' sum
        self._watched = np.zeros(0, dtype=np.int64)
        self._fixed_present = False
        self.reference = np.zeros((0, 3))
        self.builds = 0

    @property
    def pair_count(self) -> int:
        return int(self.start[-1])

    def sort_order(self, position: np.ndarray, group: np.ndarray | None = None) -> np.ndarray:
        """Permutation that sorts the particles by ``group`` (e.g. fluid first), then by cell.

        Stable, so ties keep their order. Keeping the fluid particles in one contiguous, cell
        sorted block balances the fluid-only passes between threads.
        """
        cell = np.empty(position.shape[0], dtype=np.int64)
        g = self.grid
        _cell_index(position, g.lower, g.cell_size, g.shape, cell)
        if group is not None:
            cell += group.astype(np.int64) * int(np.prod(g.shape))
        return np.argsort(cell, kind="stable")

    def build(self, position: np.ndarray, moving: np.ndarray | None = None,
              kind: np.ndarray | None = None, ids: np.ndarray | None = None) -> None:
        """Build the list for ``position`` (any order; sorted by cell is faster).

        With a ``moving`` mask, only moving particles and the fixed ones within the cutoff of
        a moving particle get a list: a fixed particle farther away cannot come within ``re``
        of anything before the next rebuild, so it takes part in no sum (``self.active``).
        With the particles' ``kind``, every list holds the moving particles, then the no-slip
        walls, then the free-slip walls, as the kernels that treat walls apart need (the
        module docstring). With both, a fixed
        particle's list holds its moving neighbours only, and ``fixed_density`` the part of
        its number density that the fixed ones give (``_fixed_densities``); with the
        particles' ``ids`` as well, that part is summed once per particle, not per build.
        """
        g = self.grid
        n = position.shape[0]
        cell = np.empty(n, dtype=np.int64)
        _cell_index(position, g.lower, g.cell_size, g.shape, cell)
        by_cell = np.argsort(cell, kind="stable")
        whole = self._cells(position, cell, by_cell)
        if kind is None:
            kind = np.zeros(n, dtype=np.int8)  # no slip walls: lists in search order
        fixed = (kind == WALL_NOSLIP) | (kind == WALL_SLIP)
        # A fixed particle searches the moving ones only, where the kinds say which are fixed.
        split = moving is not None and fixed.any()
        grid = (position, cell) + whole + (
            self._cells(position, cell, by_cell[~fixed[by_cell]]) if split else whole) + (
            g.shape, g.offsets, g.offset_count, self.period, self.cutoff)
        found = np.zeros(n, dtype=np.int64)
        lists = _ListWriter(int(1.1 * self.pair_count) + 1)
        if moving is None:
            active = np.ones(n, dtype=np.bool_)
            _fill(grid, np.arange(n), FILL, np.zeros(0, dtype=np.uint8), kind, found, lists)
        else:
            # The moving particles that lead the order (the stepper sorts the fluid first) are
            # listed in the scan that marks the fixed ones they reach; the other moving ones
            # (inlets) only mark. Then every other particle with a list is listed in order.
            leading = n if moving.all() else int(np.argmin(moving))
            reached = np.zeros(n, dtype=np.uint8)
            _fill(grid, np.arange(leading), FILL_AND_MARK, reached, kind, found, lists)
            others = np.flatnonzero(moving[leading:]) + leading
            _scan_pairs(*grid, others, np.empty(others.size, dtype=np.int64), MARK, reached, kind,
                        1, np.zeros(0, dtype=np.int64), _NO_LIST)
            active = moving | reached.view(np.bool_)
            _fill(grid, np.flatnonzero(active[leading:]) + leading, FILL, reached, kind, found,
                  lists)
        start = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(found, out=start[1:])
        self.start, self.neighbours = start, lists.written()
        self.fixed_density = np.zeros(n)
        if split:
            self._fixed_densities(position, kind, cell, by_cell, fixed, active, ids)
        self.active = active
        # The skin test looks at the moving particles only: a fixed one has not moved.
        self._watched = np.arange(n) if moving is None else np.flatnonzero(moving)
        self._fixed_present = moving is not None and not moving.all()
        self.reference = position.copy()
        self.builds += 1

    def _cells(self, position, cell, by_cell) -> tuple:
        """The grid's cells over the particles ``by_cell`` (in cell order): where each cell's
        run starts, the particles, and their positions in that order."""
        counts = np.bincount(cell[by_cell], minlength=int(np.prod(self.grid.shape)))
        cell_start = np.zeros(counts.size + 1, dtype=np.int64)
        np.cumsum(counts, out=cell_start[1:])
        return cell_start, by_cell, position[by_cell]

    def _fixed_densities(self, position, kind, cell, by_cell, fixed, active, ids) -> None:
        """``fixed_density`` of the listed fixed particles: the number density their fixed
        neighbours give them. Neither moves, so it is each particle's for the whole run:
        with ``ids`` it is summed for every fixed particle at the first build (and again
        only if the fixed particles change) and kept by identity."""
        rows = np.flatnonzero(active & fixed)
        if ids is None:
            self.fixed_density[rows] = self._summed_fixed(position, kind, cell, by_cell, fixed,
                                                          rows)
            return
        walls = (int(fixed.sum()), int(ids[fixed].sum()))
        if walls != self._known_walls:
            every = np.flatnonzero(fixed)
            self._known = np.zeros(int(ids[every].max()) + 1)
            self._known[ids[every]] = self._summed_fixed(position, kind, cell, by_cell, fixed,
                                                         every)
            self._known_walls = walls
        self.fixed_density[rows] = self._known[ids[rows]]

    def _summed_fixed(self, position, kind, cell, by_cell, fixed, targets) -> np.ndarray:
        """The number density the fixed particles give each of ``targets``, from a search of
        the fixed ones alone, ``BLOCK`` targets at a time. Walls keep their order among
        themselves from build to build (the sort is stable and they stay in their cells), so
        each sum is the one over a whole list, term for term and in the same order."""
        walls = self._cells(position, cell, by_cell[fixed[by_cell]])
        g = self.grid
        grid = (position, cell) + walls + walls + (g.shape, g.offsets, g.offset_count,
                                                   self.period, self.cutoff)
        n = position.shape[0]
        density = np.empty(targets.size)
        for first in range(0, targets.size, BLOCK):
            block = targets[first:first + BLOCK]
            found = np.zeros(n, dtype=np.int64)
            lists = _ListWriter(64 * block.size + 1)
            _fill(grid, block, FILL, np.zeros(0, dtype=np.uint8), kind, found, lists)
            start = np.zeros(n + 1, dtype=np.int64)
            np.cumsum(found, out=start[1:])
            _fixed_parts(position, kind, start, lists.written(), self.re, self.period, block,
                         density[first:first + BLOCK])
        return density

    def needs_rebuild(self, position: np.ndarray, advance: float,
                      kind: np.ndarray | None = None) -> bool:
        """True if two particles could come within ``re`` without being listed.

        ``advance`` bounds how far any particle moves during the coming step
        (``skin_may_close`` gives the rule).
        """
        if position.shape[0] != self.reference.shape[0]:
            return True
        if kind is None:
            kind = np.zeros(position.shape[0], dtype=np.int8)
        moved, lower, upper, fixed = displacement_extent(position, self.reference, self.period,
                                                         kind, self._watched)
        return skin_may_close(moved, lower, upper, fixed or self._fixed_present, advance,
                              self.skin)
