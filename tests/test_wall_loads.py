"""The loads on named walls (``analysis.wall_loads``): the per-wall lists, the pressure load of
still water against its exact value, their checkpoint, and what a run writes. The loads against
exact solutions are validation cases: the closed tank (tests/test_validation.py) and the
Poiseuille plates' momentum balance."""

import json

import numpy as np
import pytest

from debrismps.analysis.wall_loads import WallLoads, surface_pressure, wall_parts
from debrismps.backends import make_stepper
from debrismps.case import CaseError, parse_case
from debrismps.io.checkpoint import checkpoint_data, restore
from debrismps.io.snapshots import read_snapshot
from debrismps.io.timeseries import read_timeseries
from debrismps.kinds import Kind
from debrismps.run import run_case
from debrismps.validation.common import example_case


def tiny_tank(**output) -> dict:
    return {"case": {"name": "tiny_tank"},
            "geometry": {"type": "tank", "length": 0.1, "width": 0.06, "height": 0.12,
                         "fluid_depth": 0.08, "periodic_y": False, "wall": "noslip"},
            "particles": {"d0": 0.02}, "numerics": {"sound_speed": 10.0},
            "rheology": {"law": "newtonian", "kinematic_viscosity": 1e-3},
            "time": {"end_time": 0.05}, "output": {"interval": 0.01, **output}}


def test_wall_parts_hold_each_walls_neighbours_in_list_order():
    rng = np.random.default_rng(3)
    n, walls = 40, 3
    counts = rng.integers(0, 9, n)
    start = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    neighbours = rng.integers(0, n, start[-1]).astype(np.int32)
    wall = rng.integers(-1, walls, n).astype(np.int32)
    rows = np.flatnonzero(rng.random(n) < 0.6)
    starts, flat = wall_parts(start, neighbours, wall, rows, walls)
    for w in range(walls):
        for i in range(n):
            row = neighbours[start[i]:start[i + 1]]
            expected = row[wall[row] == w] if i in rows else row[:0]
            assert flat[starts[w, i]:starts[w, i + 1]].tolist() == expected.tolist()


def test_pressure_load_of_still_water_is_exact_on_every_wall():
    # With the fluid's pressure rho g (H - z) on the lattice, the pressure at each wall's
    # surface is exact (the hydrostatic term makes the Shepard mean exact), and the load is its
    # midpoint sum over the first layer's d0^2 cells: exact for the force, rho g H L W on the
    # bed and 1/2 rho g H^2 B on each wall, and for the moment the midpoint rule of
    # z rho g (H - z), whose centre of pressure lies d0^2 / (6 H) above H/3.
    case = parse_case(tiny_tank())
    stepper = make_stepper(case)
    s, g = stepper.state, case.gravity.magnitude
    rho, depth, length, width = 1000.0, 0.08, 0.1, 0.06
    fluid = s.kind == Kind.FLUID
    s.pressure[fluid] = rho * g * (depth - s.position[fluid, 2])
    loads = WallLoads.attached_to(stepper, point=(0.0, 0.0, 0.0))
    loads._step = np.zeros((len(loads.names), 6))
    loads._prepare(stepper)
    loads._add_pressure(stepper)
    f = dict(zip(loads.names, loads._step))
    np.testing.assert_allclose(f["bed"][:3], [0, 0, -rho * g * depth * length * width],
                               atol=1e-12)
    for name, axis, breadth, side in (("wall_x_min", 0, width, -1), ("wall_x_max", 0, width, 1),
                                      ("wall_y_min", 1, length, -1),
                                      ("wall_y_max", 1, length, 1)):
        force = np.zeros(3)
        force[axis] = side * 0.5 * rho * g * depth**2 * breadth
        np.testing.assert_allclose(f[name][:3], force, atol=1e-12)
        # M = r x F about the origin, r at the wall's middle across it and at the centre of
        # pressure
        d0 = case.particles.d0
        z = (np.arange(round(depth / d0)) + 0.5) * d0
        centre = np.sum(z * (depth - z)) / np.sum(depth - z)
        assert centre == pytest.approx(depth / 3 + d0**2 / (6 * depth))
        at = np.array([length / 2, width / 2, centre])
        at[axis] = length if (axis == 0 and side == 1) else width if side == 1 else 0.0
        np.testing.assert_allclose(f[name][3:], np.cross(at, force), atol=1e-12)


def test_loads_since_the_last_row_are_part_of_a_checkpoint():
    case = parse_case(tiny_tank())
    stepper = make_stepper(case)
    loads = WallLoads.attached_to(stepper)
    for _ in range(5):
        stepper.step()
    data = checkpoint_data(stepper)
    samples, mean = loads.take()
    assert samples == 5 and np.isfinite(mean[loads.present]).all()
    again = make_stepper(case)
    twin = WallLoads.attached_to(again)
    restore(again, data)
    assert twin.take()[0] == 5
    np.testing.assert_array_equal(twin.take()[1], np.full_like(mean, np.nan))


