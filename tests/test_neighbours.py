import numpy as np
import pytest
from oracle import neighbour_sets

from debrismps.domain import Domain
from debrismps.neighbours import NeighbourList


def lists_as_sets(nl):
    return [set(nl.neighbours[nl.start[i]:nl.start[i + 1]].tolist()) for i in range(len(nl.start) - 1)]


def unlisted_pairs(close, listed, active, fixed):
    """The pairs within reach that an active particle's list lacks; two fixed particles'
    pair is in no list (``NeighbourList.build``)."""
    return [(i, j) for i in np.flatnonzero(active) for j in close[i] - listed[i]
            if not (fixed[i] and fixed[j])]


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


def test_walls_come_last():
    # Built with the kinds, every list holds the same pairs in three groups, each in search
    # order: the moving particles (fluid and inlets), the no-slip walls, the free-slip walls;
    # the kernels rely on it.
    from debrismps.kinds import Kind
    from debrismps.operators.wall_rules import noslip_neighbours_from, slip_neighbours_from
    rng = np.random.default_rng(6)
    position = rng.uniform(0, 0.1, (600, 3))
    domain = Domain((0.0, 0.0, 0.0), (0.1, 0.1, 0.1), (True, False, False))
    kind = np.where(position[:, 1] < 0.03, Kind.WALL_SLIP, Kind.FLUID).astype(np.int8)
    kind[position[:, 2] < 0.02] = Kind.WALL_NOSLIP
    kind[position[:, 0] > 0.09] = Kind.INLET
    nl = NeighbourList(domain, re=0.02, skin=0.002)
    nl.build(position)
    plain = [nl.neighbours[nl.start[i]:nl.start[i + 1]].tolist() for i in range(600)]
    nl.build(position, kind=kind)
    groups = np.zeros(3, dtype=np.int64)
    for i in range(600):
        first, last = nl.start[i], nl.start[i + 1]
        listed = nl.neighbours[first:last].tolist()
        split = slip_neighbours_from(kind, nl.neighbours, first, last)
        noslip = noslip_neighbours_from(kind, nl.neighbours, first, split)
        assert listed == ([j for j in plain[i] if kind[j] in (Kind.FLUID, Kind.INLET)]
                          + [j for j in plain[i] if kind[j] == Kind.WALL_NOSLIP]
                          + [j for j in plain[i] if kind[j] == Kind.WALL_SLIP])
        assert all(kind[j] in (Kind.FLUID, Kind.INLET) for j in listed[:noslip - first])
        assert all(kind[j] == Kind.WALL_NOSLIP for j in listed[noslip - first:split - first])
        assert all(kind[j] == Kind.WALL_SLIP for j in listed[split - first:])
        groups += (noslip - first, split - noslip, last - split)
    assert np.all(groups > 0)  # every group present


def _fluid_inlets_and_walls(n, seed):
    """``n`` random particles in a 10 cm box, periodic along x: no-slip walls below 3 cm,
    slip walls beyond y = 8 cm, inlets at x < 1 cm, fluid elsewhere; the moving ones first,
    as the stepper sorts them. Returns position, kind, fixed and the domain."""
    from debrismps.kinds import Kind
    rng = np.random.default_rng(seed)
    position = rng.uniform(0, 0.1, (n, 3))
    kind = np.where(position[:, 2] < 0.03, Kind.WALL_NOSLIP, Kind.FLUID).astype(np.int8)
    kind[position[:, 1] > 0.08] = Kind.WALL_SLIP
    kind[(kind == Kind.FLUID) & (position[:, 0] < 0.01)] = Kind.INLET
    fixed = (kind == Kind.WALL_NOSLIP) | (kind == Kind.WALL_SLIP)
    domain = Domain((0.0, 0.0, 0.0), (0.1, 0.1, 0.1), (True, False, False))
    order = np.argsort(fixed, kind="stable")
    return position[order], kind[order], fixed[order], domain


def test_a_wall_lists_its_moving_neighbours_only():
    # Built with the moving particles and the kinds, a wall particle's list is its list of
    # all pairs without the walls, in the same order, and ``fixed_density`` holds the number
    # density the walls within re give it; a moving particle's list is whole.
    from oracle import weights

    position, kind, fixed, domain = _fluid_inlets_and_walls(700, seed=12)
    re = 0.012
    nl = NeighbourList(domain, re=re, skin=0.003)
    nl.build(position, kind=kind)
    whole = [nl.neighbours[nl.start[i]:nl.start[i + 1]].tolist() for i in range(700)]
    nl.build(position, moving=~fixed, kind=kind)
    _, _, w = weights(position, domain.period, re)
    walls_listed = 0
    for i in range(700):
        listed = nl.neighbours[nl.start[i]:nl.start[i + 1]].tolist()
        if not nl.active[i]:
            assert listed == [] and nl.fixed_density[i] == 0.0
        elif fixed[i]:
            assert listed == [j for j in whole[i] if not fixed[j]]
            # Summed in another order than the oracle's: round-off only.
            np.testing.assert_allclose(nl.fixed_density[i], w[i, fixed].sum(), rtol=1e-12)
            walls_listed += 1
        else:
            assert listed == whole[i] and nl.fixed_density[i] == 0.0
    assert walls_listed > 50 and (~nl.active).sum() > 50 and (nl.fixed_density > 0).sum() > 50


