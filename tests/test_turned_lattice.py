"""A lattice turned against the geometry (geometry/lattice.py): the plates of a periodic case
cross it at an angle. Checked against what a turned cubic lattice must be: one point per d0^3,
every point's nearest neighbours d0 away (six of them inside), across the periodic faces as
well, and one first-layer wall point per d0^2 of the plate."""

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

from debrismps.case import CaseError, load_case, parse_case
from debrismps.cli import main
from debrismps.geometry import build
from debrismps.geometry.lattice import (cell_centres, lattice_period, rotation_matrix,
                                        turned_cell_centres)
from debrismps.kinds import Kind

EXAMPLES = Path(__file__).parent.parent / "examples"
TURNS = [(2, 1, 1, 1), (3, 1, 1, 0), (1, 1, 0, 0)]


@pytest.mark.parametrize("q", TURNS)
def test_rotation_is_orthogonal_and_in_lowest_terms(q):
    matrix, m = rotation_matrix(q)
    rotation = matrix / m
    assert np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-15)
    assert np.isclose(np.linalg.det(rotation), 1.0)
    assert m % 2 == 1  # in lowest terms: no turned point lies on a box face
    assert np.gcd.reduce([m, *matrix.ravel()]) == 1


def test_unturned_lattice_is_the_cell_centres():
    d0 = 0.005
    turned = turned_cell_centres((1, 0, 0, 0), (4, 3), range(-2, 3), d0)
    assert np.array_equal(turned, cell_centres((range(4), range(3), range(-2, 3)), d0))


@pytest.mark.parametrize("q", TURNS)
def test_turned_lattice_fills_a_periodic_box_seamlessly(q):
    d0 = 0.005
    m = lattice_period(q)
    nx, ny, z = 2 * m, m, range(-3, 4)
    points = turned_cell_centres(q, (nx, ny), z, d0)
    assert len(points) == nx * ny * len(z)  # one point per d0^3 of the box, exactly
    assert points[:, 0].min() >= 0 and points[:, 0].max() < nx * d0
    assert points[:, 1].min() >= 0 and points[:, 1].max() < ny * d0
    images = np.concatenate([points + [a * nx * d0, b * ny * d0, 0.0]
                             for a in (-1, 0, 1) for b in (-1, 0, 1)])
    distance, _ = cKDTree(images).query(points, k=8)
    assert distance[:, 1].min() == pytest.approx(d0, rel=1e-12)  # no seam, no doubled point
    inside = (points[:, 2] > z.start * d0 + d0) & (points[:, 2] < z.stop * d0 - d0)
    assert np.allclose(distance[inside, 1:7], d0, rtol=1e-12)  # six neighbours at d0
    assert np.all(distance[inside, 7] > 1.4 * d0)
    # the plates' normal z in the lattice's frame is the rotation's last row: off every axis,
    # but for the quarter turn
    normal = rotation_matrix(q)[0][2]
    assert (np.abs(normal).max() == m) == (q == (1, 1, 0, 0))


def test_oblique_slope_layer_has_one_first_layer_point_per_d0_squared():
    case = load_case(EXAMPLES / "sliding_layer_oblique.toml")
    state, domain = build(case)
    d0 = case.particles.d0
    nx, ny = round(case.geometry.length / d0), round(case.geometry.width / d0)
    wall = state.kind != Kind.FLUID
    z = state.position[:, 2]
    assert np.count_nonzero(state.kind == Kind.FLUID) == nx * ny * round(case.geometry.depth / d0)
    assert np.all(z[wall] < 0) and np.all(z[wall] > -3 * d0) and np.all(z[~wall] > 0)
    first = wall & (z > -d0)
    assert np.count_nonzero(first) == nx * ny
    assert np.all(state.wall_area[first] == d0 * d0) and np.all(state.wall_area[wall & ~first] == 0)
    assert state.wall_area.sum() == pytest.approx(nx * ny * d0 * d0, rel=1e-12)
    assert np.all(state.normal[wall] == [0.0, 0.0, 1.0])
    # the bed is a staircase: its first layer's depths spread over the whole (0, d0)
    assert np.ptp(z[first]) > 0.8 * d0


def test_a_box_that_the_turned_lattice_does_not_fill_is_refused_with_the_lengths_it_fits():
    text = (EXAMPLES / "sliding_layer_oblique.toml").read_text()
    raw = __import__("tomllib").loads(text)
    raw["geometry"]["length"] = 0.06
    with pytest.raises(CaseError) as error:
        parse_case(raw)
    message = str(error.value)
    for words in ("geometry.length = 0.06", "12 particles", "lattice_rotation = [2, 1, 1, 1]",
                  "7 d0 = 0.035 m", "0.035 or 0.07 m"):
        assert words in message, message
    raw["geometry"]["length"] = 0.07
    raw["geometry"]["lattice_rotation"] = [0, 0, 0, 0]
    with pytest.raises(CaseError, match="no rotation"):
        parse_case(raw)


def test_cli_refuses_the_unfitting_box_with_exit_2(tmp_path, capsys):
    text = (EXAMPLES / "sliding_layer_oblique.toml").read_text().replace("width = 0.035",
                                                                         "width = 0.03")
    case = tmp_path / "case.toml"
    case.write_text(text)
    assert main(["run", str(case), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "geometry.width = 0.03" in err and "Traceback" not in err


def test_on_a_staircase_bed_the_symmetric_pair_form_keeps_the_layer_s_momentum():
    # With the pressure gradient in pairs p_i + p_j the fluid's pairs push each other equally
    # and oppositely, and the walls push along their normal only: on a free-slip bed the
    # layer's mean velocity along it is g sin(theta) t exactly, however rough the staircase
    # under it (the minimum-pressure form's is not: 5-8 % short at 0.1 s, docs/walls.md).
    from debrismps.solver.schedules import TimeInterval
    from debrismps.validation.common import example_case, simulation_for
    case = example_case("sliding_layer_oblique", {"numerics": {"pressure_gradient": "sum"},
                                                  "time": {"end_time": 0.1}})
    sim = simulation_for(case, progress=False)
    along = case.gravity.magnitude * np.sin(np.radians(case.gravity.slope_deg))
    means = []

    def sample(s):
        if s.time > 0:
            fluid = s.state.kind == Kind.FLUID
            means.append((s.time, s.state.velocity[fluid].mean(axis=0)))

    sim.add_callback("sample", sample, TimeInterval(0.05))
    assert sim.run().status == "completed"
    assert len(means) == 2
    for time, mean in means:
        # round-off of ~1e5 steps of sums of ~1e3 terms: 1e-9 of g sin(theta) t
        assert mean[0] / (along * time) == pytest.approx(1.0, abs=1e-9)
        assert abs(mean[1]) / (along * time) < 1e-9
