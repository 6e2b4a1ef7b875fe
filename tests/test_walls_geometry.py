"""Walls of any orientation from their signed distance (geometry/shapes.py, geometry/walls.py):
checked against the tank builder they generalise, against the plane's own area and normal on a
plane that crosses the lattice, against the exact distance to a paraboloid and to a turned box,
and on bad input."""

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

import tomli_w

from debrismps.case import CaseError, estimate_particles, load_case, parse_case
from debrismps.cli import main
from debrismps.geometry import build, build_tank, wall_names
from debrismps.geometry.shapes import Box, HalfSpace, Paraboloid
from debrismps.geometry.tank import TANK_WALLS
from debrismps.geometry.walls import build_walls, first_layer_areas
from debrismps.geometry.walls import estimate_particles as walls_estimate
from debrismps.kinds import Kind

EXAMPLES = Path(__file__).parent.parent / "examples"


def _sorted(state):
    return np.lexsort((state.position[:, 2], state.position[:, 1], state.position[:, 0],
                       state.kind))


def test_five_planes_build_the_tank_particle_for_particle():
    case = load_case(EXAMPLES / "closed_tank.toml")
    state, _ = build(case)
    tank, _ = build_tank(0.2, 0.12, 0.25, (0.2, 0.12, 0.15), 0.01, False, "noslip")
    a, b = _sorted(state), _sorted(tank)
    assert state.size == tank.size
    for field in ("position", "kind", "normal", "wall_area"):
        assert np.array_equal(getattr(state, field)[a], getattr(tank, field)[b]), field
    names = np.array(wall_names(case) + ("-",))
    assert np.array_equal(names[state.wall[a]], np.array(TANK_WALLS + ("-",))[tank.wall[b]])


@pytest.mark.parametrize("tilt_deg, azimuth_deg", [(30.0, 0.0), (15.0, 35.0)])
def test_a_plane_across_the_lattice_is_a_staircase_with_the_plane_s_area_and_normal(
        tilt_deg, azimuth_deg):
    d0 = 0.01
    t, a = math.radians(tilt_deg), math.radians(azimuth_deg)
    normal = np.array([-math.sin(t) * math.cos(a), -math.sin(t) * math.sin(a), math.cos(t)])
    lower, upper = (0.0, 0.0, -0.3), (0.4, 0.3, 0.3)
    state, _ = build_walls([HalfSpace((0.2, 0.15, 0.0), tuple(normal))], ["slip"], lower, upper,
                           lower, upper, (False, False, False), d0)
    wall = state.kind == Kind.WALL_SLIP
    d = (state.position - [0.2, 0.15, 0.0]) @ normal
    assert np.all((d[wall] <= 0) & (d[wall] > -3 * d0)) and np.all(d[~wall] > 0)
    assert np.allclose(state.normal[wall], normal)
    # one first-layer point per d0^2 of the plane, whatever its angle: the plane's area over
    # the box's footprint, to the lattice's count at the box's edges (perimeter d0 / area)
    footprint = (upper[0] - lower[0]) * (upper[1] - lower[1])
    assert state.wall_area.sum() == pytest.approx(footprint / normal[2], rel=0.02)
    first = state.wall_area > 0
    assert np.all(d[first] > -d0) and np.ptp(d[first]) > 0.9 * d0  # a staircase
    distance, _ = cKDTree(state.position).query(state.position, k=2)
    assert distance[:, 1].min() == pytest.approx(d0)  # walls and fluid share one lattice


def test_paraboloid_distance_is_the_exact_distance_to_first_order():
    bowl = Paraboloid((0.0, 0.0, 0.0), 0.5)
    rng = np.random.default_rng(3)
    surface = rng.uniform(-0.3, 0.3, size=(400, 2))
    height = (surface**2).sum(axis=1) / (2 * 0.5)
    exact_normal = np.stack([-surface[:, 0] / 0.5, -surface[:, 1] / 0.5, np.ones(400)], axis=1)
    exact_normal /= np.linalg.norm(exact_normal, axis=1)[:, None]
    offset = rng.uniform(-0.03, 0.03, size=400)
    points = np.column_stack([surface, height]) + offset[:, None] * exact_normal
    d, n = bowl.distance(points)
    # the error of the first-order distance is of order offset^2 / R: 0.03^2 / 0.5 = 1.8 mm
    assert np.max(np.abs(d - offset)) < 0.03**2 / 0.5
    assert np.all(np.sign(d) == np.sign(offset))
    assert np.max(np.linalg.norm(n - exact_normal, axis=1)) < 0.03 / 0.5 * 1.1


