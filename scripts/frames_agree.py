"""A block sliding on a frictionless DEM of a plane: does the terrain's ground hold it without
friction, as the flume's bed-aligned bed does (docs/terrain.md, "Frames agree")?

The DEM is the plane z = 812.4 - 0.30 x - 0.12 y (17.9 degrees, its fall line across the
lattice's axes), 32 x 24 cells of 2 m, written as a GeoTIFF; the ground is free-slip and the
block, 8 x 8 m and 2 m deep, is water (nu = 1e-3 m^2/s) released at rest. Nothing but the
ground's friction acts on the block's centre of mass along the fall line: its velocity there
is g sin(theta) t exactly, whatever the block's shape does, for as long as no particle leaves.
The script prints, for each wall model, the ratio of the fluid's mean velocity along the fall
line to g sin(theta) t at each time (the flume's free-slip sliding layer: within 1.7 %).

Run: .venv/bin/python scripts/frames_agree.py [d0]   (default d0 = 0.5 m; about 2 min)
"""

from __future__ import annotations

import math
import sys
import tempfile
from pathlib import Path

import numpy as np
import rasterio
from affine import Affine

from debrismps.case import parse_case
from debrismps.kinds import Kind
from debrismps.solver.schedules import SpecifiedTimes
from debrismps.validation.common import simulation_for

EAST, NORTH, CRS = 541200.0, 3905500.0, "EPSG:32654"
SLOPE = (-0.30, -0.12)  # dz/dx, dz/dy
CELL, COLUMNS, ROWS = 2.0, 32, 24
TIMES = (0.25, 0.5, 0.75, 1.0)


def write_plane(path: Path) -> Path:
    x = (np.arange(COLUMNS) + 0.5) * CELL
    y = ROWS * CELL - (np.arange(ROWS) + 0.5) * CELL
    z = 812.4 + SLOPE[0] * x[None, :] + SLOPE[1] * y[:, None]
    with rasterio.open(path, "w", driver="GTiff", height=ROWS, width=COLUMNS, count=1,
                       dtype="float64", crs=CRS,
                       transform=Affine(CELL, 0.0, EAST, 0.0, -CELL, NORTH)) as dst:
        dst.write(z, 1)
    return path


def run(dem: Path, d0: float, wall_model: str) -> list[float]:
    south = NORTH - ROWS * CELL
    corners = [[EAST + 8.0, south + 12.0], [EAST + 16.0, south + 12.0],
               [EAST + 16.0, south + 20.0], [EAST + 8.0, south + 20.0]]
    case = parse_case({
        "case": {"name": f"frames_agree_{wall_model}"},
        "geometry": {"type": "terrain", "dem": str(dem), "headroom": 4.0, "wall": "slip",
                     "release": [{"polygon": corners, "depth": 2.0}]},
        "particles": {"d0": d0}, "rheology": {"law": "newtonian", "kinematic_viscosity": 1e-3},
        "numerics": {"sound_speed": 50.0, "wall_model": wall_model},
        "time": {"end_time": TIMES[-1]}, "output": {"interval": TIMES[-1]}})
    sim = simulation_for(case, False)
    gradient = np.array([*SLOPE])
    tan = float(np.linalg.norm(gradient))
    fall = np.array([-gradient[0], -gradient[1], -tan * tan]) / (tan * math.sqrt(1 + tan * tan))
    g_along = 9.81 * tan / math.sqrt(1 + tan * tan)
    ratios = []

    def sample(s) -> None:
        fluid = s.state.kind == Kind.FLUID
        ratios.append(float(s.state.velocity[fluid].mean(axis=0) @ fall) / (g_along * s.time))

    sim.add_callback("sample", sample, SpecifiedTimes(TIMES))
    outcome = sim.run()
    print(f"{wall_model:>9}: {outcome.status}, {np.count_nonzero(sim.state.kind == Kind.FLUID)} "
          f"fluid; u_fall / (g sin theta t) at t = {list(TIMES)} s: "
          f"{[round(r, 4) for r in ratios]}", flush=True)
    return ratios


if __name__ == "__main__":
    d0 = float(sys.argv[1]) if len(sys.argv) > 1 else 0.5
    with tempfile.TemporaryDirectory() as folder:
        dem = write_plane(Path(folder) / "plane.tif")
        for model in ("particles", "surface"):
            run(dem, d0, model)