def test_a_run_writes_forces_and_their_peaks(tmp_path):
    raw = tiny_tank(wall_forces=True, wall_force_every=1)
    raw["geometry"]["periodic_y"] = True
    raw["geometry"]["width"] = 0.12
    summary = run_case(parse_case(raw), tmp_path, progress=False, figures=False)
    rows = read_timeseries(tmp_path / "forces.csv")
    # periodic in y: no y walls, so no columns for them
    assert [c for c in rows if c.endswith("_Fx")] == ["bed_Fx", "wall_x_min_Fx", "wall_x_max_Fx"]
    assert rows["samples"][0] == 0 and all(n > 0 for n in rows["samples"][1:])
    assert all(f < 0 for f in rows["bed_Fz"][1:])  # the water presses the bed down
    report = json.loads((tmp_path / "summary.json").read_text())["wall_forces"]
    assert report == summary["wall_forces"]
    bed = report["walls"]["bed"]
    peak = max(range(1, len(rows["t"])), key=lambda r: np.linalg.norm(
        [rows[f"bed_{c}"][r] for c in ("Fx", "Fy", "Fz")]))
    assert bed["peak_time_s"] == rows["t"][peak]
    assert bed["peak_force_N"] == pytest.approx(np.linalg.norm(bed["peak_force_vector_N"]))


def test_wall_forces_on_the_cuda_backend_are_refused():
    raw = tiny_tank(wall_forces=True)
    raw["numerics"]["backend"] = "cuda"
    with pytest.raises(CaseError, match="output.wall_forces"):
        parse_case(raw)


def test_surface_pressure_of_still_water_is_exact_and_the_snapshots_carry_it(tmp_path):
    # The pressure a wall bears, as the loads integrate it and the snapshots show it
    # (``wall_pressure``): with the fluid at rho g (H - z) it is rho g (H - z_s) at each first-
    # layer wall particle's surface point z_s, exactly, and 0 on every other particle.
    case = parse_case(tiny_tank())
    stepper = make_stepper(case)
    s, g, depth = stepper.state, case.gravity.magnitude, 0.08
    fluid = s.kind == Kind.FLUID
    s.pressure[fluid] = 1000.0 * g * (depth - s.position[fluid, 2])
    pressure = surface_pressure(stepper)
    first = s.wall_area > 0
    surface_z = s.position[first, 2] + 0.5 * case.particles.d0 * s.normal[first, 2]
    wet = surface_z < depth - case.particles.d0  # a neighbour's reach below the surface
    np.testing.assert_allclose(pressure[first][wet], 1000.0 * g * (depth - surface_z[wet]),
                               rtol=1e-12)
    assert np.all(pressure[~first] == 0.0)

    run_case(case, tmp_path, progress=False, figures=False)
    last = read_snapshot(sorted((tmp_path / "snapshots").glob("*.vtu"))[-1])
    on_wall = np.isin(last["id"], s.id[first])
    assert np.all(last["wall_pressure"][~on_wall] == 0.0)
    bed = on_wall & (last["wall"] == 0)
    # after 0.05 s of settling the bed bears the water's weight to the start-up's waves
    assert last["wall_pressure"][bed].mean() == pytest.approx(1000.0 * g * depth, rel=0.3)


@pytest.mark.parametrize("wall_model", ["particles", "surface"])
def test_surface_pressure_is_not_taken_through_a_plate(wall_model):
    # Still water at rho g (H - z) in front of a plate one lattice layer thick, dry behind it:
    # every wetted surface point in front of the plate (its face, the bed and the side walls)
    # bears rho g (H - z_s) exactly, and every one behind it 0, though the fluid in front lies
    # within re of the bed's row just behind the plate.
    case = example_case("plate_in_a_tank", {"numerics": {"wall_model": wall_model}})
    stepper = make_stepper(case)
    s, g, depth, d0 = stepper.state, case.gravity.magnitude, 0.15, case.particles.d0
    fluid = s.kind == Kind.FLUID
    s.pressure[fluid] = 1000.0 * g * (depth - s.position[fluid, 2])
    pressure = surface_pressure(stepper)
    first = np.flatnonzero(s.wall_area > 0)
    surface = s.position[first] + 0.5 * d0 * s.normal[first]
    wet = (surface[:, 2] < depth - d0) & (surface[:, 0] <= 0.2 + 1e-9)
    np.testing.assert_allclose(pressure[first[wet]], 1000.0 * g * (depth - surface[wet, 2]),
                               rtol=1e-12)
    behind = surface[:, 0] > 0.2 + 1e-9
    assert behind.sum() > 0 and np.all(pressure[first[behind]] == 0.0)
