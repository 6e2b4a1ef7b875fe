"""From a validated case to a finished run directory.

``run_case`` makes the case's stepper (``backends``), wires it to the output writers
(snapshots, time series, summary, figures) and runs it. A run is a pure function
of its case: nothing here reads global state, but for the command line that the summary records.
"""

from __future__ import annotations

import json
import math
import os
import platform
import sys
from pathlib import Path

import numba

from . import __version__
from .backends import make_stepper
from .case import Case, CaseError, data_files, estimate_particles
from .io.checkpoint import (Checkpointer, checkpoint_case, checkpoint_data, checkpoints,
                            intact_checkpoint, restore)
from .io.files import read_json, write_json
from .io.timeseries import TimeSeriesWriter, read_timeseries
from .io.maps import MapsOutput
from .io.ownership import accept_any, claim, empty_only
from .analysis.hazard_maps import HazardMaps, MapGrid
from .analysis.wall_loads import WallLoads, surface_pressure
from .io.outputs import (Gauges, PlanViews, Profiles, Snapshots, TimeSeries, WallForces,
                         boundary_reports)
from .progress import ProgressDisplay
from .solver.schedules import TIME_TOLERANCE, SpecifiedTimes, TimeInterval
from .solver.simulation import Outcome, Simulation


def add_outputs(sim: Simulation, case: Case, out: Path, resumed_at: float | None,
                identity: dict) -> None:
    """The output writers of ``[output]`` and ``[measurements]``, in the order they write at
    one time: the checkpointer last, so that a checkpoint at t follows every row at t, with
    the case's ``identity`` (``case_identity``)."""
    o, m = case.output, case.measurements
    d0 = case.particles.d0
    interval = o.timeseries_interval or o.interval / 10
    if o.snapshots:
        # the pressure the walls bear, where the step runs on the CPU (docs/walls.md)
        fields = {"wall_pressure": lambda s: surface_pressure(s.stepper)} \
            if hasattr(sim.stepper, "pass_observers") else {}
        sim.add_output("snapshots", Snapshots(out, TimeInterval(o.interval), resumed_at,
                                              fields))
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
    loads = wall_loads_of(sim.stepper)
    if loads is not None:
        sim.add_output("wall_forces", WallForces(out / "forces.csv", TimeInterval(interval), loads,
                                                 loads.present, resumed_at))
    if case.geometry.type == "terrain" and o.maps:
        sim.add_output("maps", terrain_maps(case, out, TimeInterval(o.map_interval or interval),
                                            resumed_at))
    sim.add_output("checkpointer", Checkpointer(
        out, TimeInterval(o.checkpoint_interval or 10 * o.interval),
        json.dumps(identity, sort_keys=True), o.checkpoints_kept))


def terrain_maps(case: Case, out: Path, schedule, resumed_at: float | None) -> MapsOutput:
    """The hazard maps' output of a terrain case (``io.maps``)."""
    dem = case.terrain_dem()
    grid = MapGrid.over(dem.extent, case.map_cell())
    d0 = case.particles.d0
    threshold = case.output.map_threshold or 2.0 * d0 ** 3 / (grid.cell_x * grid.cell_y)
    maps = HazardMaps(grid, d0, case.bulk_density(), threshold)
    return MapsOutput(out / "maps", schedule, maps, dem, case.terrain_releases(), resumed_at)


def observe_walls(case: Case, stepper) -> None:
    """With ``output.wall_forces``, the stepper's named walls' loads, observed from the start
    (before a resume restores their sums)."""
    o = case.output
    if o.wall_forces:
        WallLoads.attached_to(stepper, o.wall_force_every, o.moment_point)


def wall_loads_of(stepper) -> WallLoads | None:
    return next((o for o in getattr(stepper, "pass_observers", ()) if isinstance(o, WallLoads)),
                None)


# Keys a resumed run may change: how long it runs and what it writes, not the physics.
RESUMABLE_CHANGES = ("time", "output")


def case_identity(case: Case) -> dict:
    """What identifies a case: every value, and the content of every data file it names."""
    return {**case.model_dump(mode="json"), "data_files": data_files(case.model_dump())}


def check_resumable(case: Case, data: dict, out: Path) -> None:
    before = checkpoint_case(data)
    now = case_identity(case)
    for section in (before, now):  # either backend resumes the other's checkpoints
        section.get("numerics", {}).pop("backend", None)
    # A checkpoint of an earlier version recorded no data files: then only their paths count.
    files_before = before.pop("data_files", None)
    files_now = now.pop("data_files")
    changed = sorted(k for k in set(before) | set(now)
                     if k not in RESUMABLE_CHANGES and before.get(k) != now.get(k))
    if changed:
        raise CaseError(f"--resume {str(out)!r} holds a run of another case: its "
                        f"{', '.join('[' + k + ']' for k in changed)} differ from this case file")
    for key, file in (files_before or {}).items():
        digest = files_now.get(key, {}).get("sha256")
        if digest != file["sha256"]:
            raise CaseError(f"--resume {str(out)!r}: the data file {key} = {file['path']!r} has "
                            f"changed since the run started (SHA-256 {file['sha256'][:12]}... "
                            f"then, {str(digest)[:12]}... now); put the file back as it was, "
                            f"or start a new run")


def resume_point(stepper, out: Path) -> tuple[Path, dict]:
    """The newest intact checkpoint of ``out`` and its data; the damaged ones newer than it
    are named on stderr and passed over. A CaseError if there is none, or none intact."""
    if not checkpoints(out):
        raise CaseError(f"--resume {str(out)!r}: no checkpoint there to resume from")
    found, data, skipped = intact_checkpoint(out, keys=checkpoint_data(stepper))
    for path, why in skipped:
        print(f"debrismps: skipped the damaged checkpoint {str(path)!r}: {why}",
              file=sys.stderr)
    if found is None:
        raise CaseError(f"--resume {str(out)!r}: no checkpoint there is intact ("
                        + "; ".join(f"{p.name}: {why}" for p, why in skipped) + ")")
    return found, data