def test_box_distance_is_the_exact_distance_inside_and_out_and_its_normal_the_gradient():
    box = Box((0.1, 0.2, 0.3), (0.2, 0.1, 0.04), 30.0)
    points = np.array(box.centre) + np.random.default_rng(7).uniform(
        -1.0, 1.0, size=(20_000, 3)) * [0.15, 0.15, 0.04]  # a ninth of them inside
    d, n = box.distance(points)
    # the oracle: the point in the box's axes, clamped into it (outside), or the least gap to
    # a face (inside)
    c, s = math.cos(math.radians(30.0)), math.sin(math.radians(30.0))
    x = points - box.centre
    local = np.stack([c * x[:, 0] + s * x[:, 1], -s * x[:, 0] + c * x[:, 1], x[:, 2]], axis=1)
    half = 0.5 * np.array(box.size)
    inside = np.all(np.abs(local) <= half, axis=1)
    exact = np.where(inside, -np.min(half - np.abs(local), axis=1),
                     np.linalg.norm(local - np.clip(local, -half, half), axis=1))
    assert 1000 < np.count_nonzero(inside) < 5000
    assert np.max(np.abs(d - exact)) < 1e-15
    # the normal is the distance's gradient (central differences, error ~ h^2 / radius of
    # curvature of the level sets near an edge; 1e-6 where none lies within h)
    h = 1e-7
    gradient = np.stack([(box.distance(points + h * e)[0] - box.distance(points - h * e)[0])
                         / (2 * h) for e in np.eye(3)], axis=1)
    assert np.median(np.linalg.norm(gradient - n, axis=1)) < 1e-6
    assert np.linalg.norm(n, axis=1) == pytest.approx(np.ones(len(points)), rel=1e-12)


def test_a_box_faces_lie_on_its_surface_with_its_normals():
    """``Box.faces``, which the validation cases judge a box's load by: each face's centre is
    on the surface (distance 0, to round-off), a point d0 out along the face's normal is d0
    away with that normal, and the thickness is the box's size across that face."""
    box = Box((0.1, 0.2, 0.3), (0.2, 0.1, 0.04), 30.0)
    faces = box.faces()
    assert len(faces) == 6
    centres = np.array([c for c, _, _ in faces])
    normals = np.array([n for _, n, _ in faces])
    d, _ = box.distance(centres)
    assert np.max(np.abs(d)) < 1e-15
    d, n = box.distance(centres + 0.01 * normals)
    assert d == pytest.approx(np.full(6, 0.01), abs=1e-15)
    assert np.max(np.abs(n - normals)) < 1e-12
    assert [t for _, _, t in faces] == pytest.approx([0.2, 0.2, 0.1, 0.1, 0.04, 0.04])


@pytest.mark.parametrize("name, thickness", [("plate_in_a_tank", 1), ("block_in_a_tank", 5)])
def test_a_plate_is_one_layer_facing_the_water_and_a_block_its_layers(name, thickness):
    case = load_case(EXAMPLES / f"{name}.toml")
    d0 = case.particles.d0
    state, _ = build(case)
    index = wall_names(case).index(name.split("_")[0])
    mine = state.wall == index
    x = np.unique(np.round(state.position[mine, 0] / d0 - 0.5).astype(int))
    assert np.array_equal(x, 20 + np.arange(thickness))  # x = (i + 1/2) d0 from 0.2 m on
    facing_water = mine & (state.position[:, 0] < 0.2 + d0)
    assert np.all(state.normal[facing_water] == [-1.0, 0.0, 0.0])
    # the first layer behind the plate's face alone, clear of the side walls and the bed:
    # 12 columns across 0.12 m, 25 rows up to the box's top at 0.25 m, d0^2 each
    assert state.wall_area[facing_water].sum() == pytest.approx(12 * 25 * d0 * d0)
    assert not np.any((state.kind == Kind.FLUID) & (state.position[:, 0] > 0.2))


@pytest.mark.parametrize("name", ["closed_tank", "closed_tank_inclined", "lake_in_a_bowl",
                                  "slump_bingham", "plate_in_a_tank"])
