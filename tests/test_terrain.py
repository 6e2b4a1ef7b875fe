"""Terrain from a DEM: the file read (GeoTIFF, both headers of an ESRI ASCII grid, nodata,
crop, coarsening, the local origin), the height field's distance against the plane's exact
one, the wall band and the release built against a brute-force walk over the whole lattice,
and bad terrain input refused with its key."""

import math

import numpy as np
import pytest

from debrismps.case import CaseError, parse_case
from debrismps.geometry import build
from debrismps.geometry.shapes import HalfSpace, HeightField
from debrismps.io.dem import DemError, read_dem
from debrismps.kinds import Kind

# A UTM zone 54N grid: offsets of 5e5 and 3.9e6 m that the local origin takes away.
EAST, NORTH = 512_300.0, 3_901_200.0
CRS = "EPSG:32654"


def plane(x, y, z0=812.4, sx=-0.30, sy=-0.12):
    """A plane falling to the east and north, 17.9 degrees, its fall line across the axes."""
    return z0 + sx * x + sy * y


def write_geotiff(path, elevation_north_up, cell, west=EAST, north=NORTH, nodata=None):
    import rasterio
    from affine import Affine
    rows, cols = elevation_north_up.shape
    with rasterio.open(path, "w", driver="GTiff", height=rows, width=cols, count=1,
                       dtype="float64", crs=CRS, transform=Affine(cell, 0.0, west, 0.0, -cell, north),
                       nodata=nodata) as dst:
        dst.write(elevation_north_up, 1)
    return path


def plane_grid(cols, rows, cell, west=EAST, north=NORTH):
    """The plane at the cell centres, rows from north to south as a raster holds them, with
    x, y from the south-west corner."""
    x = (np.arange(cols) + 0.5) * cell
    y = rows * cell - (np.arange(rows) + 0.5) * cell
    return plane(x[None, :], y[:, None])


def test_geotiff_read_in_local_coordinates(tmp_path):
    # 1e-12 m: the values are the file's, moved by whole metres and cell-centre offsets
    path = write_geotiff(tmp_path / "plane.tif", plane_grid(40, 30, 2.0), 2.0)
    dem = read_dem(path)
    assert dem.origin[:2] == (EAST, NORTH - 60.0)
    assert dem.origin[2] == math.floor(dem.elevation.min() + dem.origin[2])
    assert (dem.dx, dem.dy, dem.x0, dem.y0) == (2.0, 2.0, 1.0, 1.0)
    assert dem.extent == (80.0, 60.0)
    x = dem.x0 + dem.dx * np.arange(40)
    y = dem.y0 + dem.dy * np.arange(30)
    expected = plane(x[None, :], y[:, None]) - dem.origin[2]
    assert np.abs(dem.elevation - expected).max() < 1e-12
    assert "32654" in dem.crs or "UTM zone 54N" in dem.crs


def test_crop_takes_whole_cells_and_coarsening_averages(tmp_path):
    path = write_geotiff(tmp_path / "plane.tif", plane_grid(40, 30, 2.0), 2.0)
    dem = read_dem(path, crop=(EAST + 10.0, NORTH - 50.0, EAST + 50.0, NORTH - 20.0))
    assert dem.elevation.shape == (15, 20)
    assert dem.origin[:2] == (EAST + 10.0, NORTH - 50.0)
    # on cells of 2 m and d0 = 5 m: 2 by 2 cells of 4 m... 20 cells across become 8 of 5 m
    coarse = read_dem(path, crop=(EAST + 10.0, NORTH - 50.0, EAST + 50.0, NORTH - 20.0),
                      d0=5.0)
    assert coarse.elevation.shape == (6, 8) and (coarse.dx, coarse.dy) == (5.0, 5.0)
    # the average of a plane over a cell is its value at the cell's centre, as far as the
    # fine cells tile the coarse ones (5 m over 2 m cells: area-weighted)
    x = coarse.x0 + coarse.dx * np.arange(8) + 10.0
    y = coarse.y0 + coarse.dy * np.arange(6) + 10.0
    expected = plane(x[None, :], y[:, None]) - coarse.origin[2]
    assert np.abs(coarse.elevation - expected).max() < 0.05