def test_the_walls_number_density_is_summed_once_and_kept_by_identity():
    # With the particles' ids, a wall's fixed_density is summed once: a later build, with
    # the moving particles moved and reordered, reads it back (no search of the walls), and
    # it is the value a build without ids sums, bit for bit. A build among other walls sums
    # the values anew: each then matches the oracle's sum over the walls within re.
    from oracle import weights

    position, kind, fixed, domain = _fluid_inlets_and_walls(900, seed=5)
    ids = np.arange(900) + 1000
    re = 0.012
    nl = NeighbourList(domain, re=re, skin=0.003)
    nl.build(position, moving=~fixed, kind=kind, ids=ids)
    plain = NeighbourList(domain, re=re, skin=0.003)
    plain.build(position, moving=~fixed, kind=kind)
    np.testing.assert_array_equal(nl.fixed_density, plain.fixed_density)
    assert (nl.fixed_density > 0).sum() > 50
    first_listed = set(ids[nl.active & fixed])

    rng = np.random.default_rng(6)
    moving = np.flatnonzero(~fixed)
    order = np.concatenate([rng.permutation(moving), np.flatnonzero(fixed)])
    moved = position[order].copy()
    moved[:moving.size, 0] = (moved[:moving.size, 0] + 0.004) % 0.1
    moved[:moving.size, 2] -= 0.003  # the fluid nearer the bed: other walls come in reach

    def no_search(*args):
        raise AssertionError("the walls were searched again")

    nl._summed_fixed = no_search
    nl.build(moved, moving=~fixed[order], kind=kind[order], ids=ids[order])
    plain.build(moved, moving=~fixed[order], kind=kind[order])
    np.testing.assert_array_equal(nl.fixed_density, plain.fixed_density)
    assert set(ids[order][nl.active & fixed[order]]) - first_listed  # walls listed anew
    del nl._summed_fixed

    kept = np.flatnonzero(~fixed[order] | (moved[:, 1] < 0.06))  # some walls gone
    position, kind, fixed = moved[kept], kind[order][kept], fixed[order][kept]
    ids = ids[order][kept]
    nl.build(position, moving=~fixed, kind=kind, ids=ids)
    _, _, w = weights(position, domain.period, re)
    listed_walls = np.flatnonzero(nl.active & fixed)
    assert listed_walls.size > 50
    np.testing.assert_allclose(nl.fixed_density[listed_walls],
                               w[np.ix_(listed_walls, fixed)].sum(axis=1), rtol=1e-12)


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
    # One particle moved by m, the others not: every particle lies within m/2 of (m/2, 0,
    # 0), so a pair has closed by at most m, plus twice the coming step's advance.
    moved[7, 0] += 0.0009
    assert not nl.needs_rebuild(moved, advance=0.0)  # 0.0009 < skin
    assert not nl.needs_rebuild(moved, advance=0.0015)  # 0.0009 + 2 * 0.0015 < skin
    assert nl.needs_rebuild(moved, advance=0.0016)  # 0.0009 + 2 * 0.0016 > skin
    moved[7, 0] += 0.0030
    assert not nl.needs_rebuild(moved, advance=0.0)  # 0.0039 < skin
    moved[7, 0] += 0.0002
    assert nl.needs_rebuild(moved, advance=0.0)  # 0.0041 > skin
    # Two particles moved apart along z: the box of displacements spans both, and its
    # half-diagonal bounds the pair's closure |d3 - d9| exactly.
    moved = position.copy()
    moved[3, 2] += 0.0015
    moved[9, 2] -= 0.0015
    assert not nl.needs_rebuild(moved, advance=0.0)  # 0.0030 < skin
    moved[9, 2] -= 0.0011
    assert nl.needs_rebuild(moved, advance=0.0)  # 0.0041 > skin


def fluid_over_walls(seed):
    """800 random particles, the lowest fifth no-slip walls, periodic along x, listed with
    re = 12 mm and a 3 mm skin: (rng, position, fluid, kind, domain, list, lists as sets)."""
    from debrismps.kinds import Kind
    rng = np.random.default_rng(seed)
    position = rng.uniform(0, 0.1, (800, 3))
    kind = np.where(position[:, 2] < 0.02, Kind.WALL_NOSLIP, Kind.FLUID).astype(np.int8)
    fluid = kind == Kind.FLUID
    domain = Domain((0.0, 0.0, 0.0), (0.1, 0.1, 0.1), (True, False, False))
    nl = NeighbourList(domain, re=0.012, skin=0.003)
    nl.build(position, moving=fluid, kind=kind)
    return rng, position, fluid, kind, domain, nl, lists_as_sets(nl)