def test_the_estimate_on_a_coarser_lattice_is_within_ten_percent(name):
    case = load_case(EXAMPLES / f"{name}.toml")
    g = case.geometry
    d0 = case.particles.d0
    args = ([w.solid() for w in g.walls], g.lower, g.upper, g.periodic, g.fluid_lower,
            g.fluid_upper, d0, g.fluid_cylinder)
    built = build(case)[0].size
    assert walls_estimate(*args) == built == estimate_particles(case)
    # k = 2, 3, 4 times coarser, up to past the walls' three layers; these 10 000 - 34 000
    # particle cases leave some ten coarse points across a wall at k = 4
    box = math.prod((hi - lo) / d0 for lo, hi in zip(g.lower, g.upper))
    for k in (2, 3, 4):
        estimate = walls_estimate(*args, most_points=box / k**3 * 1.0001)
        assert estimate == pytest.approx(built, rel=0.1), k


def test_the_fluid_cut_to_a_cylinder_is_every_lattice_point_inside_it():
    # The slump's quarter cylinder (axis on the corner of the symmetry walls, R = 5 cm, 10 cm
    # high, d0 = 5 mm): the fluid is exactly the lattice points (i + 1/2) d0 of the fluid's box
    # within R of the axis; the walls are as without the cylinder.
    case = load_case(EXAMPLES / "slump_bingham.toml")
    g = case.geometry
    d0 = case.particles.d0
    state = build(case)[0]
    fluid = state.position[state.kind == Kind.FLUID]
    axes = [(np.arange(round((hi - lo) / d0)) + 0.5) * d0 + lo
            for lo, hi in zip(g.fluid_lower, g.fluid_upper)]
    grid = np.stack([a.ravel() for a in np.meshgrid(*axes, indexing="ij")], axis=1)
    inside = grid[np.hypot(grid[:, 0], grid[:, 1]) < g.fluid_cylinder.radius]
    assert len(inside) == len(fluid) > 1000
    def rows(points):  # the points in one order, row by row
        return points[np.lexsort((points[:, 2], points[:, 1], points[:, 0]))]
    assert np.allclose(rows(fluid), rows(inside), atol=1e-12)
    boxed = build(case.model_copy(update={"geometry": g.model_copy(
        update={"fluid_cylinder": None})}))[0]
    assert np.count_nonzero(boxed.kind != Kind.FLUID) == np.count_nonzero(
        state.kind != Kind.FLUID)
    assert np.count_nonzero(boxed.kind == Kind.FLUID) == 2000  # the box, 10 x 10 x 20


def test_a_thin_layer_on_a_wide_bed_is_estimated_not_missed():
    # 2 m x 2 m, 20 mm of fluid at d0 = 5 mm: 640 000 fluid and 480 000 wall particles
    d0 = 0.005
    shapes = [HalfSpace((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))]
    args = (shapes, (0.0, 0.0, -0.02), (2.0, 2.0, 0.04), (False, False, False),
            (0.0, 0.0, 0.0), (2.0, 2.0, 0.02), d0)
    exact = 400 * 400 * 4 + 400 * 400 * 3
    assert walls_estimate(*args, most_points=1e4) == pytest.approx(exact, rel=0.1)


def test_a_periodic_box_meets_itself_across_the_seam():
    # faces off the lattice by float noise (0.035 + 0.2 is not 0.235 in binary)
    d0 = 0.01
    shapes = [HalfSpace((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))]
    for lower_x in (0.035, 0.0351, 0.03):
        lower, upper = (lower_x, 0.0, -0.04), (lower_x + 0.2, 0.1, 0.05)
        state, domain = build_walls(shapes, ["noslip"], lower, upper, lower, upper,
                                    (True, False, False), d0)
        x = np.unique(np.round(state.position[:, 0], 9))
        assert len(x) == 20  # round(0.2 / d0) columns, none dropped, none doubled
        gap = (x[0] - lower_x) + (lower_x + 0.2 - x[-1])
        assert gap == pytest.approx(d0)


def _raw(example: str = "closed_tank_inclined", **geometry) -> dict:
    raw = tomllib.loads((EXAMPLES / f"{example}.toml").read_text())
    raw["geometry"].update(geometry)
    return raw


