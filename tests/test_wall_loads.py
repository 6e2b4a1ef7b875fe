"""The loads on named walls (``analysis.wall_loads``): the per-wall lists, the pressure's pair
terms against the numpy oracle, their checkpoint, and what a run writes. The loads against
exact solutions are validation cases: the closed tank (tests/test_validation.py) and the
Poiseuille plates' momentum balance."""

import json

import numpy as np
import pytest

from debrismps.analysis.wall_loads import WallLoads, wall_parts
from debrismps.backends import make_stepper
from debrismps.case import CaseError, parse_case
from debrismps.io.checkpoint import checkpoint_data, restore
from debrismps.io.timeseries import read_timeseries
from debrismps.kinds import Kind
from debrismps.run import run_case

import oracle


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


def test_pressure_load_is_the_symmetric_pair_sum_with_each_wall():
    # F_W = (m / rho) Ds/n0 sum_i sum_{j in W} (p_i + p_j) (r_ij . n_j) n_j w_ij / |r_ij|^2,
    # the oracle's "sum" gradient with W's particles less the one without them.
    stepper = make_stepper(parse_case(tiny_tank()))
    for _ in range(30):
        stepper.step()
    loads = WallLoads.attached_to(stepper, point=(0.05, 0.03, 0.0))
    loads._step = np.zeros((len(loads.names), 6))
    loads._prepare(stepper)
    loads._add_pressure(stepper)
    s, k = stepper.state, stepper.kernel
    period = np.zeros(3)
    fluid = np.flatnonzero(s.kind == Kind.FLUID)
    mass = stepper.model.density * k.d0**3
    assert len(loads.present) == 5
    for w in loads.present:
        with_wall = np.concatenate([fluid, np.flatnonzero(s.wall == w)])

        def sum_gradient(index):
            return oracle.gradient(s.position[index], s.pressure[index], period, k.re, k.n0,
                                   "sum", s.normal[index])[:len(fluid)]

        push = mass / stepper.model.density * (sum_gradient(with_wall) - sum_gradient(fluid))
        force = push.sum(axis=0)
        moment = np.cross(s.position[fluid] - loads.point, push).sum(axis=0)
        scale = np.abs(force).max()
        assert scale > 0
        np.testing.assert_allclose(loads._step[w, :3], force, rtol=0, atol=1e-10 * scale)
        np.testing.assert_allclose(loads._step[w, 3:], moment, rtol=0, atol=1e-10 * scale)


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
