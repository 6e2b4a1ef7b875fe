"""From a validated case to a finished run directory.

``run_case`` makes the case's stepper (``solver.backends``), wires it to the output writers
(snapshots, time series, summary, figures) and runs it. A run is a pure function
of its case: nothing here reads global state, but for the command line that the summary records.
"""

from __future__ import annotations

import json
import os
import platform
import shutil
import sys
from pathlib import Path

import numba

from . import __version__
from .case import Case, CaseError, estimate_particles
from .io.checkpoint import (Checkpointer, checkpoint_case, newest_checkpoint, read_checkpoint,
                            restore)
from .io.files import write_json
from .io.outputs import (Gauges, PlanViews, Profiles, Snapshots, TimeSeries,
                         boundary_reports)
from .progress import ProgressDisplay
from .solver.backends import make_stepper
from .solver.schedules import SpecifiedTimes, TimeInterval
from .solver.simulation import Outcome, Simulation


def prepare_output(out: Path, force: bool) -> Path:
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise CaseError(f"--out {str(out)!r} exists and is not a directory")
    if out.exists() and any(out.iterdir()):
        if not force:
            raise CaseError(f"--out {str(out)!r} already holds files; choose another directory "
                            f"or pass --force to overwrite it")
        shutil.rmtree(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as error:
        raise CaseError(f"--out {str(out)!r} is not writable: {error.strerror}") from None
    return out


def add_outputs(sim: Simulation, case: Case, out: Path, resumed_at: float | None) -> None:
    """The output writers of ``[output]`` and ``[measurements]``, in the order they write at
    one time: the checkpointer last, so that a checkpoint at t follows every row at t."""
    o, m = case.output, case.measurements
    d0 = case.particles.d0
    interval = o.timeseries_interval or o.interval / 10
    if o.snapshots:
        sim.add_output("snapshots", Snapshots(out, TimeInterval(o.interval), resumed_at))
    sim.add_output("timeseries", TimeSeries(out / "timeseries.csv", TimeInterval(interval),
                                            sim.time, resumed_at))
    if m.gauges:
        width = round(case.geometry.width / d0) * d0
        sim.add_output("gauges", Gauges(out / "gauges.csv", TimeInterval(interval), m.gauges,
                                        d0, width, resumed_at))
    if m.profile_station is not None and m.profile_times:
        top = getattr(case.geometry, "side_wall_height", None) or 1.0
        sim.add_output("profiles", Profiles(out / "profiles.csv", SpecifiedTimes(m.profile_times),
                                            m.profile_station, d0, top, resumed_at))
    if m.planview_times:
        sim.add_output("planviews", PlanViews(out / "planview", SpecifiedTimes(m.planview_times)))
    sim.add_output("checkpointer", Checkpointer(
        out, TimeInterval(o.checkpoint_interval or 10 * o.interval), case_json(case),
        o.checkpoints_kept))


# Keys a resumed run may change: how long it runs and what it writes, not the physics.
RESUMABLE_CHANGES = ("time", "output")


def case_json(case: Case) -> str:
    return json.dumps(case.model_dump(mode="json"), sort_keys=True)


def check_resumable(case: Case, data: dict, out: Path) -> None:
    before = checkpoint_case(data)
    now = json.loads(case_json(case))
    for section in (before, now):  # either backend resumes the other's checkpoints
        section.get("numerics", {}).pop("backend", None)
    changed = sorted(k for k in set(before) | set(now)
                     if k not in RESUMABLE_CHANGES and before.get(k) != now.get(k))
    if changed:
        raise CaseError(f"--resume {str(out)!r} holds a run of another case: its "
                        f"{', '.join('[' + k + ']' for k in changed)} differ from this case file")


def run_case(case: Case, out: Path, *, force: bool = False, progress: bool = True,
             figures: bool = True, resume: bool = False, case_file: Path | None = None) -> dict:
    """Run ``case`` and fill ``out``; returns the summary (also written to summary.json).

    With ``resume``, continue the run in ``out`` from its newest checkpoint: the outputs up
    to the checkpoint are kept and the state continues exactly as if never interrupted.
    ``case_file``, the file the case was read from, is recorded in the summary.
    """
    stepper = make_stepper(case)
    resumed_at = None
    wall_before = 0.0
    if resume:
        found = newest_checkpoint(out) if Path(out).is_dir() else None
        if found is None:
            raise CaseError(f"--resume {str(out)!r}: no checkpoint there to resume from")
        try:
            data = read_checkpoint(found)
        except (OSError, ValueError, KeyError) as error:
            raise CaseError(f"--resume: checkpoint {str(found)!r} cannot be read: {error}") from None
        check_resumable(case, data, Path(out))
        restore(stepper, data)
        resumed_at = stepper.time
        wall_before = float(data.get("run.wall_time_s", 0.0))
        out = Path(out)
    else:
        out = prepare_output(out, force)
    write_json(out / "case.json", case.model_dump(mode="json"))
    display = ProgressDisplay(case.time.end_time, case.case.name, enabled=progress)
    sim = Simulation(stepper, case.time.end_time, max_speed=case.numerics.sound_speed,
                     max_particles=2 * estimate_particles(case), progress=display,
                     wall_time_before_s=wall_before)

    add_outputs(sim, case, out, resumed_at)
    summary: dict = {}
    made_by = provenance(case, case_file)

    def finish(s: Simulation, outcome: Outcome) -> None:
        summary.update(make_summary(s, outcome), **made_by)
        write_json(out / "summary.json", summary)

    sim.at_end(finish)
    write_json(out / "summary.json", {"status": "running", "message": "the run is in progress",
                                      **made_by})
    sim.run()
    if figures and summary.get("status") != "failed":
        from .plots import plot_run
        plot_run(out)
    return summary


def provenance(case: Case, case_file: Path | None) -> dict:
    """What made a run, so that its summary says it: the program's version, the command line
    of the process, the case file and the whole case as it ran (overrides applied)."""
    return {"debrismps": __version__, "command_line": list(sys.argv),
            "case_file": None if case_file is None else str(Path(case_file).resolve()),
            "case": case.model_dump(mode="json")}


def make_summary(sim: Simulation, outcome: Outcome) -> dict:
    stepper = sim.stepper
    counters = stepper.counters
    wall = max(sim.wall_time_s, 1e-12)
    particles = stepper.state.counts()
    particles["removed_outside"] = counters.removed_outside
    particles.update(boundary_reports(stepper, sim.time))
    total = stepper.state.size
    return {
        "status": outcome.status,
        "message": outcome.message,
        "steps": counters.steps,
        "simulated_time": sim.time,
        "wall_time_s": sim.wall_time_s,
        "particles": particles,
        "particle_steps_per_s": total * counters.steps / wall,
        "pair_interactions_per_s": counters.pair_visits / wall,
        "neighbour_list_builds": stepper.neighbour_list.builds,
        "collisions": counters.collisions,
        "phase_seconds": counters.phase_seconds,
        "rheology": stepper.rheology.report(),
        "kernel": {"d0": stepper.kernel.d0, "re": stepper.kernel.re, "n0": stepper.kernel.n0,
                   "lambda": stepper.kernel.lam},
        "machine": {"cores": os.cpu_count(), "numba_threads": numba.get_num_threads(),
                    "python": platform.python_version()},
    }