@pytest.mark.parametrize("change, words", [
    ({"walls": []}, "give at least one"),
    ({"upper": [0.36, 0.16, -0.1]}, "upper = [0.36, 0.16, -0.1] is not above lower"),
    ({"fluid_upper": [0.0, 0.12, 0.15]}, "fluid_upper = [0.0, 0.12, 0.15] is not above"),
    ({"fluid_upper": [0.29, 0.12, 0.3]}, "reaches outside the computational box"),
    ({"example": "v_channel_tsubaki", "upper": [0.02, 0.13, 0.1],
      "fluid_upper": [0.02, 0.1, 0.04]},
     "upper - lower along x = 0.02 m is periodic and must be at least twice"),
    ({"example": "v_channel_tsubaki", "upper": [0.1002, 0.13, 0.1]},
     "must be a whole number of particles"),
    ({"example": "slump_bingham", "fluid_cylinder": {"axis": [0.0, 0.0], "radius": 0.0}},
     "geometry.fluid_cylinder.radius"),
    ({"example": "slump_bingham", "fluid_cylinder": {"axis": [0.0, 0.0, 0.0], "radius": 0.05}},
     "geometry.fluid_cylinder.axis"),
])
def test_bad_walls_geometry_is_refused_with_the_key(change, words):
    with pytest.raises(CaseError) as error:
        parse_case(_raw(**change))
    assert words in str(error.value), str(error.value)


@pytest.mark.parametrize("change, words", [
    ({"periodic": [True, False, False]}, "changes along the periodic axis x"),
])
def test_a_wall_that_changes_along_a_periodic_axis_is_refused(change, words):
    with pytest.raises(CaseError, match=words):
        parse_case(_raw(**change))


def test_a_box_thinner_than_a_layer_or_short_of_a_periodic_box_is_refused():
    raw = tomllib.loads((EXAMPLES / "plate_in_a_tank.toml").read_text())
    raw["geometry"]["walls"][3]["size"] = [0.005, 0.2, 0.29]
    with pytest.raises(CaseError, match=r"walls\[3\] \('plate'\): size = \[0.005, 0.2, "
                                        r"0.29\] m is thinner than one particle layer"):
        parse_case(raw)
    raw["geometry"]["walls"][3]["size"] = [0.01, 0.2, 0.0]
    with pytest.raises(CaseError, match=r"geometry.walls.3.size.2: Input should be greater"):
        parse_case(raw)
    raw["geometry"]["walls"][3]["size"] = [0.01, 0.2, 0.29]
    raw["geometry"]["periodic"] = [False, True, False]
    with pytest.raises(CaseError, match="wall 'wall_y_min' changes along the periodic axis y"):
        parse_case(raw)
    # without the side walls, periodic across: the plate must reach 3 d0 past the box
    del raw["geometry"]["walls"][1:3]
    with pytest.raises(CaseError, match=r"wall 'plate' spans y = \[-0.04, 0.16\] m .* must "
                                        r"reach 0.03 m \(3 d0\) past the computational box"):
        parse_case(raw)
    raw["geometry"]["walls"][1]["size"] = [0.01, 0.26, 0.29]
    raw["geometry"]["walls"][1]["yaw"] = 10.0
    with pytest.raises(CaseError, match="'plate' is turned by yaw = 10.0 degrees"):
        parse_case(raw)
    raw["geometry"]["walls"][1]["yaw"] = 0.0
    parse_case(raw)


def test_a_misspelt_key_of_a_wall_is_named_with_its_place_and_the_wall_s_keys():
    raw = tomllib.loads((EXAMPLES / "plate_in_a_tank.toml").read_text())
    raw["geometry"]["walls"][3]["sise"] = raw["geometry"]["walls"][3].pop("size")
    with pytest.raises(CaseError) as error:
        parse_case(raw)
    assert ("geometry.walls.3.sise: is not a known key; did you mean 'size'? (allowed: shape, "
            "name, centre, size, yaw, wall)") in str(error.value), str(error.value)


def test_a_bowl_tighter_than_two_particles_is_refused():
    raw = tomllib.loads((EXAMPLES / "lake_in_a_bowl.toml").read_text())
    raw["geometry"]["walls"][0]["radius"] = 0.006
    with pytest.raises(CaseError, match=r"walls\[0\].radius = 0.006 m is less than two"):
        parse_case(raw)


