import numpy as np
import pytest
from oracle import neighbour_sets

from debrismps.domain import Domain
from debrismps.neighbors import NeighbourList


def lists_as_sets(nl):
    return [set(nl.neighbours[nl.start[i]:nl.start[i + 1]].tolist()) for i in range(len(nl.start) - 1)]


@pytest.mark.parametrize("periodic", [(False, False, False), (True, False, False),
                                      (False, True, True), (True, True, True)])
@pytest.mark.parametrize("size", [(0.1, 0.06, 0.08), (0.1, 0.035, 0.2)])
def test_matches_brute_force(periodic, size):
    # Periodic axes down to two and one cell across exercise the de-duplicated cell offsets.
    rng = np.random.default_rng(3)
    position = rng.uniform(0, 1, (700, 3)) * size
    domain = Domain((0.0, 0.0, 0.0), size, periodic)
    cutoff = 0.017
    nl = NeighbourList(domain, re=0.015, skin=0.002)
    nl.build(position)
    assert lists_as_sets(nl) == neighbour_sets(position, domain.period, cutoff)


def test_sorting_keeps_the_pairs():
    rng = np.random.default_rng(4)
    position = rng.uniform(0, 0.1, (500, 3))
    domain = Domain((0.0, 0.0, 0.0), (0.1, 0.1, 0.1))
    nl = NeighbourList(domain, re=0.02, skin=0.0)
    order = nl.sort_order(position)
    nl.build(position[order])
    sorted_sets = lists_as_sets(nl)
    nl.build(position)
    direct = lists_as_sets(nl)
    inverse = np.empty_like(order)
    inverse[order] = np.arange(len(order))
    for k, i in enumerate(order):
        assert {order[j] for j in sorted_sets[k]} == direct[i]


def test_rebuild_when_skin_may_be_closed():
    domain = Domain((0.0, 0.0, 0.0), (0.1, 0.1, 0.1))
    position = np.random.default_rng(5).uniform(0, 0.1, (50, 3))
    nl = NeighbourList(domain, re=0.02, skin=0.004)
    nl.build(position)
    assert not nl.needs_rebuild(position, advance=0.0)
    moved = position.copy()
    moved[7, 0] += 0.0009
    assert not nl.needs_rebuild(moved, advance=0.0)  # 2 * 0.0009 < skin
    assert nl.needs_rebuild(moved, advance=0.0012)  # 2 * (0.0009 + 0.0012) > skin
    moved[7, 0] += 0.0015
    assert nl.needs_rebuild(moved, advance=0.0)