def run_case(case: Case, out: Path, *, force: bool = False, progress: bool = True,
             figures: bool = True, resume: bool = False, case_file: Path | None = None) -> dict:
    """Run ``case`` and fill ``out``; returns the summary (also written to summary.json).

    ``out`` belongs to this call while it runs (``io.ownership``): another run or resume of
    it is refused. With ``resume``, continue the run in ``out`` from its newest intact
    checkpoint: the outputs up to the checkpoint are kept and the state continues exactly as
    if never interrupted; a run already complete at the end time is left as it is.
    ``case_file``, the file the case was read from, is recorded in the summary.
    """
    out = Path(out)
    if resume and not out.is_dir():
        raise CaseError(f"--resume {str(out)!r}: no checkpoint there to resume from")
    with claim(out, option="--resume" if resume else "--out", force=force and not resume,
               accept=accept_any if resume else empty_only):
        stepper = make_stepper(case)
        observe_walls(case, stepper)
        resumed = None
        if resume:
            found, data = resume_point(stepper, out)
            check_resumable(case, data, out)
            at = float(data["stepper.time"])
            finished = _already_completed(case, out, at)
            if finished is not None:
                return finished
            restore(stepper, data)
            resumed = {"checkpoint": str(found), "time": at,
                       "wall_time_s": float(data.get("run.wall_time_s", 0.0))}
        return _run(case, stepper, out, resumed, progress, figures, case_file)


def _already_completed(case: Case, out: Path, at: float) -> dict | None:
    """A resume at ``at``: the summary of a run already complete at the end time (nothing to
    do), None where there is time left; a CaseError for an end time before ``at``."""
    end = case.time.end_time
    if at > end + TIME_TOLERANCE:
        raise CaseError(f"--resume {str(out)!r}: its newest checkpoint is at t = {at:.6g} s, "
                        f"after time.end_time = {end:.6g} s; a run does not go back: give an "
                        f"end time of at least {at:.6g} s")
    summary = read_json(out / "summary.json")
    if math.isclose(at, end, rel_tol=1e-12, abs_tol=TIME_TOLERANCE) \
            and summary.get("status") == "completed":
        summary["message"] = f"already completed at t = {at:.6g} s; nothing changed"
        return summary
    return None


def _run(case: Case, stepper, out: Path, resumed: dict | None, progress: bool, figures: bool,
         case_file: Path | None) -> dict:
    identity = case_identity(case)
    write_json(out / "case.json", identity)
    display = ProgressDisplay(case.time.end_time, case.case.name, enabled=progress)
    sim = Simulation(stepper, case.time.end_time, max_speed=case.numerics.sound_speed,
                     max_particles=int(2 * estimate_particles(case)), progress=display,
                     wall_time_before_s=resumed["wall_time_s"] if resumed else 0.0,
                     resumed=resumed is not None)
    add_outputs(sim, case, out, resumed["time"] if resumed else None, identity)
    summary: dict = {}
    made_by = provenance(case, case_file)
    if resumed:
        made_by["resumed_from"] = resumed["checkpoint"]

    def finish(s: Simulation, outcome: Outcome) -> None:
        summary.update(make_summary(s, outcome), **impacts(case, out), **made_by)
        write_json(out / "summary.json", summary)

    sim.at_end(finish)
    write_json(out / "summary.json", {"status": "running", "message": "the run is in progress",
                                      **made_by})
    sim.run()
    if figures and summary.get("status") != "failed":
        from .plots import plot_run
        plot_run(out)
    return summary


def impacts(case: Case, out: Path) -> dict:
    """The impact coefficient of each structure with a gauge (``analysis.impact``), from the
    run's forces.csv and gauges.csv; its rows into impact.csv."""
    gauged = [s for s in case.structures if s.gauge is not None]
    if not gauged or not (out / "forces.csv").is_file() or not (out / "gauges.csv").is_file():
        return {}
    from .analysis.impact import flow_width, impact_coefficient
    forces, gauges = read_timeseries(out / "forces.csv"), read_timeseries(out / "gauges.csv")
    d0 = case.particles.d0
    width = round(case.geometry.width / d0) * d0  # the lattice's, as the gauges take it
    report, columns = {}, {"t": forces.get("t", [])}
    for structure, solid in zip(case.structures, case.structure_solids()):
        if structure.gauge is None:
            continue
        rows, report[structure.name] = impact_coefficient(
            forces, gauges, structure.name, structure.gauge, case.bulk_density(),
            -case.gravity.vector()[2], flow_width(structure.shape, solid.bounds(), width), d0)
        columns.update({f"{structure.name}_{k}": v for k, v in rows.items() if k != "t"})
    writer = TimeSeriesWriter(out / "impact.csv", list(columns))
    for k in range(len(columns["t"])):
        writer.append({c: float(v[k]) for c, v in columns.items()})
    writer.close()
    return {"impact": {"file": "impact.csv", "structures": report}}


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
        **{force.name: force.report() for force in stepper.forces},
        **{name: sim.outputs[name].report() for name in ("wall_forces", "maps")
           if name in sim.outputs},
        "kernel": {"d0": stepper.kernel.d0, "re": stepper.kernel.re, "n0": stepper.kernel.n0,
                   "lambda": stepper.kernel.lam},
        "machine": {"cores": os.cpu_count(), "numba_threads": numba.get_num_threads(),
                    "python": platform.python_version()},
    }