def ascii_grid(path, header_kind, cell=2.0):
    z = plane_grid(6, 5, cell)
    z[1, 2] = -9999.0
    if header_kind == "corner":
        header = f"xllcorner {EAST}\nyllcorner {NORTH - 5 * cell}\n"
    else:
        header = f"xllcenter {EAST + cell / 2}\nyllcenter {NORTH - 4.5 * cell}\n"
    rows = "\n".join(" ".join(f"{v:.6f}" for v in row) for row in z)
    path.write_text(f"ncols 6\nnrows 5\n{header}cellsize {cell}\nNODATA_value -9999\n{rows}\n")
    return path


def test_ascii_grid_headers_agree_and_nodata_is_missing(tmp_path):
    corner = read_dem(ascii_grid(tmp_path / "corner.asc", "corner"))
    centre = read_dem(ascii_grid(tmp_path / "centre.asc", "centre"))
    assert corner.origin == centre.origin
    assert corner.origin[:2] == (EAST, NORTH - 10.0)
    np.testing.assert_array_equal(np.isnan(corner.elevation), np.isnan(centre.elevation))
    assert np.nanmax(np.abs(corner.elevation - centre.elevation)) == 0.0
    missing = np.argwhere(np.isnan(corner.elevation))
    assert missing.tolist() == [[3, 2]]  # row 1 from the north of 5 is row 3 from the south
    # GDAL reads an ASCII grid of decimals as 32-bit floats: 800 m to half of 2^-14 m
    x = corner.x0 + corner.dx * np.arange(6)
    y = corner.y0 + corner.dy * np.arange(5)
    expected = plane(x[None, :], y[:, None]) - corner.origin[2]
    ok = ~np.isnan(corner.elevation)
    assert np.abs(corner.elevation - expected)[ok].max() <= 2.0**-15 + 1e-9


def test_height_field_distance_is_the_planes(tmp_path):
    # A plane is bilinear in every cell: its distance and normal exact (1e-12 m) wherever a
    # point lies over the grid's centres; a point over a cell without data has no ground
    x0, y0, dx, dy = 1.0, 1.0, 2.0, 2.0
    xs = x0 + dx * np.arange(12)
    ys = y0 + dy * np.arange(9)
    field = HeightField(plane(xs[None, :], ys[:, None]), x0, y0, dx, dy)
    rng = np.random.default_rng(7)
    points = np.column_stack([rng.uniform(xs[0], xs[-1], 500), rng.uniform(ys[0], ys[-1], 500),
                              rng.uniform(700.0, 830.0, 500)])
    d, n = field.distance(points)
    exact = HalfSpace((0.0, 0.0, plane(0.0, 0.0)), (0.30, 0.12, 1.0))
    d_exact, n_exact = exact.distance(points)
    assert np.abs(d - d_exact).max() < 1e-10
    assert np.abs(n - n_exact).max() < 1e-12
    holed = field.elevation.copy()
    holed[4, 5] = np.nan
    d, n = HeightField(holed, x0, y0, dx, dy).distance(np.array([[x0 + 5.5 * dx, y0 + 4.5 * dy,
                                                                   800.0]]))
    assert d[0] == math.inf and n.tolist() == [[0.0, 0.0, 1.0]]


def terrain_case(path, d0=1.0, **geometry):
    return parse_case({
        "case": {"name": "plane_terrain"},
        "geometry": {"type": "terrain", "dem": str(path), "headroom": 4.0,
                     "release": [{"polygon": [[EAST + 8.0, NORTH - 20.0],
                                              [EAST + 20.0, NORTH - 14.0],
                                              [EAST + 14.0, NORTH - 6.0]], "depth": 2.5}],
                     **geometry},
        "particles": {"d0": d0}, "time": {"end_time": 0.01}})


