"""Checkpoints and exact restart; interruption and failure keep what was written."""

import json
from pathlib import Path

import numpy as np
import pytest

from debrismps.case import CaseError, load_case
from debrismps.cli import main
from debrismps.io.checkpoint import newest_checkpoint, read_checkpoint
from debrismps.run import run_case

# Its module fixture is computed once: its tests keep to one xdist worker.
pytestmark = pytest.mark.xdist_group("restart")

EXAMPLES = Path(__file__).parent.parent / "examples"
FIELDS = ("state.position", "state.velocity", "state.kind", "state.id", "state.pressure")


def flume_case(end_time):
    # Tsubaki flume: inflow conveyor, rheology state and neighbour list all carried over.
    return load_case(EXAMPLES / "flume_tsubaki.toml",
                     {"particles.d0": 0.01, "time.end_time": end_time, "output.interval": 0.01})


def signal_when(monkeypatch, target, name, condition):
    """Send this process SIGINT (Ctrl-C) from inside ``target.name`` when ``condition`` holds."""
    import os
    import signal
    original = getattr(target, name)

    def call_and_signal(self, *args, **kwargs):
        if condition(self):
            os.kill(os.getpid(), signal.SIGINT)
        return original(self, *args, **kwargs)

    monkeypatch.setattr(target, name, call_and_signal)


def at_step_400(m):
    from debrismps.cpu.stepper import ExplicitMPS
    signal_when(m, ExplicitMPS, "step", lambda stepper: stepper.counters.steps == 400)


def while_particles_enter(m):
    # Inside the inflow's update, between making new particles and the stepper appending and
    # listing them: the stop must wait for the end of the step.
    import itertools
    from debrismps.boundaries.inflow import Inflow
    original = Inflow.after_step
    steps = itertools.count(1)  # it runs once per step

    def after_step_and_signal(self, *args):
        import os
        import signal
        change = original(self, *args)
        if next(steps) >= 300 and change.added is not None:
            os.kill(os.getpid(), signal.SIGINT)
        return change

    m.setattr(Inflow, "after_step", after_step_and_signal)


@pytest.fixture(scope="module")
def whole_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("whole")
    summary = run_case(flume_case(0.06), out, progress=False, figures=False)
    assert summary["status"] == "completed"
    return out, summary


@pytest.mark.parametrize("interrupt", [at_step_400, while_particles_enter])
def test_resumed_run_is_bit_identical(tmp_path, monkeypatch, whole_run, interrupt):
    whole_dir, whole = whole_run
    with monkeypatch.context() as m:
        interrupt(m)
        cut = run_case(flume_case(0.06), tmp_path / "cut", progress=False, figures=False)
    assert cut["status"] == "interrupted" and 300 < cut["steps"] < whole["steps"]
    stopped = read_checkpoint(newest_checkpoint(tmp_path / "cut"))
    assert int(stopped["stepper.counters"][0]) == cut["steps"]

    resumed = run_case(flume_case(0.06), tmp_path / "cut", progress=False, figures=False,
                       resume=True)
    assert resumed["status"] == "completed" and resumed["steps"] == whole["steps"]
    # The wall time and the speed are those of the whole run, both segments.
    assert float(stopped["run.wall_time_s"]) == cut["wall_time_s"] > 0
    assert resumed["wall_time_s"] > cut["wall_time_s"]
    a = read_checkpoint(newest_checkpoint(whole_dir))
    b = read_checkpoint(newest_checkpoint(tmp_path / "cut"))
    for name in FIELDS:
        assert np.array_equal(a[name], b[name]), name
    # The outputs continue where they stopped: one row per time, in order.
    t = np.loadtxt(tmp_path / "cut" / "timeseries.csv", delimiter=",", skiprows=1, usecols=0)
    assert np.all(np.diff(t) > 0)
    t_whole = np.loadtxt(whole_dir / "timeseries.csv", delimiter=",", skiprows=1, usecols=0)
    assert np.array_equal(t, t_whole)


def test_resume_refuses_another_case(tmp_path):
    run_case(flume_case(0.005), tmp_path / "run", progress=False, figures=False)
    other = load_case(EXAMPLES / "flume_water.toml", {"particles.d0": 0.01, "time.end_time": 0.01})
    with pytest.raises(CaseError, match="another case"):
        run_case(other, tmp_path / "run", progress=False, resume=True)
    with pytest.raises(CaseError, match="no checkpoint"):
        run_case(other, tmp_path / "nothing", progress=False, resume=True)
    # The backend is not part of what a checkpoint must match: either resumes the other's.
    from debrismps.run import check_resumable
    data = read_checkpoint(newest_checkpoint(tmp_path / "run"))
    on_device = flume_case(0.005).model_copy(update={"numerics": flume_case(0.005).numerics
                                                     .model_copy(update={"backend": "cuda"})})
    check_resumable(on_device, data, tmp_path / "run")


