"""Walls of any orientation from their signed distance (geometry/shapes.py, geometry/walls.py):
checked against the tank builder they generalise, against the plane's own area and normal on a
plane that crosses the lattice, against the exact distance to a paraboloid, and on bad input."""

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

from debrismps.case import CaseError, estimate_particles, load_case, parse_case
from debrismps.geometry import build, build_tank, wall_names
from debrismps.geometry.shapes import HalfSpace, Paraboloid
from debrismps.geometry.tank import TANK_WALLS
from debrismps.geometry.walls import build_walls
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


def test_the_estimate_on_a_coarser_lattice_is_within_ten_percent():
    case = load_case(EXAMPLES / "closed_tank_inclined.toml")
    g = case.geometry
    args = ([w.solid() for w in g.walls], g.lower, g.upper, g.fluid_lower, g.fluid_upper,
            case.particles.d0)
    built = build(case)[0].size
    assert walls_estimate(*args) == built == estimate_particles(case)
    assert walls_estimate(*args, most_points=2e3) == pytest.approx(built, rel=0.1)


def _raw(**geometry) -> dict:
    raw = tomllib.loads((EXAMPLES / "closed_tank_inclined.toml").read_text())
    raw["geometry"].update(geometry)
    return raw


@pytest.mark.parametrize("change, words", [
    ({"walls": []}, "give at least one"),
    ({"upper": [0.36, 0.16, -0.1]}, "upper = [0.36, 0.16, -0.1] is not above lower"),
    ({"fluid_upper": [0.0, 0.12, 0.15]}, "fluid_upper = [0.0, 0.12, 0.15] is not above"),
    ({"fluid_upper": [0.29, 0.12, 0.3]}, "reaches outside the computational box"),
    ({"periodic": [False, True, False], "upper": [0.36, 0.0, 0.2], "fluid_lower": [0, -0.03, 0],
      "fluid_upper": [0.29, -0.01, 0.15]},
     "upper - lower along y = 0.04 m is periodic and must be at least twice"),
    ({"periodic": [True, False, False], "upper": [0.355, 0.16, 0.2]},
     "must be a whole number of particles"),
])
def test_bad_walls_geometry_is_refused_with_the_key(change, words):
    with pytest.raises(CaseError) as error:
        parse_case(_raw(**change))
    assert words in str(error.value), str(error.value)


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
