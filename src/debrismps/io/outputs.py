"""The output writers of a run, each a named entry of ``Simulation.outputs`` with a schedule.

Each is called with the simulation when its schedule is due and closed at the end:
``TimeSeries`` (timeseries.csv), ``Gauges`` (gauges.csv), ``Profiles`` (profiles.csv),
``WallForces`` (forces.csv),
``PlanViews`` (planview/t_*.npz), ``Snapshots`` (VTU + PVD for ParaView); the checkpointer is
``io.checkpoint.Checkpointer``. With ``resume_after`` a writer keeps what an earlier segment of
the run wrote up to that time and continues after it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..analysis.front import front_position
from ..analysis.gauges import gauge_reading, velocity_profile
from ..analysis.wall_loads import COMPONENTS
from ..kinds import Kind
from .snapshots import SnapshotWriter
from .timeseries import TimeSeriesWriter, read_timeseries

TIMESERIES_COLUMNS = ["t", "step", "dt", "n_fluid", "n_wall", "n_inlet", "released",
                      "outflow", "removed_outside", "max_speed", "kinetic_energy", "front_x"]


def boundary_reports(stepper, time: float) -> dict:
    """What the open boundaries report (``report(time)`` of each), merged."""
    merged = {}
    for boundary in stepper.boundaries:
        merged.update(boundary.report(time))
    return merged


def measure(sim, dt: float = 0.0) -> dict:
    """One row of the time series: counts, speeds, kinetic energy and the front."""
    stepper = sim.stepper
    state = stepper.state
    max_speed, speed2 = stepper.speed_stats()
    mass = stepper.model.density * stepper.kernel.d0 ** 3
    counts = state.counts()
    reports = boundary_reports(stepper, sim.time)
    return {"t": sim.time, "step": stepper.counters.steps, "dt": dt,
            "n_fluid": counts["fluid"], "n_wall": counts["wall_noslip"] + counts["wall_slip"],
            "n_inlet": counts["inlet"], "released": reports.get("released", 0),
            "outflow": reports.get("outflow", 0),
            "removed_outside": stepper.counters.removed_outside, "max_speed": max_speed,
            "kinetic_energy": 0.5 * mass * speed2,
            "front_x": front_position(state, stepper.neighbourhood, stepper.kernel.d0)}


class CsvOutput:
    """An output writing rows of ``columns`` to a CSV file (``TimeSeriesWriter``)."""

    columns: list[str] = []

    def __init__(self, path: Path, schedule, resume_after: float | None = None):
        self.schedule = schedule
        self.writer = TimeSeriesWriter(path, self.columns, resume_after=resume_after)

    def close(self) -> None:
        self.writer.close()


class TimeSeries(CsvOutput):
    """timeseries.csv: ``measure`` at every due time; ``dt`` is the time since the last row."""

    columns = TIMESERIES_COLUMNS

    def __init__(self, path: Path, schedule, start_time: float,
                 resume_after: float | None = None):
        super().__init__(path, schedule, resume_after)
        self.last_time = start_time

    def __call__(self, sim) -> None:
        self.writer.append(measure(sim, sim.time - self.last_time))
        self.last_time = sim.time


class WallForces(CsvOutput):
    """forces.csv: the force and moment on each named wall that has particles, N and N m, the
    mean over the steps ``loads`` (``analysis.wall_loads.WallLoads``) sampled since the last
    row; ``samples`` says how many (a row with none, as at the start time, holds NaN)."""

    def __init__(self, path: Path, schedule, loads, walls: list[int],
                 resume_after: float | None = None):
        self.loads = loads
        self.walls = [(w, loads.names[w]) for w in walls]
        self.columns = ["t", "samples"] + [f"{name}_{c}" for _, name in self.walls
                                           for c in COMPONENTS]
        super().__init__(path, schedule, resume_after)

    def __call__(self, sim) -> None:
        samples, mean = self.loads.take()
        row = {"t": sim.time, "samples": samples}
        for w, name in self.walls:
            row.update({f"{name}_{c}": float(v) for c, v in zip(COMPONENTS, mean[w])})
        self.writer.append(row)

    def report(self) -> dict:
        """Per wall, the peak |F| of the rows with its time and vector, and the last row's F:
        read from the file, so that a resumed run's summary covers the whole run."""
        rows = read_timeseries(self.writer.path)
        walls = {}
        for _, name in self.walls:
            force = np.array([rows.get(f"{name}_{c}", []) for c in COMPONENTS[:3]]).T
            sampled = np.flatnonzero(np.isfinite(force).all(axis=1)) if force.size else []
            if len(sampled) == 0:
                walls[name] = None
                continue
            magnitude = np.linalg.norm(force[sampled], axis=1)
            peak = sampled[int(np.argmax(magnitude))]
            walls[name] = {"peak_force_N": float(magnitude.max()),
                           "peak_time_s": rows["t"][peak],
                           "peak_force_vector_N": force[peak].tolist(),
                           "final_force_vector_N": force[sampled[-1]].tolist()}
        return {"file": self.writer.path.name, "moment_point_m": self.loads.point.tolist(),
                "sampled_every_steps": self.loads.every,
                "filter": "each row is the mean over the steps sampled in its interval",
                "walls": walls}


