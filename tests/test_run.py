"""A short run writes everything a user reads: snapshots, time series, summary, figures."""

import json
from pathlib import Path

import numpy as np
import pytest

from debrismps.case import load_case
from debrismps.io.snapshots import read_snapshot
from debrismps.io.timeseries import read_timeseries
from debrismps.run import run_case

# Its module fixture is computed once: its tests keep to one xdist worker.
pytestmark = pytest.mark.xdist_group("run")

EXAMPLES = Path(__file__).parent.parent / "examples"


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    case = load_case(EXAMPLES / "dam_break.toml", {"time.end_time": 0.05})
    return out, run_case(case, out, force=True, progress=False)


def test_summary(short_run):
    out, summary = short_run
    on_disk = json.loads((out / "summary.json").read_text())
    assert on_disk["status"] == "completed"
    for key in ("status", "message", "steps", "simulated_time", "wall_time_s", "particles",
                "particle_steps_per_s", "pair_interactions_per_s"):
        assert key in on_disk
    assert on_disk["simulated_time"] == pytest.approx(0.05)
    assert on_disk["particles"]["fluid"] == 1200
    assert on_disk["particle_steps_per_s"] > 0


def test_snapshot_series(short_run):
    out, _ = short_run
    pvd = (out / "particles.pvd").read_text()
    files = sorted((out / "snapshots").glob("*.vtu"))
    assert len(files) == 4  # t = 0, 0.02, 0.04 and the end
    assert pvd.count("<DataSet") == len(files)
    first, last = read_snapshot(files[0]), read_snapshot(files[-1])
    for field in ("velocity", "pressure", "number_density", "kind"):
        assert field in last
    assert np.abs(first["velocity"]).max() == 0.0
    fluid = last["kind"] == 0
    assert last["velocity"][fluid, 2].mean() < 0  # the column is falling


def test_timeseries_and_figures(short_run):
    out, _ = short_run
    data = read_timeseries(out / "timeseries.csv")
    for column in ("t", "n_fluid", "max_speed", "kinetic_energy"):
        assert column in data
    assert data["t"][0] == 0.0 and data["t"][-1] == pytest.approx(0.05)
    assert np.all(np.diff(data["kinetic_energy"][:5]) > 0)  # released column gains energy
    assert (out / "timeseries.png").stat().st_size > 1000
    assert (out / "side_view.png").stat().st_size > 1000


def test_run_stopped_inside_a_step_keeps_its_results(tmp_path, monkeypatch):
    # A KeyboardInterrupt that is not deferred to the end of a step (a second Ctrl-C): what
    # was written stays, and nothing is written from the half-advanced state.
    from debrismps.cpu import stepper as stepper_module
    original = stepper_module.ExplicitMPS.step
    calls = {"n": 0}

    def interrupting(self, dt=None):
        calls["n"] += 1
        if calls["n"] == 150:
            raise KeyboardInterrupt
        return original(self, dt)

    monkeypatch.setattr(stepper_module.ExplicitMPS, "step", interrupting)
    case = load_case(EXAMPLES / "dam_break.toml", {"time.end_time": 0.1})
    summary = run_case(case, tmp_path / "out", progress=False, figures=False)
    assert summary["status"] == "interrupted"
    on_disk = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert on_disk["status"] == "interrupted" and on_disk["steps"] == 149
    assert "inside a step" in on_disk["message"]
    assert len(list((tmp_path / "out" / "snapshots").glob("*.vtu"))) >= 1
    rows = (tmp_path / "out" / "timeseries.csv").read_text().splitlines()
    assert len(rows) > 5  # the header and a row each 0.002 s up to t ≈ 0.014 s
    assert not (tmp_path / "out" / "checkpoints" / "checkpoint_0000000149.npz").exists()


@pytest.mark.parametrize("x_span, z_span, stretch", [(2.0, 0.1, 5), (360.0, 100.0, 1),
                                                      (10.0, 0.01, 500), (1.0, 0.25, 1),
                                                      (1.0, 0.125, 2)])
def test_side_views_state_their_vertical_exaggeration(x_span, z_span, stretch):
    # at least a quarter as high as long, by 1, 2 or 5 times a power of ten
    from debrismps.plots import vertical_exaggeration
    assert vertical_exaggeration(x_span, z_span) == stretch
    assert stretch * z_span >= 0.25 * x_span or stretch == 1
