"""Hazard maps: each map against particles placed by hand, the peaks and the arrival over
samples (and the same state sampled twice), the runout against its geometry, the GeoTIFFs'
georeference read back, and a terrain run's maps and summary."""

import math

import numpy as np
import pytest

from debrismps.analysis.hazard_maps import HazardMaps, MapGrid
from debrismps.geometry import build
from debrismps.kinds import Kind


def column(x, y, n, d0, z0=0.0):
    """n particles stacked at (x, y)."""
    return np.column_stack([np.full(n, x), np.full(n, y), z0 + d0 * np.arange(n)])


def test_each_map_of_particles_placed_by_hand():
    # cells of 2 m on a terrain 8 m by 6 m, d0 = 0.5 m (a particle 0.125 m^3: 1/32 m per cell)
    grid = MapGrid.over((8.0, 6.0), 2.0)
    assert (grid.nx, grid.ny, grid.cell_x, grid.cell_y) == (4, 3, 2.0, 2.0)
    maps = HazardMaps(grid, d0=0.5, density=1800.0, threshold=3 / 32)
    # cell (i=1, j=0): 4 particles at (3, 4, 0) m/s and 0; cell (i=3, j=2): 2 at (0, 0, -2)
    position = np.vstack([column(3.0, 1.0, 4, 0.5), column(7.5, 5.5, 2, 0.5)])
    velocity = np.zeros((6, 3))
    velocity[:2] = (3.0, 4.0, 0.0)
    velocity[4:] = (0.0, 0.0, -2.0)
    maps.sample(1.5, position, velocity)
    m = maps.maps
    assert m["peak_depth"][0, 1] == 4 / 32 and m["peak_depth"][2, 3] == 2 / 32
    assert m["peak_depth"].sum() == 6 / 32
    assert m["peak_speed"][0, 1] == pytest.approx(2.5)  # |mean velocity| = |(1.5, 2, 0)|
    assert m["peak_speed"][2, 3] == pytest.approx(2.0)
    assert m["peak_pressure"][0, 1] == pytest.approx(1.8 * 6.25)  # kPa
    assert m["arrival_time"][0, 1] == 1.5 and np.isnan(m["arrival_time"][2, 3])
    np.testing.assert_array_equal(m["deposit_depth"], m["peak_depth"])
    # a later, thinner and faster state: peaks kept, deposit the last, arrival the first
    before = {k: v.copy() for k, v in m.items()}
    velocity[:4] = (6.0, 8.0, 0.0)
    maps.sample(2.0, position[:3], velocity[:3])
    m = maps.maps
    assert m["peak_depth"][0, 1] == 4 / 32 and m["deposit_depth"][0, 1] == 3 / 32
    assert m["peak_speed"][0, 1] == pytest.approx(10.0) and m["arrival_time"][0, 1] == 1.5
    assert m["deposit_depth"][2, 3] == 0.0 and m["peak_depth"][2, 3] == 2 / 32
    # the same state sampled again changes nothing (a resumed run replays its samples)
    again = {k: v.copy() for k, v in m.items()}
    maps.sample(2.0, position[:3], velocity[:3])
    for name in m:
        np.testing.assert_array_equal(m[name], again[name])
    assert not np.array_equal(before["peak_speed"], m["peak_speed"])
    # outside the grid nothing counts
    maps.sample(3.0, np.array([[-0.1, 1.0, 0.0], [8.0, 1.0, 0.0]]), np.ones((2, 3)))
    assert maps.maps["deposit_depth"].sum() == 0.0


def test_runout_and_travel_angle():
    # a release over the south-west cells on ground falling 0.1 per m to the east; a reached
    # cell 14 m east of the release's edge: its distance, the drop from the release's highest
    # ground (the cell centre at x = 1 m) and the angle atan(drop / length)
    from debrismps.geometry.terrain import Release
    import shapely
    grid = MapGrid.over((20.0, 4.0), 2.0)
    maps = HazardMaps(grid, d0=1.0, density=1000.0, threshold=0.2)
    release = Release(shapely.box(0.0, 0.0, 4.0, 4.0), 1.0)
    maps.sample(0.0, np.array([[1.0, 1.0, 0.0], [3.0, 3.0, 0.0]]), np.zeros((2, 3)))
    maps.sample(5.0, np.array([[19.0, 1.0, 0.0]]), np.zeros((1, 3)))
    runout = maps.runout(lambda x, y: 10.0 - 0.1 * x, [release])
    assert runout["point_local_m"] == [19.0, 1.0]
    assert runout["distance_from_release_m"] == pytest.approx(15.0)
    assert runout["drop_m"] == pytest.approx(1.8) and runout["length_m"] == pytest.approx(18.0)
    assert runout["travel_angle_deg"] == pytest.approx(math.degrees(math.atan(0.1)))
    empty = HazardMaps(grid, d0=1.0, density=1000.0, threshold=0.2)
    assert empty.runout(lambda x, y: 0.0 * x, [release]) is None