def test_terrain_band_and_release_against_the_whole_lattice(tmp_path):
    # Every lattice point of the box, walked without the columns: the wall particles are the
    # points with -3 d0 < d <= 0 (to 1e-9 d0), the fluid the points in the polygon with d > 0
    # and z - h <= depth; the same sets, exactly, and each wall particle's normal the plane's
    import shapely
    path = write_geotiff(tmp_path / "plane.tif", plane_grid(16, 12, 2.0), 2.0)
    case = terrain_case(path)
    state, domain = build(case)
    dem = case.terrain_dem()
    field = HeightField(dem.elevation, dem.x0, dem.y0, dem.dx, dem.dy)
    lo, hi = np.array(domain.lower), np.array(domain.upper)
    axes = [(np.arange(math.ceil(l - 0.5 - 1e-9), math.ceil(h - 0.5 - 1e-9)) + 0.5)
            for l, h in zip(lo, hi)]
    points = np.stack([g.ravel() for g in np.meshgrid(*axes, indexing="ij")], axis=1)
    d, normal = field.distance(points)
    h = field.ground(points[:, 0], points[:, 1])[0]
    wall = (d <= 1e-9) & (d > -3.0)
    polygon = shapely.Polygon(dem.to_local(case.geometry.release[0].polygon))
    fluid = (d > 1e-9) & (points[:, 2] - h <= 2.5 + 1e-9) & shapely.contains_xy(
        polygon, points[:, 0], points[:, 1])

    def as_set(p):
        return set(map(tuple, np.round(p * 2).astype(np.int64).tolist()))

    is_fluid = state.kind == Kind.FLUID
    assert as_set(state.position[is_fluid]) == as_set(points[fluid])
    assert as_set(state.position[~is_fluid]) == as_set(points[wall])
    assert np.all(state.kind[~is_fluid] == Kind.WALL_NOSLIP)
    n_plane = np.array([0.30, 0.12, 1.0]) / math.sqrt(1.1044)
    inner = ((state.position[:, 0] > dem.x0) & (state.position[:, 0] < dem.extent[0] - dem.x0)
             & (state.position[:, 1] > dem.y0) & (state.position[:, 1] < dem.extent[1] - dem.y0))
    assert np.abs(state.normal[~is_fluid & inner] - n_plane).max() < 1e-12
    # the release holds its volume: area x depth over d0^3, to the lattice's rounding at
    # its edges (the polygon's perimeter, 40 m, times half a particle times the depth: 20 %)
    volume = polygon.area * 2.5
    assert abs(is_fluid.sum() - volume) < 0.2 * volume
    assert domain.periodic == (False, False, False)
    assert hi[2] == pytest.approx(dem.elevation.max() + 2.5 + 4.0)


def test_terrain_is_data_of_the_case(tmp_path):
    # the DEM's content is part of the case's identity, as a hydrograph's is
    from debrismps.case import data_files
    path = write_geotiff(tmp_path / "plane.tif", plane_grid(16, 12, 2.0), 2.0)
    table = terrain_case(path).model_dump()
    digest = data_files(table)["geometry.dem"]["sha256"]
    write_geotiff(path, plane_grid(16, 12, 2.0) + 1.0, 2.0)
    assert data_files(table)["geometry.dem"]["sha256"] != digest


@pytest.mark.parametrize("change, message", [
    ({"crop": [EAST + 900.0, NORTH - 20.0, EAST + 990.0, NORTH]}, "lies outside the DEM"),
    ({"crop": [EAST + 20.0, NORTH - 20.0, EAST + 10.0, NORTH]}, "west < east"),
    ({"release": [{"polygon": [[EAST, NORTH], [EAST + 5, NORTH]], "depth": 1.0}]},
     "at least 3"),
    ({"release": [{"polygon": [[EAST, NORTH], [EAST + 5, NORTH - 5], [EAST + 5, NORTH],
                               [EAST, NORTH - 5]], "depth": 1.0}]}, "not a simple polygon"),
    ({"release": [{"polygon": [[0, 0], [5, 0], [5, 5]], "depth": 1.0}]},
     "lies outside the terrain"),
    ({"release": []}, "at least one"),
    ({"dem": "/nonexistent/torrent.tif"}, "cannot be read"),
])
def test_bad_terrain_is_refused_with_its_key(tmp_path, change, message):
    path = write_geotiff(tmp_path / "plane.tif", plane_grid(16, 12, 2.0), 2.0)
    with pytest.raises(CaseError, match=message):
        terrain_case(path, **change)