def test_failure_is_reported_and_keeps_the_last_checkpoint(tmp_path):
    # A time step far above the acoustic limit makes the column explode: the run must stop
    # as failed with the step and the particles named, and keep its t = 0 checkpoint.
    case = load_case(EXAMPLES / "dam_break.toml", {"time.end_time": 0.2})
    raw = case.model_dump(mode="json")
    raw["numerics"]["fixed_dt"] = 4e-3
    raw["case"]["name"] = "unstable"
    from debrismps.case import parse_case
    summary = run_case(parse_case(raw), tmp_path / "bad", progress=False)
    assert summary["status"] == "failed"
    assert "at step" in summary["message"] and "ids" in summary["message"]
    on_disk = json.loads((tmp_path / "bad" / "summary.json").read_text())
    assert on_disk["status"] == "failed"
    assert newest_checkpoint(tmp_path / "bad") is not None


def test_cli_resume_options(tmp_path):
    case = str(EXAMPLES / "dam_break.toml")
    assert main(["run", case, "--quiet"]) == 2  # neither --out nor --resume
    assert main(["run", case, "--out", str(tmp_path / "a"), "--resume", str(tmp_path / "a")]) == 2
    assert main(["run", case, "--resume", str(tmp_path / "missing"), "--quiet"]) == 2


def test_sigterm_interrupts_cleanly(tmp_path):
    # SIGTERM (a batch system stopping the job) ends the run like Ctrl-C: checkpoint,
    # summary "interrupted", exit code 1.
    import os
    import signal
    import subprocess
    import sys
    import time
    out = tmp_path / "run"
    process = subprocess.Popen([sys.executable, "-m", "debrismps", "run",
                                str(EXAMPLES / "dam_break.toml"), "--out", str(out), "--quiet",
                                "--end-time", "5"], stderr=subprocess.PIPE, text=True,
                               env={**os.environ})
    deadline = time.time() + 300
    series = out / "timeseries.csv"
    while time.time() < deadline and (not series.exists() or len(series.read_text().splitlines()) < 5):
        time.sleep(0.2)
    process.send_signal(signal.SIGTERM)
    _, err = process.communicate(timeout=300)
    assert process.returncode == 1, err
    assert "Traceback" not in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted"
    assert newest_checkpoint(out) is not None


def test_fluid_escaping_over_a_wall_stops_the_run(tmp_path):
    # A column as high as the walls of a short tank: the surge climbs the far wall, spills
    # over it and leaves the box there, which must stop the run and name the particles.
    from debrismps.case import parse_case
    raw = {"case": {"name": "spill"},
           "geometry": {"type": "dam_break", "length": 0.16, "width": 0.06, "height": 0.2,
                        "column_length": 0.1, "column_height": 0.2, "periodic_y": True},
           "particles": {"d0": 0.01}, "time": {"end_time": 1.0},
           "output": {"interval": 0.05}}
    summary = run_case(parse_case(raw), tmp_path / "spill", progress=False, figures=False)
    assert summary["status"] == "failed", summary["message"]
    assert "left the domain" in summary["message"] and "ids" in summary["message"]


def test_resume_with_particles_retired_at_the_outflow(tmp_path, monkeypatch):
    # A flume filled over its whole length: particles leave through the outflow from the
    # first steps and wait, retired, for the next rebuild. Stopped while some wait, the run
    # must resume to the same state as the uninterrupted one.
    from debrismps.kinds import Kind
    from debrismps.cpu.stepper import ExplicitMPS

    def prefilled():
        return load_case(EXAMPLES / "flume_tsubaki.toml",
                         {"particles.d0": 0.01, "geometry.initial_depth": 0.05,
                          "time.end_time": 0.02, "output.interval": 0.01})

    whole = run_case(prefilled(), tmp_path / "whole", progress=False, figures=False)

    def retired_waiting(stepper):
        return stepper.counters.steps >= 60 and bool(np.any(stepper.state.kind == Kind.REMOVED))

    with monkeypatch.context() as m:
        signal_when(m, ExplicitMPS, "step", retired_waiting)
        cut = run_case(prefilled(), tmp_path / "cut", progress=False, figures=False)
    assert cut["status"] == "interrupted"
    stopped = read_checkpoint(newest_checkpoint(tmp_path / "cut"))
    assert np.any(stopped["state.kind"] == Kind.REMOVED)
    resumed = run_case(prefilled(), tmp_path / "cut", progress=False, figures=False, resume=True)
    assert resumed["steps"] == whole["steps"]
    a = read_checkpoint(newest_checkpoint(tmp_path / "whole"))
    b = read_checkpoint(newest_checkpoint(tmp_path / "cut"))
    for name in FIELDS + ("state.number_density",):
        assert np.array_equal(a[name], b[name]), name


def test_the_checkpoint_sections_and_their_keys():
    """The file's keys are the sections' (``io.checkpoint``): changing one breaks the resume
    of every checkpoint written before, so the set is pinned here."""
    from debrismps.io.checkpoint import checkpoint_data
    from debrismps.backends import make_stepper

    stepper = make_stepper(flume_case(0.01))
    keys = set(checkpoint_data(stepper))
    state = {f"state.{name}" for name in ("position", "velocity", "kind", "normal", "pressure",
                                          "number_density", "id", "wall",
                                          "wall_area")}
    own = {f"stepper.{name}" for name in ("time", "counters", "list_reference", "list_builds")}
    rheology = {"rheology.capped_total", "rheology.largest_viscosity"}
    boundaries = {k for k in keys if k.startswith(("boundary0.", "boundary1."))}
    assert keys == state | own | rheology | boundaries
    assert {k.split(".")[0] for k in boundaries} == {"boundary0", "boundary1"}  # in, out
