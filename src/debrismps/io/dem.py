"""A digital elevation model read from a GeoTIFF or an ESRI ASCII grid (rasterio, which reads
both of the grid's headers, ``xllcorner`` and ``xllcenter``), cropped and coarsened to what a
particle spacing resolves, in coordinates relative to a local origin.

The elevations are kept as a grid of cell centres from south to north (``Dem.elevation[j, i]``
at x = x0 + i dx, y = y0 + j dy, local coordinates), NaN where the file has no data. The local
origin (``Dem.origin``, in the DEM's coordinate reference system) is the crop's south-west
corner and the whole metre at or below its lowest ground, so that a particle's coordinates are
metres from the terrain, whatever the offsets of the CRS (a UTM northing is 5e6 m).
A grid finer than d0 is averaged onto cells of about d0 (``Resampling.average``, which skips
cells without data): the wall particles stand d0 apart and resolve nothing finer.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np


class DemError(ValueError):
    """A DEM that cannot be read or used: the message names the file and what is wrong."""


@dataclass(frozen=True)
class Dem:
    elevation: np.ndarray  # (ny, nx) ground elevation above origin[2] at the cell centres, m
    x0: float  # the first cell centre, local, m
    y0: float
    dx: float  # cell sizes, m
    dy: float
    origin: tuple[float, float, float]  # the local origin in the DEM's CRS, m
    crs: str | None  # the CRS as WKT, None where the file has none

    @property
    def extent(self) -> tuple[float, float]:
        """The grid's size (east-west, south-north): the local box is [0, extent)."""
        ny, nx = self.elevation.shape
        return nx * self.dx, ny * self.dy

    def to_local(self, xy) -> np.ndarray:
        """Points (x, y) in the DEM's CRS in local coordinates."""
        return np.asarray(xy, dtype=np.float64) - np.asarray(self.origin[:2])


def _check_metres(path: Path, source) -> None:
    """A DEM's coordinates must be metres: a CRS in degrees, or in another unit, is refused,
    and one that declares degrees over coordinates no longitude or latitude reaches says it
    holds metres. A DEM without a CRS is taken to be in metres."""
    crs = source.crs
    if crs is None:
        return
    west, south, east, north = source.bounds
    if crs.is_geographic:
        if max(abs(west), abs(east)) > 180.0 or max(abs(south), abs(north)) > 90.0:
            raise DemError(f"DEM {str(path)!r} declares {crs.to_string()}, in degrees, but its "
                           f"coordinates reach x {west:.6g} to {east:.6g}, y {south:.6g} to "
                           f"{north:.6g}: it holds metres; give it its projected CRS "
                           f"(gdal_edit.py -a_srs)")
        raise DemError(f"DEM {str(path)!r} is in {crs.to_string()}, in degrees; the solver "
                       f"needs metres: reproject it to a projected CRS (gdalwarp -t_srs, e.g. "
                       f"the UTM zone of the site)")
    unit, factor = crs.linear_units, crs.linear_units_factor[1]
    if abs(factor - 1.0) > 1e-12:
        raise DemError(f"DEM {str(path)!r} is in {crs.to_string()}, whose unit is {unit} "
                       f"({factor} m); the solver needs metres: reproject it (gdalwarp)")


def read_dem(path: str | Path, crop=None, d0: float | None = None) -> Dem:
    """The DEM in ``path``, cut to ``crop`` = (west, south, east, north) in its CRS (to whole
    cells: those whose centre lies inside), averaged onto cells no finer than ``d0``."""
    import rasterio
    from rasterio.enums import Resampling
    from rasterio.windows import Window, from_bounds

    path = Path(path)
    try:
        source = rasterio.open(path)
    except (rasterio.errors.RasterioError, OSError, ValueError) as error:
        raise DemError(f"DEM {str(path)!r} cannot be read as a raster (a GeoTIFF or an ESRI "
                       f"ASCII grid): {error}") from None
    with source:
        _check_metres(path, source)
        t = source.transform
        if t.b != 0.0 or t.d != 0.0 or t.a <= 0.0 or t.e >= 0.0:
            raise DemError(f"DEM {str(path)!r}: its grid is rotated or not north-up (transform "
                           f"{tuple(t)[:6]}); warp it to a north-up grid first (gdalwarp)")
        west, south, east, north = source.bounds
        window = Window(0, 0, source.width, source.height)
        if crop is not None:
            cw, cs, ce, cn = crop
            if not (cw < ce and cs < cn):
                raise DemError(f"crop = {list(crop)}: give west < east and south < north")
            if ce <= west or cw >= east or cn <= south or cs >= north:
                raise DemError(f"crop = {list(crop)} lies outside the DEM {str(path)!r}, which "
                               f"covers west {west:.6g} to east {east:.6g}, south {south:.6g} "
                               f"to north {north:.6g}")
            raw = from_bounds(max(cw, west), max(cs, south), min(ce, east), min(cn, north), t)
            col0, row0 = round(raw.col_off), round(raw.row_off)
            window = Window(col0, row0, max(1, round(raw.col_off + raw.width) - col0),
                            max(1, round(raw.row_off + raw.height) - row0))
        width, height = int(window.width), int(window.height)
        cells = (width, height)
        if d0 is not None and min(t.a, -t.e) < d0:
            cells = (max(1, math.floor(width * t.a / d0)), max(1, math.floor(height * -t.e / d0)))
        band = source.read(1, window=window, masked=True, out_shape=(cells[1], cells[0]),
                           resampling=Resampling.average, out_dtype="float64")
        crs = source.crs.to_wkt() if source.crs else None
        left, top = t @ (window.col_off, window.row_off)
    elevation = np.ma.filled(band.astype(np.float64), np.nan)[::-1].copy()  # south first
    if not np.isfinite(elevation).any():
        raise DemError(f"DEM {str(path)!r}: no cell with data in "
                       + (f"crop = {list(crop)}" if crop is not None else "the file"))
    dx = width * t.a / cells[0]
    dy = height * -t.e / cells[1]
    z0 = math.floor(np.nanmin(elevation))
    origin = (left, top - height * -t.e, float(z0))
    return Dem(elevation - z0, 0.5 * dx, 0.5 * dy, dx, dy, origin, crs)
