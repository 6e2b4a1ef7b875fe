"""maps/: a terrain run's hazard maps (``analysis.hazard_maps``) as GeoTIFFs in the DEM's CRS,
and the terrain they lie on.

At every sample the maps so far are saved to ``maps/accumulated.npz`` (replaced whole, never
half-written), which a resumed run reads back; when the run ends, however it ends, each map
is written as a GeoTIFF of 32-bit floats on its grid, north up, in the DEM's coordinates
(NaN where a map has no value: the arrival time of a cell never reached), beside
``terrain.tif``, the ground as the run used it (cropped and coarsened, ``io.dem``).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..analysis.hazard_maps import MAPS, HazardMaps
from ..kinds import Kind

FILES = {"peak_depth": "peak_depth_m.tif", "peak_speed": "peak_speed_m_s.tif",
         "peak_pressure": "peak_pressure_kPa.tif", "arrival_time": "arrival_time_s.tif",
         "deposit_depth": "deposit_depth_m.tif"}
TERRAIN_FILE = "terrain.tif"


def write_geotiff(path: Path, values: np.ndarray, west: float, south: float, cell_x: float,
                  cell_y: float, crs: str | None) -> None:
    """``values`` (rows from the south) as a north-up GeoTIFF whose south-west corner is
    (west, south), written to a temporary name and moved into place."""
    import rasterio
    from affine import Affine
    rows, columns = values.shape
    transform = Affine(cell_x, 0.0, west, 0.0, -cell_y, south + rows * cell_y)
    partial = path.with_name(path.name + ".partial")
    with rasterio.open(partial, "w", driver="GTiff", width=columns, height=rows, count=1,
                       dtype="float32", crs=crs, transform=transform, nodata=np.nan,
                       compress="deflate") as dst:
        dst.write(values[::-1].astype(np.float32), 1)
    os.replace(partial, path)


class MapsOutput:
    """Samples the fluid into ``maps`` on ``schedule``; writes the GeoTIFFs when closed."""

    def __init__(self, directory: Path, schedule, maps: HazardMaps, dem, releases,
                 resume_after: float | None = None):
        self.schedule = schedule
        self.directory = Path(directory)
        self.maps = maps
        self.dem = dem
        self.releases = releases
        self.directory.mkdir(parents=True, exist_ok=True)
        self.saved = self.directory / "accumulated.npz"
        if resume_after is not None and self.saved.exists():
            with np.load(self.saved) as data:
                maps.restore({name: data[name] for name in MAPS})

    def __call__(self, sim) -> None:
        state = sim.state
        fluid = state.kind == Kind.FLUID
        self.maps.sample(sim.time, state.position[fluid], state.velocity[fluid])
        partial = self.directory / "accumulated.partial.npz"
        np.savez(partial, **self.maps.maps)
        os.replace(partial, self.saved)

    def close(self) -> None:
        west, south = self.dem.origin[:2]
        g = self.maps.grid
        for name, values in self.maps.maps.items():
            write_geotiff(self.directory / FILES[name], values, west, south, g.cell_x, g.cell_y,
                          self.dem.crs)
        write_geotiff(self.directory / TERRAIN_FILE, self.dem.elevation + self.dem.origin[2],
                      west, south, self.dem.dx, self.dem.dy, self.dem.crs)

    def report(self) -> dict:
        """What the summary says of the maps: the files, the grid, the threshold, the
        runout (in the DEM's coordinates) and the peaks."""
        from ..geometry.terrain import terrain_shape
        d = self.dem
        ground = terrain_shape(d)
        runout = self.maps.runout(lambda x, y: ground.ground(x, y)[0], self.releases)
        if runout is not None:
            x, y = runout.pop("point_local_m")
            runout["point"] = [x + d.origin[0], y + d.origin[1]]
        m = self.maps.maps
        return {"directory": self.directory.name, "files": dict(FILES, terrain=TERRAIN_FILE),
                "cell_m": [self.maps.grid.cell_x, self.maps.grid.cell_y],
                "threshold_m": self.maps.threshold,
                "depth": "the fluid's volume over each cell's area: measured vertically",
                "peak_depth_m": float(m["peak_depth"].max()),
                "peak_speed_m_s": float(m["peak_speed"].max()),
                "peak_pressure_kPa": float(m["peak_pressure"].max()),
                "area_reached_m2": float(np.count_nonzero(m["peak_depth"] >= self.maps.threshold)
                                         * self.maps.grid.cell_x * self.maps.grid.cell_y),
                "runout": runout}
