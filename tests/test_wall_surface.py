"""The walls by their surface (``physics.wall_surface``, ``[numerics] wall_model = "surface"``):
the virtual wall points against the wall particles they stand for, their sums under a plane
that crosses the lattice, the pressure gradient of still water in a closed tank (every
layer, every wall, the edges and corners), the collisions with a surface, and the fluid kept
clear of a surface that crosses the lattice."""

import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from debrismps.backends.assemble import assemble
from debrismps.backends import make_stepper
from debrismps.case import CaseError, parse_case
from debrismps.geometry.shapes import Box, HalfSpace, Paraboloid, shape_table
from debrismps.kinds import Kind
from debrismps.operators.kernel import KernelConstants, lattice_offsets
from debrismps.physics.wall_surface import (BLEND, _share, _tangents, _tangents_at,
                                            surface_collisions, virtual_wall_sums)
from debrismps.validation.common import example_case

D0 = 0.01
KERNEL = KernelConstants.for_lattice(D0, 2.4)
GRAVITY = np.array([0.0, 0.0, -9.81])


def offsets() -> np.ndarray:
    found = lattice_offsets(4) * D0
    return np.ascontiguousarray(found[np.linalg.norm(found, axis=1) < KERNEL.re])


def number_density_of_walls(shapes, point) -> float:
    code, parameters = shape_table(shapes)
    return virtual_wall_sums(np.array([point], dtype=np.float64), code, parameters, D0,
                             KERNEL.re, GRAVITY, 1000.0, 0.0, 0.0, False, 0)[0]