class Gauges(CsvOutput):
    """gauges.csv: flow depth and mean velocity at each station x."""

    columns = ["t", "x", "depth", "mean_velocity"]

    def __init__(self, path: Path, schedule, stations, d0: float, width: float,
                 resume_after: float | None = None):
        super().__init__(path, schedule, resume_after)
        self.stations, self.d0, self.width = list(stations), d0, width

    def __call__(self, sim) -> None:
        for x in self.stations:
            depth, velocity = gauge_reading(sim.state, x, self.d0, self.width)
            self.writer.append({"t": sim.time, "x": x, "depth": depth,
                                "mean_velocity": velocity})


class Profiles(CsvOutput):
    """profiles.csv: the velocity profile u_x(z) at one station."""

    columns = ["t", "x", "z", "u_x", "particles", "surface"]

    def __init__(self, path: Path, schedule, station: float, d0: float, top: float,
                 resume_after: float | None = None):
        super().__init__(path, schedule, resume_after)
        self.station, self.d0, self.top = station, d0, top

    def __call__(self, sim) -> None:
        z, u, count, surface = velocity_profile(sim.state, self.station, self.d0, self.top)
        for zi, ui, ci in zip(z, u, count):
            if ci:
                self.writer.append({"t": sim.time, "x": self.station, "z": zi, "u_x": ui,
                                    "particles": int(ci), "surface": surface})


class PlanViews:
    """planview/t_*.npz: the fluid particles' positions and speeds, for the plan-view figure."""

    def __init__(self, directory: Path, schedule):
        self.schedule = schedule
        self.directory = Path(directory)
        self.directory.mkdir(exist_ok=True)

    def __call__(self, sim) -> None:
        state = sim.state
        fluid = state.kind == Kind.FLUID
        np.savez_compressed(self.directory / f"t_{sim.time:08.4f}.npz", time=sim.time,
                            x=state.position[fluid, 0], y=state.position[fluid, 1],
                            z=state.position[fluid, 2],
                            speed=np.linalg.norm(state.velocity[fluid], axis=1))


class Snapshots:
    """The particles for ParaView (``SnapshotWriter``); with ``fields``, a dict of name to a
    function of the simulation giving one more value per particle (``wall_pressure``)."""

    def __init__(self, directory: Path, schedule, resume_after: float | None = None,
                 fields: dict | None = None):
        self.schedule = schedule
        self.writer = SnapshotWriter(directory, resume_after=resume_after)
        self.fields = dict(fields or {})

    def __call__(self, sim) -> None:
        self.writer.write(sim.state, sim.time,
                          {name: field(sim) for name, field in self.fields.items()})