def test_terrain_refuses_a_tilted_gravity(tmp_path):
    path = write_geotiff(tmp_path / "plane.tif", plane_grid(16, 12, 2.0), 2.0)
    base = terrain_case(path).model_dump(exclude_unset=True)
    with pytest.raises(CaseError, match="z-up frame"):
        parse_case({**base, "gravity": {"slope_deg": 10.0}})


def test_a_dem_that_is_not_a_raster(tmp_path):
    path = tmp_path / "notes.tif"
    path.write_text("not a raster")
    with pytest.raises(DemError, match="cannot be read as a raster"):
        read_dem(path)


def block_on_the_plane(tmp_path, west, south, east, north, d0, end_time, columns=16, rows=12,
                       headroom=3.0, **sections):
    """Water (nu = 1e-3 m^2/s) 2 m deep released over the rectangle [west, east] x [south,
    north] (m from the DEM's south-west corner) on the plane's free-slip DEM of ``columns``
    by ``rows`` cells of 2 m."""
    path = write_geotiff(tmp_path / "plane.tif", plane_grid(columns, rows, 2.0), 2.0)
    corners = [[west, south], [east, south], [east, north], [west, north]]
    top = NORTH - rows * 2.0
    return parse_case({
        "case": {"name": "block_on_the_plane"},
        "geometry": {"type": "terrain", "dem": str(path), "headroom": headroom, "wall": "slip",
                     "release": [{"polygon": [[EAST + x, top + y] for x, y in corners],
                                  "depth": 2.0}]},
        "particles": {"d0": d0}, "rheology": {"law": "newtonian", "kinematic_viscosity": 1e-3},
        "time": {"end_time": end_time}, **sections})


def test_a_release_on_a_plane_flows_down_its_fall_line(tmp_path):
    # Water released on the plane of 17.9 degrees (free-slip ground), 0.3 s: the fluid's mean
    # velocity points down the fall line, (0.30, 0.12) in plan, within 2 degrees (measured:
    # 0.2 degrees at 0.5 s; the wall particles carry the plane's normals, and what could turn
    # the flow is the staircase of the lattice under it), and falls, and no particle is lost.
    from debrismps.validation.common import simulation_for
    case = block_on_the_plane(tmp_path, 6, 6, 14, 14, 0.5, 0.3, output={"interval": 0.3})
    sim = simulation_for(case, False)
    released = int(np.count_nonzero(sim.state.kind == Kind.FLUID))
    assert sim.run().status == "completed"
    fluid = sim.state.kind == Kind.FLUID
    assert np.count_nonzero(fluid) == released
    u = sim.state.velocity[fluid].mean(axis=0)
    turn = math.degrees(math.atan2(u[1], u[0]) - math.atan2(0.12, 0.30))
    assert abs(turn) < 2.0 and u[2] < 0.0 and math.hypot(u[0], u[1]) > 0.1


