"""Release areas drawn in a GIS: the polygons of a GeoJSON file, a shapefile or a GeoPackage
layer (pyogrio), reprojected to the DEM's coordinate reference system where theirs differs
(pyproj). A file without a CRS is taken to be in the DEM's."""

from __future__ import annotations

from pathlib import Path

import numpy as np


class ReleaseFileError(ValueError):
    """A release file that cannot be read or used: the message names it and what is wrong."""


def read_release_polygons(path: str | Path, layer: str | None, crs: str | None) -> list:
    """The polygons of ``path`` (its ``layer``, or its first), each part of a multipolygon on
    its own, in the coordinates of ``crs`` (WKT; None: the DEM has none, and the file must not
    have one either)."""
    import pyogrio
    import shapely
    from pyogrio.errors import DataLayerError, DataSourceError

    path = Path(path)
    try:
        meta, _, geometry, _ = pyogrio.raw.read(path, layer=layer, read_geometry=True,
                                                force_2d=True)
    except (DataSourceError, DataLayerError, OSError, ValueError) as error:
        raise ReleaseFileError(f"release file {str(path)!r} cannot be read as vector data (a "
                               f"GeoJSON file, a shapefile, a GeoPackage): {error}") from None
    shapes = shapely.get_parts(shapely.from_wkb(geometry)) if geometry is not None else []
    polygons = [s for s in shapes if s is not None and s.geom_type == "Polygon"]
    others = sorted({s.geom_type for s in shapes if s is not None} - {"Polygon"})
    if others or not polygons:
        raise ReleaseFileError(f"release file {str(path)!r}: a release area is a polygon; the "
                               f"file holds " + (", ".join(others) if others else "none"))
    source = meta.get("crs")
    if source and crs is None:
        raise ReleaseFileError(f"release file {str(path)!r} is in {source}, and the DEM has no "
                               f"CRS to carry it into: give the DEM its CRS, or the file none")
    if source and crs is not None:
        from pyproj import CRS, Transformer
        if not CRS.from_user_input(source).equals(CRS.from_user_input(crs)):
            to_dem = Transformer.from_crs(source, crs, always_xy=True)
            polygons = [shapely.transform(p, lambda xy: np.column_stack(
                to_dem.transform(xy[:, 0], xy[:, 1]))) for p in polygons]
    invalid = [k for k, p in enumerate(polygons) if not p.is_valid or p.area <= 0.0]
    if invalid:
        reason = shapely.is_valid_reason(polygons[invalid[0]])
        raise ReleaseFileError(f"release file {str(path)!r}: polygon {invalid[0]} is not a "
                               f"simple polygon ({reason})")
    return polygons