@pytest.mark.parametrize("height", [0.5, 1.5, 2.5])
def test_the_points_are_the_wall_particles_of_a_wall_along_the_lattice(height):
    """A particle on the lattice over a bed along it: the virtual points' number density is
    the wall particles' (the lattice's points behind the bed within re), to round-off."""
    point = np.array([0.5, 0.5, height]) * D0
    wall = sum(KERNEL.re / np.linalg.norm(o) - 1.0 for o in offsets() if point[2] + o[2] < 0)
    found = number_density_of_walls([HalfSpace((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))], point)
    assert found == pytest.approx(wall, rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("height", [0.3, 0.4, 0.45, 0.55, 0.7, 1.2])
def test_the_points_keep_the_wall_particles_geometry_off_the_lattice(height):
    """A particle at any distance from a bed along the lattice, over a lattice site: the
    points' number density and their push per unit pressure along the normal are the wall
    particles' (the lattice's points behind the bed, fixed on it), to round-off: the push
    grows as the particle nears the wall, as the wall particles' does (points that moved
    with the particle in whole cells gave a push constant below d0/2, docs/walls.md)."""
    point = np.array([0.0, 0.0, height]) * D0
    g = np.arange(-4, 5)
    sites = np.array([(a, b, -(m + 0.5)) for a in g for b in g for m in range(4)]) * D0
    r = sites - point
    d = np.linalg.norm(r, axis=1)
    w = np.where(d < KERNEL.re, KERNEL.re / d - 1.0, 0.0)
    code, parameters = shape_table([HalfSpace((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))])
    zs, cx, cy, cz = virtual_wall_sums(np.array([point]), code, parameters, D0, KERNEL.re,
                                       np.zeros(3), 1000.0, 1.0, 0.0, True, 0)[:4]
    assert zs == pytest.approx(w.sum(), rel=1e-12)
    assert cz == pytest.approx((w / d**2 * r[:, 2]).sum(), rel=1e-12)
    assert abs(cx) < 1e-9 * abs(cz) and abs(cy) < 1e-9 * abs(cz)


def test_the_points_under_a_plane_across_the_lattice_depend_on_the_distance_alone():
    """Under a plane turned against the lattice the sums are a function of the particle's
    distance to it: the same at any point of a plane parallel to it (to round-off), as a
    smooth wall's are; a staircase of wall particles gives none such."""
    normal = np.array([1.0, 2.0, 3.0]) / math.sqrt(14.0)
    shapes = [HalfSpace((0.0, 0.0, 0.0), tuple(normal))]
    rng = np.random.default_rng(3)
    for distance in (0.3, 0.5, 1.0, 1.7):
        found = []
        for _ in range(6):
            along = rng.normal(size=3) * D0 * 7.3
            along -= (along @ normal) * normal
            found.append(number_density_of_walls(shapes, distance * D0 * normal + along))
        assert np.ptp(found) <= 1e-12 * max(found)
        assert found[0] > 0.0
    assert number_density_of_walls(shapes, (KERNEL.re / D0 + 0.5) * D0 * normal) == 0.0


@pytest.mark.parametrize("yaw", [0.0, 35.0])
def test_a_plate_thinner_than_re_is_a_half_space_to_the_fluid_on_either_side(yaw):
    """A plate one layer thick (turned about the vertical or not): in front of either face,
    far from its edges, the points' number density is the half-space's behind that face (the
    points past the plate count by their distance behind the face, ``seen_distance``), to
    round-off; without that, the points past its far face would be missing (a deficit of
    w(2 d0) = 0.05 at d0/2 in front of it on the lattice). A block thicker than re is not
    changed by it."""
    a = math.radians(yaw)
    normal = np.array([math.cos(a), math.sin(a), 0.0])
    plate = Box((0.0, 0.0, 0.0), (D0, 40 * D0, 40 * D0), yaw)
    block = Box(tuple(-3 * D0 * normal), (7 * D0, 40 * D0, 40 * D0), yaw)
    for side in (-1.0, 1.0):
        face = HalfSpace(tuple(side * 0.5 * D0 * normal), tuple(side * normal))
        for distance in (0.3, 0.5, 1.0, 1.7):
            point = side * (0.5 + distance) * D0 * normal + np.array([0.0, 0.0, 0.31 * D0])
            expected = number_density_of_walls([face], point)
            assert expected > 0.0
            assert number_density_of_walls([plate], point) == pytest.approx(
                expected, rel=1e-12), (side, distance)
    point = (0.5 + 0.5) * D0 * normal
    assert number_density_of_walls([block], point) == pytest.approx(
        number_density_of_walls([HalfSpace(tuple(0.5 * D0 * normal), tuple(normal))], point),
        rel=1e-12)


def closed_tank_stepper(name: str = "closed_tank"):
    case = example_case(name, {"numerics": {"wall_model": "surface"}})
    return case, make_stepper(case)


def still_water_residual(name: str, below_surface: float) -> np.ndarray:
    """One correction step of the example ``name`` by its surfaces from rest with
    p = rho g (H - z) on the fluid as placed (H half a spacing above its highest particle):
    the acceleration left on each fluid particle more than ``below_surface`` d0 below H."""
    case, stepper = closed_tank_stepper(name)
    s = stepper.state
    fluid = s.kind == Kind.FLUID
    d0 = case.particles.d0
    top = s.position[fluid, 2].max() + 0.5 * d0
    s.pressure[:] = 0.0
    s.pressure[fluid] = stepper.model.density * 9.81 * (top - s.position[fluid, 2])
    s.velocity[:] = 0.0
    stepper._dt = dt = 1e-6
    (correct, owner), = [(p, o) for _, p, o in stepper.plan.passes if p.name == "correct"]
    stepper._run(correct, owner)
    residual = stepper.state.velocity[fluid] / dt + np.asarray(stepper.model.body_force)
    return residual[s.position[fluid, 2] < top - below_surface * d0]


@pytest.mark.parametrize("name", ["closed_tank", "plate_in_a_tank"])
def test_still_water_in_a_closed_tank_is_held_exactly(name):
    """The pressure gradient of still water, p = rho g (H - z) on the lattice, with the walls
    by their surface: every fluid particle more than 2 d0 below the surface (every layer,
    next to every wall, along the edges and in the corners) is held against gravity to
    1e-9 g (round-off; the free surface's particles, whose neighbourhood is cut, are not
    judged). The hydrostatic continuation, the projection on the span of the walls' normals
    and the moment along the walls are each needed for this: without any of them the
    particles next to a wall or an edge are off by 1 to 60 m/s^2. The same behind a plate
    one layer thick (0.56 m/s^2 next to it without the points seen past it)."""
    residual = still_water_residual(name, 2.0)
    assert len(residual) > 1000
    assert np.abs(residual).max() <= 1e-9 * 9.81


def test_a_particle_collides_with_a_surface_only_while_it_approaches():
    """Nearer than the reach (0.4 d0 for collisions at 0.9 d0) and approaching, a particle
    loses (1 + e)/2 of its velocity along the normal, as from a wall particle of the first
    layer (``collision.wall_collision_impulse``); nothing along the wall, nothing from a
    wall farther off, nothing while it leaves."""
    code, parameters = shape_table([HalfSpace((0.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
                                    HalfSpace((0.0, 0.0, 0.0), (1.0, 0.0, 0.0))])
    position = np.array([[0.5, 0.5, 0.3]]) * D0
    reach = 0.4 * D0
    for w, expected in ((-1, (0.0, 0.0, 0.3)), (0, (0.0, 0.0, 0.3)), (1, (0.0, 0.0, 0.0))):
        change = surface_collisions(position, np.array([[0.2, 0.0, -0.5]]), code, parameters,
                                    reach, 0.2, w, 0)
        assert change[:3] == pytest.approx(expected, abs=1e-15)
    leaving = surface_collisions(position, np.array([[0.0, 0.0, 0.5]]), code, parameters,
                                 reach, 0.2, -1, 0)
    assert leaving == (0.0, 0.0, 0.0, 0)
    far = surface_collisions(position * np.array([1.0, 1.0, 2.0]), np.array([[0.0, 0.0, -0.5]]),
                             code, parameters, reach, 0.2, -1, 0)
    assert far == (0.0, 0.0, 0.0, 0)


def test_the_fluid_keeps_clear_of_a_surface_across_the_lattice():
    """No fluid particle starts nearer than d0/2 to a surface (where the points would press
    it from the first step); along the lattice none is dropped."""
    inclined = example_case("closed_tank_inclined", {"numerics": {"wall_model": "surface"}})
    parts = assemble(inclined)
    surfaces = parts.surfaces
    fluid = parts.state.position[parts.state.kind == Kind.FLUID]
    nearest = np.min([s.distance(fluid)[0] for s in surfaces.shapes], axis=0)
    assert nearest.min() >= 0.5 * inclined.particles.d0 * (1 - 1e-9)
    particles = assemble(example_case("closed_tank_inclined"))
    assert np.count_nonzero(particles.state.kind == Kind.FLUID) > len(fluid)
    aligned = example_case("closed_tank")
    assert np.count_nonzero(assemble(aligned).state.kind == Kind.FLUID) == np.count_nonzero(
        assemble(example_case("closed_tank", {"numerics": {"wall_model": "surface"}}))
        .state.kind == Kind.FLUID)


def test_every_geometry_gives_its_walls_shapes():
    """The surfaces of a tank, a flume and a channel are the planes of their walls: the
    signed distance of each wall particle to its own wall's surface lies in (-3 d0, 0]."""
    for name in ("hydrostatic_tank", "flume_water", "poiseuille", "sliding_layer"):
        case = example_case(name, {"numerics": {"wall_model": "surface"}})
        parts = assemble(case)
        surfaces = parts.surfaces
        s = parts.state
        d0 = case.particles.d0
        for shape, wall in zip(surfaces.shapes, surfaces.walls):
            mine = s.wall == wall
            assert mine.any(), (name, wall)
            distance = shape.distance(s.position[mine])[0]
            assert distance.max() <= 1e-9 * d0 and distance.min() > -3.0 * d0, (name, wall)


def test_the_paraboloid_is_one_formula_for_the_builder_and_the_step():
    bowl = Paraboloid((0.1, -0.2, 0.05), 0.4)
    points = np.random.default_rng(5).uniform(-0.3, 0.3, size=(50, 3))
    d, n = bowl.distance(points)
    x = points - np.array(bowl.vertex)
    stretch = np.sqrt(1.0 + (x[:, 0] ** 2 + x[:, 1] ** 2) / bowl.radius ** 2)
    assert d == pytest.approx((x[:, 2] - (x[:, 0] ** 2 + x[:, 1] ** 2) / 0.8) / stretch,
                              rel=1e-12, abs=1e-15)
    assert np.linalg.norm(n, axis=1) == pytest.approx(np.ones(50), rel=1e-12)


def test_a_wall_model_that_does_not_exist_is_refused():
    case = example_case("closed_tank")
    raw = case.model_dump(mode="json")
    raw["numerics"]["wall_model"] = "mesh"
    with pytest.raises(CaseError, match="wall_model"):
        parse_case(raw)


def test_a_wall_particle_rule_with_the_surface_model_is_refused():
    raw = example_case("closed_tank").model_dump(mode="json")
    raw["numerics"].update(wall_model="surface", wall_pressure="renormalised")
    with pytest.raises(CaseError, match="wall_pressure = 'renormalised'"):
        parse_case(raw)


def test_the_loads_split_the_surface_collisions_among_the_walls():
    """The loads take each wall's part of the collisions (``surface_collision_changes``):
    over the walls they add up to the step's own change, particle by particle, at a corner
    where two walls act at once."""
    from debrismps.analysis.wall_loads import surface_collision_changes
    code, parameters = shape_table([HalfSpace((0.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
                                    HalfSpace((0.0, 0.0, 0.0), (1.0, 0.0, 0.0))])
    rng = np.random.default_rng(7)
    position = rng.uniform(0.0, 0.6 * D0, size=(40, 3))
    velocity = rng.normal(size=(40, 3))
    rows = np.arange(40)
    parts = [surface_collision_changes(position, velocity, rows, code, parameters, 0.4 * D0,
                                       0.2, w) for w in (0, 1)]
    whole = np.array([surface_collisions(position, velocity, code, parameters, 0.4 * D0, 0.2,
                                         -1, i)[:3] for i in rows])
    assert np.count_nonzero(np.any(parts[0] != 0, axis=1) & np.any(parts[1] != 0, axis=1)) > 0
    np.testing.assert_allclose(parts[0] + parts[1], whole, rtol=0, atol=1e-15)


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


@given(normals=st.lists(st.tuples(*[st.floats(-1.0, 1.0)] * 3).filter(
           lambda n: np.linalg.norm(n) > 0.1), min_size=2, max_size=3),
       point=st.tuples(*[st.floats(-2.5, 2.5)] * 3))
def test_the_walls_shares_of_a_place_behind_them_add_up_to_one(normals, point):
    """Planes through the origin at any angles (an edge, a corner): at any place behind at
    least one of them, the shares of the walls it lies behind sum to 1, so that the solid is
    counted once wherever the walls' lattices overlap (``_share``)."""
    shapes = [HalfSpace((0.0, 0.0, 0.0), tuple(_unit(n))) for n in normals]
    code, parameters = shape_table(shapes)
    particle = np.array([0.3, -0.2, 0.4]) * D0
    offset = np.asarray(point) * D0 - particle
    place = particle + offset  # as the step sums it, to the last bit
    depths = [s.distance(place[None, :])[0][0] for s in shapes]
    behind = [w for w, d in enumerate(depths) if d <= 0.0]
    assume(behind)
    within = (1 << len(shapes)) - 1
    total = sum(_share(code, parameters, within, w, depths[w], *particle, *offset, BLEND * D0)
                for w in behind)
    assert total == pytest.approx(1.0, abs=1e-12)


def test_a_wall_lattice_lies_along_a_wall_at_a_right_angle_to_it():
    """Next to a wall perpendicular to it, a wall's lattice takes that wall's normal as its
    first tangent whatever the two walls' angles to the lattice (so that ``_anchored`` can
    make them meet); with none within reach, the lattice's axes (``_tangents``)."""
    bed = _unit((0.0, 0.3, 1.0))
    side = _unit(np.cross(bed, (1.0, 0.0, 0.0)))
    shapes = [HalfSpace((0.0, 0.0, 0.0), tuple(bed)), HalfSpace((0.0, 0.0, 0.0), tuple(side))]
    code, parameters = shape_table(shapes)
    x = (0.1, 0.2, 0.3)
    tangents = np.array(_tangents_at(code, parameters, 0b11, 0, *bed, *x)).reshape(2, 3)
    np.testing.assert_allclose(tangents[0], side, atol=1e-12)
    np.testing.assert_allclose(tangents[1], np.cross(bed, side), atol=1e-12)
    alone = np.array(_tangents_at(code, parameters, 0b01, 0, *bed, *x)).reshape(2, 3)
    np.testing.assert_allclose(alone, np.array(_tangents(*bed)).reshape(2, 3), atol=0.0)


@pytest.mark.xfail(strict=True, reason=(
    "docs/walls.md, 'Still water next to a plane across the lattice': within 2.5 d0 of the "
    "30-degree face the fluid's cut lattice and the points do not make a full neighbourhood; "
    "the residual is up to 8.6 m/s^2 towards the face"))
def test_still_water_next_to_a_plane_across_the_lattice_is_held():
    """As in the closed tank: p = rho g (H - z) on the fluid as placed next to the inclined
    wall (30 degrees across the lattice, the fluid within d0/2 of it not placed), every fluid
    particle more than 2.4 d0 below the surface is held against gravity to g/100: not to
    round-off, as the closed tank's (the fluid's lattice is cut by the plane and its
    neighbourhood not complete), but a hundred times below the 0.9 g measured today, the
    bar a remedy must reach."""
    residual = still_water_residual("closed_tank_inclined", 2.4)
    assert np.abs(residual).max() <= 0.01 * 9.81