def test_a_common_drift_does_not_close_the_skin():
    # Fluid drifting as a whole past fixed walls: every particle lies within half the drift
    # of the mean displacement, so the list lasts about twice as long as the rule "twice
    # the largest displacement" allows, and it still holds every pair within re.
    from oracle import neighbour_sets
    rng, position, fluid, kind, domain, nl, listed = fluid_over_walls(8)
    re, skin = nl.re, nl.skin
    moved = position.copy()
    step = np.array([2e-5, 0.0, 0.0])  # a drift, plus a jitter of up to 3 % of it per step
    steps = 0
    while True:
        moved[fluid] += step + rng.uniform(-6e-7, 6e-7, (fluid.sum(), 3))
        if nl.needs_rebuild(moved, advance=0.0, kind=kind):
            break
        steps += 1
        # Every pair now within re (but wall-wall) must be in the list built at the start;
        # the walls that got no list must still be out of reach of the fluid.
        close = neighbour_sets(moved, domain.period, re)
        assert not unlisted_pairs(close, listed, nl.active, ~fluid)
        assert not any(fluid[list(close[i])].any() for i in np.flatnonzero(~nl.active))
    assert steps > 1.8 * 0.5 * skin / step[0]  # the plain rule stops after skin / (2 * 2e-5)


def test_a_fixed_particle_does_not_advance():
    # Fluid drifting over fixed walls, with the coming step's advance a = 25 drift steps:
    # a fluid-wall pair closes by at most the drift plus a (the wall stays), so the list
    # lasts until drift + a reaches the skin, not drift + 2 a (the rule that lets every
    # particle advance). At each step it keeps, every pair within re stays listed with the
    # fluid moved a farther, along the drift or in any direction.
    from oracle import neighbour_sets
    rng, position, fluid, kind, domain, nl, listed = fluid_over_walls(9)
    re, skin, drift = nl.re, nl.skin, 2e-5
    advance = 25 * drift
    moved = position.copy()
    steps = 0
    while True:
        moved[fluid] += np.array([drift, 0.0, 0.0]) + rng.uniform(-6e-7, 6e-7, (fluid.sum(), 3))
        if nl.needs_rebuild(moved, advance=advance, kind=kind):
            break
        steps += 1
        turn = rng.normal(size=(fluid.sum(), 3))
        for ahead in (np.array([advance, 0.0, 0.0]),
                      advance * turn / np.linalg.norm(turn, axis=1)[:, None]):
            later = moved.copy()
            later[fluid] += ahead
            close = neighbour_sets(later, domain.period, re)
            assert not unlisted_pairs(close, listed, nl.active, ~fluid)
            assert not any(fluid[list(close[i])].any() for i in np.flatnonzero(~nl.active))
    # Kept until drift + a ~ skin: (skin - a) / drift = 125 steps, less the jitter's 3 %;
    # the rule drift + 2 a stops after 100.
    assert steps >= 0.97 * (skin - advance) / drift - 1


def test_the_list_does_not_depend_on_the_block_of_targets(monkeypatch):
    # The build searches its targets in blocks and writes their lists behind each other, in
    # an array that grows as it must: blocks of 7 targets (many blocks, many growths) give
    # the very arrays of one block, moving particles first or scattered among fixed ones.
    import debrismps.neighbours as neighbours
    from debrismps.kinds import Kind
    rng = np.random.default_rng(11)
    position = rng.uniform(0, 0.1, (600, 3))
    kind = np.where(position[:, 2] < 0.03, Kind.WALL_NOSLIP, Kind.FLUID).astype(np.int8)
    kind[position[:, 1] > 0.09] = Kind.WALL_SLIP
    domain = Domain((0.0, 0.0, 0.0), (0.1, 0.1, 0.1), (True, False, False))
    for order in (np.argsort(kind != Kind.FLUID, kind="stable"), np.arange(600)):
        p, k = position[order], kind[order]
        built = []
        for block in (neighbours.BLOCK, 7):
            monkeypatch.setattr(neighbours, "BLOCK", block)
            nl = NeighbourList(domain, re=0.012, skin=0.003)
            nl.build(p, moving=k == Kind.FLUID, kind=k)
            built.append((nl.start.copy(), nl.neighbours.copy(), nl.active.copy()))
        for a, b in zip(*built):
            np.testing.assert_array_equal(a, b)
        assert built[0][1].size > 1000 and not built[0][2].all()  # lists, and idle walls
