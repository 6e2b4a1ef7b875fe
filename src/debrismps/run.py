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
import numpy as np

from . import __version__
from .analysis.front import front_position
from .analysis.gauges import gauge_reading, velocity_profile
from .boundaries import Inflow, Outflow
from .case import Case, CaseError, estimate_particles
from .io.checkpoint import checkpoint_case, newest_checkpoint, read_checkpoint, write_checkpoint
from .io.files import write_json
from .io.snapshots import SnapshotWriter
from .io.timeseries import TimeSeriesWriter
from .kinds import Kind
from .progress import ProgressDisplay
from .solver.backends import make_stepper
from .solver.simulation import Outcome, Simulation

TIMESERIES_COLUMNS = ["t", "step", "dt", "n_fluid", "n_wall", "n_inlet", "released",
                      "outflow", "removed_outside", "max_speed", "kinetic_energy", "front_x"]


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


def measure(sim: Simulation, dt: float = 0.0) -> dict:
    stepper = sim.stepper
    state = stepper.state
    max_speed, speed2 = stepper.speed_stats()
    mass = stepper.model.density * stepper.kernel.d0 ** 3
    counts = state.counts()
    inflow = boundary(stepper, Inflow)
    outflow = boundary(stepper, Outflow)
    return {"t": sim.time, "step": stepper.counters.steps, "dt": dt,
            "n_fluid": counts["fluid"], "n_wall": counts["wall_noslip"] + counts["wall_slip"],
            "n_inlet": counts["inlet"], "released": inflow.released if inflow else 0,
            "outflow": outflow.removed if outflow else 0,
            "removed_outside": stepper.counters.removed_outside, "max_speed": max_speed,
            "kinetic_energy": 0.5 * mass * speed2,
            "front_x": front_position(state, stepper.neighbourhood, stepper.kernel.d0)}


def boundary(stepper, kind: type):
    return next((b for b in stepper.boundaries if isinstance(b, kind)), None)


def add_measurements(sim: Simulation, case: Case, out: Path, interval: float,
                     resumed_at: float | None = None) -> list:
    """Gauges, velocity profiles and plan views of ``[measurements]``; returns the writers."""
    m = case.measurements
    d0 = case.particles.d0
    width = round(case.geometry.width / d0) * d0
    writers = []
    if m.gauges:
        gauges = TimeSeriesWriter(out / "gauges.csv", ["t", "x", "depth", "mean_velocity"],
                                  resume_after=resumed_at)
        writers.append(gauges)

        def read_gauges(s: Simulation) -> None:
            for x in m.gauges:
                depth, velocity = gauge_reading(s.state, x, d0, width)
                gauges.append({"t": s.time, "x": x, "depth": depth, "mean_velocity": velocity})

        sim.every(interval, read_gauges)
    if m.profile_station is not None and m.profile_times:
        profiles = TimeSeriesWriter(out / "profiles.csv",
                                    ["t", "x", "z", "u_x", "particles", "surface"],
                                    resume_after=resumed_at)
        writers.append(profiles)
        top = getattr(case.geometry, "side_wall_height", None) or 1.0

        def read_profile(s: Simulation) -> None:
            z, u, count, surface = velocity_profile(s.state, m.profile_station, d0, top)
            for zi, ui, ci in zip(z, u, count):
                if ci:
                    profiles.append({"t": s.time, "x": m.profile_station, "z": zi, "u_x": ui,
                                     "particles": int(ci), "surface": surface})

        sim.at_times(m.profile_times, read_profile)
    if m.planview_times:
        (out / "planview").mkdir(exist_ok=True)

        def save_planview(s: Simulation) -> None:
            st = s.state
            fluid = st.kind == Kind.FLUID
            np.savez_compressed(out / "planview" / f"t_{s.time:08.4f}.npz", time=s.time,
                                x=st.position[fluid, 0], y=st.position[fluid, 1],
                                z=st.position[fluid, 2],
                                speed=np.linalg.norm(st.velocity[fluid], axis=1))

        sim.at_times(m.planview_times, save_planview)
    return writers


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
        stepper.restore(data)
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

    if case.output.snapshots:
        snapshots = SnapshotWriter(out, case.output.interval, resume_after=resumed_at)
        sim.every(case.output.interval, lambda s: snapshots.write(s.state, s.time))
    series = TimeSeriesWriter(out / "timeseries.csv", TIMESERIES_COLUMNS, resume_after=resumed_at)
    last_time = [stepper.time]

    def record(s: Simulation) -> None:
        series.append(measure(s, s.time - last_time[0]))
        last_time[0] = s.time

    interval = case.output.timeseries_interval or case.output.interval / 10
    sim.every(interval, record)
    writers = add_measurements(sim, case, out, interval, resumed_at)
    identity = case_json(case)
    keep = case.output.checkpoints_kept
    sim.every(case.output.checkpoint_interval or 10 * case.output.interval,
              lambda s: write_checkpoint(out, s.stepper, identity, keep, s.elapsed_wall_s()))
    summary: dict = {}
    made_by = provenance(case, case_file)

    def finish(s: Simulation, outcome: Outcome) -> None:
        if outcome.status == "interrupted" and outcome.whole_step:
            write_checkpoint(out, s.stepper, identity, keep, s.elapsed_wall_s())
        series.close()
        for writer in writers:
            writer.close()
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
    inflow, outflow = boundary(stepper, Inflow), boundary(stepper, Outflow)
    if inflow is not None:
        particles["released"] = inflow.released
        particles["released_volume_m3"] = inflow.released_volume()
        particles["inflow_volume_m3"] = inflow.hydrograph.volume(sim.time)
    if outflow is not None:
        particles["outflow"] = outflow.removed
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