def test_geotiff_georeference_read_back(tmp_path):
    # a value in the cell whose centre is at (E, N) reads back at (E, N) in the DEM's CRS
    import rasterio
    from debrismps.io.maps import write_geotiff
    values = np.arange(12.0).reshape(3, 4)  # rows from the south
    write_geotiff(tmp_path / "m.tif", values, 512_300.0, 3_901_200.0, 2.0, 3.0, "EPSG:32654")
    with rasterio.open(tmp_path / "m.tif") as src:
        assert src.crs.to_epsg() == 32654
        assert src.bounds == (512_300.0, 3_901_200.0, 512_308.0, 3_901_209.0)
        band = src.read(1)
        for j in range(3):
            for i in range(4):
                row, col = src.index(512_300.0 + 2.0 * i + 1.0, 3_901_200.0 + 3.0 * j + 1.5)
                assert band[row, col] == values[j, i]
    assert not (tmp_path / "m.tif.partial").exists()


def test_a_terrain_run_writes_its_maps(tmp_path):
    # the block of test_terrain's edge test: five maps and the terrain on the DEM's CRS, the
    # summary's peaks equal to the files', and the depth at t = 0 the release's
    import rasterio
    from test_terrain import CRS, block_on_the_plane
    from debrismps.run import run_case
    case = block_on_the_plane(tmp_path, 27, 8, 32, 14, 0.5, 0.2,
                              output={"interval": 0.2, "snapshots": False})
    summary = run_case(case, tmp_path / "run", progress=False)
    maps = summary["maps"]
    directory = tmp_path / "run" / "maps"
    for name, file in maps["files"].items():
        with rasterio.open(directory / file) as src:
            assert src.crs.to_string() == CRS
            if name == "peak_depth":
                assert float(np.nanmax(src.read(1))) == pytest.approx(maps["peak_depth_m"],
                                                                      rel=1e-6)
    # cells of the DEM's 2 m (not under 2 d0 = 1 m); the release, 2 m deep measured
    # vertically, holds 2 m^3 of fluid per m^2 of plan (to one particle in a cell, 1/16 m)
    # wherever it covers a whole cell
    assert maps["cell_m"] == [2.0, 2.0]
    assert maps["peak_depth_m"] == pytest.approx(2.0, abs=0.0625 + 1e-9)
    assert maps["runout"] is not None and maps["threshold_m"] == pytest.approx(0.0625)
    assert (tmp_path / "run" / "maps.png").exists()
    # each map on the DEM's own grid here (cells of 2 m from its corner), and the deposit's
    # volume the fluid's left in the box, to round-off; with what left by the edges, the
    # release's
    from affine import Affine
    from test_terrain import EAST, NORTH
    for file in maps["files"].values():
        with rasterio.open(directory / file) as src:
            assert src.transform == Affine(2.0, 0.0, EAST, 0.0, -2.0, NORTH)
    with rasterio.open(directory / maps["files"]["deposit_depth"]) as src:
        deposit = float(src.read(1).astype(np.float64).sum()) * 4.0
    left = summary["particles"]["fluid"] * 0.125
    assert deposit == pytest.approx(left, rel=1e-6)
    out = sum(summary["particles"][f"volume_out_{e}_m3"] for e in ("west", "east", "south",
                                                                      "north"))
    assert left + out == pytest.approx(
        np.count_nonzero(build(case)[0].kind == Kind.FLUID) * 0.125)


def test_map_settings_need_a_terrain():
    from debrismps.case import CaseError, parse_case
    with pytest.raises(CaseError, match="output.map_cell: hazard maps are drawn over a terrain"):
        parse_case({"geometry": {"type": "slope_layer", "length": 0.03, "width": 0.03,
                                 "depth": 0.01}, "particles": {"d0": 0.005},
                    "time": {"end_time": 0.1}, "output": {"map_cell": 2.0}})


def test_a_resumed_terrain_run_has_the_maps_and_edges_of_the_whole(tmp_path, monkeypatch):
    # Stopped (Ctrl-C) at step 40 of the block leaving by the east edge and resumed: every
    # map, value for value, and the edges' volumes are those of the run never stopped (the
    # maps resume from maps/accumulated.npz, the edges' counts from the checkpoint)
    import rasterio
    from test_restart import signal_when
    from test_terrain import block_on_the_plane
    from debrismps.cpu.stepper import ExplicitMPS
    from debrismps.run import run_case

    def case():
        return block_on_the_plane(tmp_path, 27, 8, 32, 14, 0.5, 0.3,
                                  output={"interval": 0.05, "checkpoint_interval": 0.05,
                                          "snapshots": False})

    whole = run_case(case(), tmp_path / "whole", progress=False, figures=False)
    with monkeypatch.context() as m:
        signal_when(m, ExplicitMPS, "step", lambda stepper: stepper.counters.steps == 40)
        cut = run_case(case(), tmp_path / "cut", progress=False, figures=False)
    assert cut["status"] == "interrupted" and 40 <= cut["steps"] < whole["steps"]
    resumed = run_case(case(), tmp_path / "cut", progress=False, figures=False, resume=True)
    assert resumed["status"] == "completed" and resumed["steps"] == whole["steps"]
    for edge in ("west", "east", "south", "north"):
        key = f"volume_out_{edge}_m3"
        assert resumed["particles"][key] == whole["particles"][key]
    assert whole["particles"]["volume_out_east_m3"] > 0
    for file in whole["maps"]["files"].values():
        with rasterio.open(tmp_path / "whole" / "maps" / file) as a, \
                rasterio.open(tmp_path / "cut" / "maps" / file) as b:
            np.testing.assert_array_equal(a.read(1), b.read(1))
    assert resumed["maps"] == whole["maps"]