def test_the_shipped_torrent_is_the_scripts(tmp_path):
    # examples/terrain_torrent.tif is what scripts/make_torrent_dem.py writes, value for value
    import importlib.util
    from pathlib import Path
    root = Path(__file__).resolve().parents[1]
    spec = importlib.util.spec_from_file_location("make_torrent_dem",
                                                  root / "scripts" / "make_torrent_dem.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    script.write(tmp_path / "torrent.tif")
    made, shipped = read_dem(tmp_path / "torrent.tif"), read_dem(
        root / "examples" / "terrain_torrent.tif")
    assert made.origin == shipped.origin and made.crs == shipped.crs
    np.testing.assert_array_equal(made.elevation, shipped.elevation)
    # 20 degrees along the channel's axis, 5 on the fan's (the cell-centre differences)
    axis = made.elevation[30]
    slope = -np.degrees(np.arctan(np.diff(axis) / made.dx))
    assert abs(slope[10:60].mean() - 20.0) < 0.05 and abs(slope[150:].mean() - 5.0) < 0.05


def test_the_estimate_counts_what_is_built(tmp_path):
    # the count from the columns' ranges against the particles built: exact on this plane
    from debrismps.case import estimate_particles
    path = write_geotiff(tmp_path / "plane.tif", plane_grid(16, 12, 2.0), 2.0)
    for d0 in (1.0, 0.5):
        case = terrain_case(path, d0=d0)
        assert estimate_particles(case) == len(build(case)[0].kind)


def test_fluid_past_an_edge_is_retired_and_counted_by_edge(tmp_path):
    # A block released against the DEM's east edge on the plane falling east: what crosses
    # it is retired, counted on the east edge in particles' volumes (d0^3) and nowhere else,
    # and the particles in the box plus those counted are those released, on both backends'
    # shared rule (the run does not stop: leaving across is not a leak)
    from debrismps.run import run_case
    case = block_on_the_plane(tmp_path, 27, 8, 32, 14, 0.5, 0.4,
                              output={"interval": 0.4, "snapshots": False})
    released = int(np.count_nonzero(build(case)[0].kind == Kind.FLUID))
    summary = run_case(case, tmp_path / "run", progress=False)
    particles = summary["particles"]
    volumes = {edge: particles[f"volume_out_{edge}_m3"] / 0.125
               for edge in ("west", "east", "south", "north")}
    assert summary["status"] == "completed" and particles["removed_outside"] == 0
    assert volumes["east"] > 10 and volumes["west"] == volumes["south"] == volumes["north"] == 0
    assert particles["fluid"] + sum(volumes.values()) == released
    assert particles["outflow"] == sum(volumes.values())


def write_vector(path, shapes, crs, driver="GeoJSON"):
    import pyogrio
    import shapely
    pyogrio.raw.write(path, shapely.to_wkb(shapes), field_data=[], fields=[], crs=crs,
                      driver=driver, geometry_type="Unknown")
    return path


def test_release_from_a_file_in_another_crs_is_the_same_release(tmp_path):
    # The rectangle of the fall-line test written as a GeoJSON polygon in longitude and
    # latitude (EPSG:4326) and as a shapefile in the DEM's UTM: each read back in the DEM's
    # CRS, the same fluid particles as the corners written in the case (the corners carried
    # there and back to 1e-6 m, the lattice's points 0.25 m from every edge)
    import shapely
    from pyproj import Transformer
    dem = write_geotiff(tmp_path / "plane.tif", plane_grid(16, 12, 2.0), 2.0)
    corners = [[EAST + 6, NORTH - 18], [EAST + 14, NORTH - 18], [EAST + 14, NORTH - 10],
               [EAST + 6, NORTH - 10]]
    to_lonlat = Transformer.from_crs(CRS, "EPSG:4326", always_xy=True)
    lonlat = [to_lonlat.transform(x, y) for x, y in corners]
    files = [write_vector(tmp_path / "release.geojson", np.array([shapely.Polygon(lonlat)]),
                          "EPSG:4326"),
             write_vector(tmp_path / "release.shp", np.array([shapely.Polygon(corners)]), CRS,
                          driver="ESRI Shapefile")]

    def fluid_of(release):
        case = parse_case({"case": {"name": "from_file"},
                           "geometry": {"type": "terrain", "dem": str(dem), "headroom": 3.0,
                                        "release": [{**release, "depth": 2.0}]},
                           "particles": {"d0": 0.5}, "time": {"end_time": 0.01}})
        state = build(case)[0]
        return case, {tuple(p) for p in np.round(state.position[state.kind == Kind.FLUID], 9)}

    _, expected = fluid_of({"polygon": corners})
    for path in files:
        case, fluid = fluid_of({"file": str(path)})
        assert fluid == expected and len(fluid) > 100
        (release,) = case.terrain_releases()
        local = shapely.Polygon(np.array(corners) - case.terrain_dem().origin[:2])
        assert release.polygon.hausdorff_distance(local) < 1e-6


def test_release_files_refused_with_their_reason(tmp_path):
    import shapely
    dem = write_geotiff(tmp_path / "plane.tif", plane_grid(16, 12, 2.0), 2.0)
    point = write_vector(tmp_path / "point.geojson", np.array([shapely.Point(EAST, NORTH)]),
                         CRS)
    two = write_vector(tmp_path / "two.geojson", np.array([shapely.MultiPolygon([
        shapely.box(EAST + 2, NORTH - 8, EAST + 6, NORTH - 4),
        shapely.box(EAST + 20, NORTH - 8, EAST + 24, NORTH - 4)])]), CRS)
    text = tmp_path / "notes.geojson"
    text.write_text("no polygons here")
    base = {"type": "terrain", "dem": str(dem), "headroom": 3.0}
    for release, message in (({"file": str(point)}, "a release area is a polygon"),
                             ({"file": str(text)}, "cannot be read as vector data"),
                             ({"polygon": [[0, 0], [1, 0], [1, 1]], "file": str(two)},
                              "exactly one of polygon"),
                             ({"polygon": [[0, 0], [1, 0], [1, 1]], "layer": "x"}, "layer")):
        with pytest.raises(CaseError, match=message):
            parse_case({"geometry": {**base, "release": [{**release, "depth": 1.0}]},
                        "particles": {"d0": 0.5}, "time": {"end_time": 0.01}})
    case = parse_case({"geometry": {**base, "release": [{"file": str(two), "depth": 1.0}]},
                       "particles": {"d0": 0.5}, "time": {"end_time": 0.01}})
    assert len(case.terrain_releases()) == 2  # a multipolygon's parts, each a release area
    from debrismps.case import data_files
    assert "geometry.release[0].file" in data_files(case.model_dump())


def test_dems_not_in_metres_and_releases_over_holes_are_refused(tmp_path):
    import rasterio
    from affine import Affine
    z = plane_grid(16, 12, 2.0)

    def written(name, crs, west, north, cell, values=z):
        path = tmp_path / name
        with rasterio.open(path, "w", driver="GTiff", height=values.shape[0],
                           width=values.shape[1], count=1, dtype="float64", crs=crs,
                           transform=Affine(cell, 0.0, west, 0.0, -cell, north),
                           nodata=-9999.0) as dst:
            dst.write(values, 1)
        return path

    degrees = written("lonlat.tif", "EPSG:4326", 139.7, 35.7, 1e-4)
    with pytest.raises(DemError, match="in degrees; the solver needs metres"):
        read_dem(degrees)
    mislabelled = written("mislabelled.tif", "EPSG:4326", EAST, NORTH, 2.0)
    with pytest.raises(DemError, match="it holds metres"):
        read_dem(mislabelled)
    feet = written("feet.tif", "EPSG:2229", 6_400_000.0, 1_900_000.0, 2.0)
    with pytest.raises(DemError, match="US survey foot"):
        read_dem(feet)
    holed = z.copy()
    holed[5, 5] = -9999.0  # row 5 from the north: y from 12 to 14 m, x from 10 to 12 m
    path = written("holed.tif", CRS, EAST, NORTH, 2.0, holed)
    with pytest.raises(CaseError, match=r"geometry.release\[0\]: \d+ of the \d+ particle "
                                        r"columns inside it lie over cells of the DEM without"):
        parse_case({
            "geometry": {"type": "terrain", "dem": str(path), "headroom": 3.0,
                         "release": [{"polygon": [[EAST + 6, NORTH - 14], [EAST + 14, NORTH - 14],
                                                  [EAST + 14, NORTH - 8], [EAST + 6, NORTH - 8]],
                                      "depth": 1.0}]},
            "particles": {"d0": 0.5}, "time": {"end_time": 0.1}})
