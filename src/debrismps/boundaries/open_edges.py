"""Open edges: fluid particles that leave a terrain's box across (past its west, east, south
or north edge) are retired and counted, edge by edge, as the flume's outflow retires them
(``outflow.park``). Leaving through the bottom, under the ground's band of wall particles, or
over the top is a leak or a splash, and stops the run as in every other geometry."""

from __future__ import annotations

from numba import njit

from ..kinds import FLUID
from ..step.declare import ParticlePass
from .base import BoundaryChange, OpenBoundary
from .outflow import park, parking_offset

EDGES = ("west", "east", "south", "north")


@njit(inline="always", cache=True)
def retire_past_edges_at(position, velocity, kind, number_density, pressure, west, east, south,
                         north, offset, i):
    """Retire fluid particle i if it is past an edge of the box across; returns 1 for the edge
    it left by, (west, east, south, north): past a corner, by its x edge."""
    if kind[i] != FLUID:
        return 0, 0, 0, 0
    x = position[i, 0]
    y = position[i, 1]
    by_west = 1 if x < west else 0
    by_east = 1 if x >= east else 0
    along_x = by_west + by_east
    by_south = 1 if y < south and along_x == 0 else 0
    by_north = 1 if y >= north and along_x == 0 else 0
    if along_x + by_south + by_north == 0:
        return 0, 0, 0, 0
    park(position, velocity, kind, number_density, pressure, offset, i)
    return by_west, by_east, by_south, by_north


RETIRE_PAST_EDGES = ParticlePass("retire_past_edges", retire_past_edges_at, "all",
                                 renames=(("offset", "parking"),),
                                 reduce=("sum", "sum", "sum", "sum"))


class OpenEdges(OpenBoundary):
    """The box's edges across, [west, east) x [south, north), open; ``volume`` the volume a
    particle stands for (d0^3), so that what left is reported in m^3."""

    passes = (RETIRE_PAST_EDGES,)

    def __init__(self, west: float, east: float, south: float, north: float, volume: float):
        self.bounds = {"west": west, "east": east, "south": south, "north": north}
        self.volume = volume
        self.removed = dict.fromkeys(EDGES, 0)

    def checkpoint_state(self) -> dict:
        return {f"removed_{edge}": count for edge, count in self.removed.items()}

    def restore_state(self, data: dict) -> None:
        self.removed = {edge: int(data[f"removed_{edge}"]) for edge in EDGES}

    def report(self, time: float) -> dict:
        """The particles retired (the time series' ``outflow``) and the volume out through
        each edge, m^3 (the summary's)."""
        return {"outflow": sum(self.removed.values()),
                **{f"volume_out_{edge}_m3": count * self.volume
                   for edge, count in self.removed.items()}}

    def constants(self, kernel, domain, cutoff: float) -> dict:
        return {**self.bounds, "parking": parking_offset(domain.length, cutoff)}

    def after_step(self, results: dict, time: float, dt: float, max_id) -> BoundaryChange:
        counts = results["retire_past_edges"]
        for edge, count in zip(EDGES, counts):
            self.removed[edge] += int(count)
        return BoundaryChange(kinds_changed=sum(int(c) for c in counts) > 0)
