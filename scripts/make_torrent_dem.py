"""Write the synthetic torrent DEM of the terrain example (examples/terrain_torrent.tif).

A channel falling at 20 degrees opens onto a fan of 5 degrees: 360 m from west to east,
120 m from south to north, cells of 2 m, in UTM zone 54N (EPSG:32654) with the offsets of a
real grid, so that a case reads it as it would a surveyed DEM. Along the thalweg the slope
turns from tan 20 to tan 5 degrees over about 40 m around the apex, x_a = 220 m
(tanh-blended, integrated in closed form); across it the channel has banks 8 m high, rising
as 1 - exp(-(y'/15 m)^2) with y' the distance from the axis, which fade out at the apex;
below it the fan is a cone about the apex, falling at 5 degrees along every radius, so that a
flow spreads. Elevations are stored as 32-bit floats (to 6e-5 m at 1000 m).

    python scripts/make_torrent_dem.py [PATH]
"""

import math
import sys
from pathlib import Path

import numpy as np

WEST, SOUTH = 541_200.0, 3_905_400.0  # the grid's south-west corner, m (EPSG:32654)
CELL = 2.0
COLUMNS, ROWS = 180, 60
APEX = 220.0  # where the channel opens onto the fan, m from the west edge
BLEND = 20.0  # the half-width of the change of slope, m
AXIS = 60.0  # the channel's axis, m from the south edge
CHANNEL, FAN = math.tan(math.radians(20.0)), math.tan(math.radians(5.0))
BANKS, BANK_WIDTH = 8.0, 15.0  # m
TOP = 1100.0  # the thalweg's elevation at the west edge, m


def thalweg(x):
    """The elevation along the axis: slope FAN + (CHANNEL - FAN) (1 - tanh((x - APEX) / BLEND)) / 2,
    integrated from x = 0."""
    def log_cosh(u):
        return np.logaddexp(u, -u) - math.log(2.0)
    integral = (0.5 * (CHANNEL + FAN) * x - 0.5 * (CHANNEL - FAN) * BLEND
                * (log_cosh((x - APEX) / BLEND) - log_cosh(-APEX / BLEND)))
    return TOP - integral


def elevation(x, y):
    """The ground at (x, y), m from the south-west corner."""
    across = y - AXIS
    channel = 0.5 * (1.0 - np.tanh((x - APEX) / BLEND))
    banks = BANKS * channel * (1.0 - np.exp(-(across / BANK_WIDTH) ** 2))
    beyond = np.maximum(x - APEX, 0.0)
    cone = FAN * (np.hypot(beyond, across) - beyond) * (1.0 - channel)
    return thalweg(x) + banks - cone


def write(path: Path, columns: int = COLUMNS) -> None:
    """The DEM, ``columns`` cells from west to east (the fan longer for more)."""
    import rasterio
    from affine import Affine
    x = (np.arange(columns) + 0.5) * CELL
    y = (ROWS - 0.5 - np.arange(ROWS)) * CELL  # rows from the north, as a raster holds them
    z = elevation(x[None, :], y[:, None]).astype(np.float32)
    transform = Affine(CELL, 0.0, WEST, 0.0, -CELL, SOUTH + ROWS * CELL)
    with rasterio.open(path, "w", driver="GTiff", width=columns, height=ROWS, count=1,
                       dtype="float32", crs="EPSG:32654", transform=transform, nodata=-9999.0,
                       compress="deflate", predictor=3) as dst:
        dst.write(z, 1)


if __name__ == "__main__":
    write(Path(sys.argv[1]) if len(sys.argv) > 1 else
          Path(__file__).resolve().parents[1] / "examples" / "terrain_torrent.tif")
