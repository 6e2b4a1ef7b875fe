"""Hazard maps of a terrain run: the peak flow depth, speed and pressure, the arrival time and
the deposit, on a grid of cells over the terrain, and the runout.

In each cell the flow depth is the fluid's volume over the cell's area, N d0^3 / A: a depth
measured vertically, as the avalanche and debris-flow tools map it (RAMMS, r.avaflow,
AvaFrame), which on ground at angle theta is the depth normal to it over cos(theta). The speed
is that of the cell's mean velocity, the depth-averaged speed, and the pressure rho v^2 of
it, in kPa (the impact-pressure convention of those tools). Each map is the peak over the
samples; the arrival time is the first sample at which the depth reaches the threshold, and
the deposit the depth of the last sample. The maps are maxima and minima over samples, so that
sampling one state twice (a resumed run replays the samples after its checkpoint exactly)
changes none of them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

MAPS = ("peak_depth", "peak_speed", "peak_pressure", "arrival_time", "deposit_depth")


@dataclass(frozen=True)
class MapGrid:
    """Cells of cell_x by cell_y from the local origin (the terrain's south-west corner)."""

    cell_x: float
    cell_y: float
    nx: int
    ny: int

    @classmethod
    def over(cls, extent: tuple[float, float], cell: float) -> "MapGrid":
        """Cells of about ``cell`` that tile the terrain's ``extent`` exactly."""
        nx, ny = (max(1, round(length / cell)) for length in extent)
        return cls(extent[0] / nx, extent[1] / ny, nx, ny)

    def centres(self) -> tuple[np.ndarray, np.ndarray]:
        """x and y of the cell centres, (ny, nx) each, rows from the south."""
        x = (np.arange(self.nx) + 0.5) * self.cell_x
        y = (np.arange(self.ny) + 0.5) * self.cell_y
        return np.meshgrid(x, y)

    def cell_of(self, position: np.ndarray) -> np.ndarray:
        """The flat index (row-major, rows from the south) of each point's cell; -1 outside."""
        i = np.floor(position[:, 0] / self.cell_x).astype(np.int64)
        j = np.floor(position[:, 1] / self.cell_y).astype(np.int64)
        inside = (i >= 0) & (i < self.nx) & (j >= 0) & (j < self.ny)
        return np.where(inside, j * self.nx + i, -1)


class HazardMaps:
    """The maps of ``MAPS`` on ``grid``, from samples of the fluid particles."""

    def __init__(self, grid: MapGrid, d0: float, density: float, threshold: float):
        self.grid = grid
        self.particle_volume = d0 ** 3
        self.density = density
        self.threshold = threshold
        shape = (grid.ny, grid.nx)
        self.maps = {"peak_depth": np.zeros(shape), "peak_speed": np.zeros(shape),
                     "peak_pressure": np.zeros(shape), "arrival_time": np.full(shape, np.nan),
                     "deposit_depth": np.zeros(shape)}

    def depth_and_speed(self, position: np.ndarray,
                        velocity: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The flow depth and the cell's mean-velocity speed in each cell, (ny, nx) each."""
        g = self.grid
        cell = g.cell_of(position)
        inside = cell >= 0
        cell = cell[inside]
        size = g.nx * g.ny
        count = np.bincount(cell, minlength=size).astype(np.float64)
        momentum = [np.bincount(cell, weights=velocity[inside, a], minlength=size)
                    for a in range(3)]
        mean = np.stack(momentum) / np.maximum(count, 1.0)
        depth = count * self.particle_volume / (g.cell_x * g.cell_y)
        return depth.reshape(g.ny, g.nx), np.linalg.norm(mean, axis=0).reshape(g.ny, g.nx)

    def sample(self, time: float, position: np.ndarray, velocity: np.ndarray) -> None:
        depth, speed = self.depth_and_speed(position, velocity)
        m = self.maps
        np.maximum(m["peak_depth"], depth, out=m["peak_depth"])
        np.maximum(m["peak_speed"], speed, out=m["peak_speed"])
        np.maximum(m["peak_pressure"], 1e-3 * self.density * speed ** 2, out=m["peak_pressure"])
        arrived = np.isnan(m["arrival_time"]) & (depth >= self.threshold)
        m["arrival_time"][arrived] = time
        m["deposit_depth"] = depth

    def restore(self, maps: dict) -> None:
        """Take back the maps of an earlier segment of the run (``maps``, by name)."""
        self.maps = {name: np.array(maps[name], dtype=np.float64) for name in MAPS}

    def runout(self, ground, releases) -> dict | None:
        """The reached cell (peak depth >= threshold) farthest in plan from the release areas:
        its centre (local), the distance from the nearest release, and the travel angle
        atan(dz / L) from the highest ground of the releases, dz the drop and L the distance
        in plan between the two; None where no cell was reached."""
        import shapely
        reached = self.maps["peak_depth"] >= self.threshold
        if not reached.any():
            return None
        x, y = self.grid.centres()
        released = shapely.union_all([r.polygon for r in releases])
        px, py = x[reached], y[reached]
        distance = shapely.distance(released, shapely.points(px, py))
        far = int(np.argmax(distance))
        inside = shapely.contains_xy(released, x, y)
        if inside.any():
            tx, ty = x[inside], y[inside]
        else:
            point = released.representative_point()
            tx, ty = np.array([point.x]), np.array([point.y])
        top_ground = ground(tx, ty)
        top = int(np.nanargmax(top_ground))
        drop = float(top_ground[top] - ground(px[far:far + 1], py[far:far + 1])[0])
        length = math.hypot(px[far] - tx[top], py[far] - ty[top])
        return {"point_local_m": [float(px[far]), float(py[far])],
                "distance_from_release_m": float(distance[far]),
                "drop_m": drop, "length_m": length,
                "travel_angle_deg": math.degrees(math.atan2(drop, length))}