@pytest.mark.parametrize("change, words", [
    ({"fluid_lower": [0.0, 0.0, -0.03], "fluid_upper": [0.29, 0.12, -0.005]}, "no fluid particle"),
    ({"walls": [{"name": "far", "shape": "plane", "point": [0.0, 0.0, -5.0],
                 "normal": [0.0, 0.0, 1.0]},
                {"name": "bed", "shape": "plane", "point": [0.0, 0.0, 0.0],
                 "normal": [0.0, 0.0, 1.0]}]}, "wall 'far' has no particle"),
    ({"example": "slump_bingham", "fluid_cylinder": {"axis": [0.5, 0.5], "radius": 0.05}},
     "within fluid_cylinder (axis [0.5, 0.5], radius 0.05 m), lies inside the walls"),
])
def test_a_case_that_builds_no_fluid_or_an_empty_wall_exits_2(change, words, tmp_path, capsys):
    case = tmp_path / "case.toml"
    case.write_text(tomli_w.dumps(_raw(**change)))
    assert main(["run", str(case), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert words in err and "Traceback" not in err, err


def test_a_wall_without_direction_or_a_name_twice_is_refused():
    raw = _raw()
    raw["geometry"]["walls"][0]["normal"] = [0.0, 0.0, 0.0]
    with pytest.raises(CaseError, match="has no direction"):
        parse_case(raw)
    raw = _raw()
    raw["geometry"]["walls"][1]["name"] = raw["geometry"]["walls"][0]["name"]
    with pytest.raises(CaseError, match="is given twice"):
        parse_case(raw)
    raw = _raw()
    raw["measurements"] = {"gauges": [0.1]}
    with pytest.raises(CaseError, match="gauges"):
        parse_case(raw)


def test_the_first_layer_of_a_plane_at_a_rational_angle_stands_for_its_area():
    # A plane at 45 degrees holds the lattice's points on levels 0.7071 d0 apart; the first
    # layer's slab holds two, so each point stands for d0^2 / (2 x 0.7071). On unequal levels
    # (a generic angle) or on one (along the lattice) a point stands for d0^2.
    d0 = 0.01
    s = 1.0 / math.sqrt(2.0)
    normal = np.tile([0.0, s, s], (4, 1))
    for depths, expected in (([0.0, -s, 0.0, -s], d0 * d0 / (2 * s)),
                             ([-0.5, -0.5, -0.5, -0.5], d0 * d0),
                             ([0.0, -0.3, -0.7, -0.3], d0 * d0)):
        area = first_layer_areas(np.full(4, d0 * d0), np.array(depths) * d0, normal,
                                 np.zeros(4, dtype=np.int64), d0, np.array([True]))
        np.testing.assert_allclose(area, expected, rtol=1e-12)
        curved = first_layer_areas(np.full(4, d0 * d0), np.array(depths) * d0, normal,
                                   np.zeros(4, dtype=np.int64), d0, np.array([False]))
        np.testing.assert_allclose(curved, d0 * d0, rtol=0.0)


def test_the_end_walls_of_a_v_channel_stand_for_their_wetted_triangle():
    # The end walls' first layers whose feet lie on the wetted triangle (below H = 0.1 m,
    # between the 45-degree banks): their feet on a bank's surface stand for half a cell, so
    # the areas add up to the triangle's, H^2 = 0.01 m^2, exactly, and their pressure's
    # integral int (H - z) dA to the midpoint rule of int 2 z (H - z) dz over rows d0 apart,
    # H^3 / 3 + H d0^2 / 6 (each row at z holds 2 z / d0 cells, the two on the banks halved).
    case = load_case(EXAMPLES / "v_channel_at_rest.toml")
    state = build(case)[0]
    depth = 0.1
    for w, wall in enumerate(case.geometry.walls[:2]):
        mine = (state.wall == w) & (state.wall_area > 0.0)
        d = wall.solid().distance(state.position[mine])[0]
        z = (state.position[mine] - d[:, None] * state.normal[mine])[:, 2]
        area = state.wall_area[mine]
        wetted = area[z < depth - 1e-9].sum() + 0.5 * area[np.abs(z - depth) <= 1e-9].sum()
        assert wetted == pytest.approx(depth**2, rel=1e-12)
        moment = (area * np.clip(depth - z, 0.0, None)).sum()
        assert moment == pytest.approx(depth**3 / 3 + depth * case.particles.d0**2 / 6,
                                       rel=1e-12)
