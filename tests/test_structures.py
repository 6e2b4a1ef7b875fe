"""Structures (``[[structures]]``, ``geometry.structures``): their particles, their surfaces,
how they meet the geometry's walls, and the input refused."""

from __future__ import annotations

import numpy as np
import pytest

from debrismps.case import CaseError, parse_case
from debrismps.geometry import build, wall_names
from debrismps.kinds import Kind

D0 = 0.01


def tank_case(structures, **geometry):
    return parse_case({
        "geometry": {"type": "tank", "length": 0.3, "width": 0.12, "height": 0.2,
                     "fluid_depth": 0.1, **geometry},
        "particles": {"d0": D0}, "time": {"end_time": 0.01}, "structures": structures})


def flume_case(structures, **extra):
    return parse_case({
        "geometry": {"type": "flume", "length": 0.6, "width": 0.07, "side_wall_height": 0.12,
                     "initial_depth": 0.05},
        "inflow": {"velocity": 1.0, "depth": 0.05}, "gravity": {"slope_deg": 15.0},
        "particles": {"d0": D0}, "time": {"end_time": 0.01}, "structures": structures,
        **extra})


def box_mesh(path, size, yaw_deg, centre):
    import trimesh
    mesh = trimesh.creation.box(extents=size)
    mesh.apply_transform(trimesh.transformations.rotation_matrix(np.radians(yaw_deg),
                                                                 (0, 0, 1)))
    mesh.apply_translation(centre)
    mesh.export(path)
    return path


def structure_particles(case, state):
    first = len(wall_names(case)) - len(case.structures)
    return state.wall >= first


def test_a_check_dam_stands_on_the_bed_between_the_side_walls():
    """A dam across a flume: its particles fill the lattice points of its section inside the
    flume (x in [0.3, 0.33], every y, z from 0 to the crest 0.06), its upstream face stands
    for exactly the wetted face h W, the fluid it displaced is gone, and the bed under it
    stands for none of the bed."""
    dam = {"name": "dam", "shape": "check_dam", "x": 0.3, "thickness": 0.03, "height": 0.06}
    case = flume_case([dam])
    state, _ = build(case)
    assert wall_names(case)[-1] == "dam"
    mine = structure_particles(case, state)
    position = state.position[mine]
    # inside the flume (0 < y < W, z > 0) the dam holds every lattice point of its box
    inner = (position[:, 1] > 0) & (position[:, 1] < 0.07) & (position[:, 2] > 0)
    assert np.count_nonzero(inner) == 3 * 7 * 6
    face = mine & (state.normal[:, 0] == -1.0)
    assert np.isclose(state.wall_area[face].sum(), 0.06 * 0.07, rtol=1e-12)
    fluid = state.position[state.kind == Kind.FLUID]
    assert not np.any((fluid[:, 0] > 0.3) & (fluid[:, 0] < 0.33))
    bed_under = (state.wall == 0) & (state.position[:, 0] > 0.3) & (state.position[:, 0] < 0.33)
    assert np.count_nonzero(bed_under) > 0 and not np.any(state.wall_area[bed_under] > 0)
    bed = (state.wall == 0) & (state.wall_area > 0)
    plain, _ = build(flume_case([]))
    plain_bed = plain.wall_area[plain.wall == 0].sum()
    assert np.isclose(state.wall_area[bed].sum(), plain_bed - 0.03 * 0.07, rtol=1e-12)


def test_a_slit_dam_leaves_its_slits_open():
    """Two slits 2 cm wide across W = 0.07 m: three piers 1 cm wide; no dam particle in a
    slit, every lattice point of a pier inside the flume a dam particle."""
    dam = {"name": "slit_dam", "shape": "check_dam", "x": 0.3, "thickness": 0.02,
           "height": 0.06, "slits": 2, "slit_width": 0.02}
    case = flume_case([dam])
    state, _ = build(case)
    position = state.position[structure_particles(case, state)]
    y = position[(position[:, 2] > 0), 1]
    slit = ((y > 0.01) & (y < 0.03)) | ((y > 0.04) & (y < 0.06))
    assert not np.any(slit)
    inner = (y > 0) & (y < 0.07)
    assert np.count_nonzero(inner) == 2 * 3 * 6  # 2 along x, 3 piers of one column, 6 high
    with pytest.raises(CaseError, match="leave piers"):
        flume_case([{**dam, "slits": 3}])


def test_a_mesh_is_the_box_it_describes(tmp_path):
    """A box turned 30 degrees about z, as a mesh (trimesh) and as the built-in box: the
    same particles, kinds and areas, and the same normals to 1e-6 (an STL holds its corners
    in single precision: its faces' normals are the box's to about 1e-7)."""
    centre, size, yaw = (0.15, 0.06, 0.08), (0.05, 0.03, 0.06), 30.0
    mesh = box_mesh(tmp_path / "block.stl", size, yaw, centre)
    built = {}
    for name, table in (("box", {"shape": "box", "centre": centre, "size": size, "yaw": yaw}),
                        ("mesh", {"shape": "mesh", "file": str(mesh)})):
        case = tank_case([{"name": "block", **table}])
        state, _ = build(case)
        order = np.lexsort(state.position.T)
        built[name] = state, order
    (a, i), (b, j) = built["box"], built["mesh"]
    assert a.size == b.size
    np.testing.assert_array_equal(a.position[i], b.position[j])
    np.testing.assert_array_equal(a.kind[i], b.kind[j])
    np.testing.assert_array_equal(a.wall[i], b.wall[j])
    np.testing.assert_allclose(a.normal[i], b.normal[j], atol=1e-6)
    np.testing.assert_allclose(a.wall_area[i], b.wall_area[j], atol=1e-15)


def test_baffles_and_the_shipped_mesh_dam(tmp_path):
    """Three baffles: three blocks of particles with open gaps between them; the shipped
    gravity dam (examples/gravity_dam.stl) placed in a flume: its upstream face and crest
    stand for their wetted area less the edge between them, (0.08 + 0.02 - d0) m times W (a
    point on the edge, as far behind either face, stands for d0^2 of one of them), its
    sloping face's normals are the slope's."""
    baffles = {"name": "baffles", "shape": "baffles", "x": 0.3, "count": 3,
               "size": [0.02, 0.01, 0.04]}
    case = flume_case([baffles])
    state, _ = build(case)
    y = state.position[structure_particles(case, state), 1]
    assert set(np.round(np.unique(y) / D0 - 0.5).astype(int)) == {1, 3, 5}
    from importlib.resources import files
    stl = files("debrismps") / "examples" / "gravity_dam.stl"
    dam = {"name": "dam", "shape": "mesh", "file": str(stl), "translation": [0.3, 0.0, 0.0]}
    case = flume_case([dam])
    state, _ = build(case)
    mine = structure_particles(case, state)
    face = mine & (np.isclose(state.normal[:, 0], -1.0) | np.isclose(state.normal[:, 2], 1.0))
    assert np.isclose(state.wall_area[face & (state.position[:, 2] > 0)].sum(),
                      (0.08 + 0.02 - D0) * 0.07, rtol=1e-12)
    slope = np.array([2.0, 0.0, 1.0]) / np.sqrt(5.0)  # the face from (0.06, 0) to (0.02, 0.08)
    sloping = mine & (np.abs(state.normal @ slope - 1.0) < 1e-9)
    assert np.count_nonzero(sloping) > 10


def test_the_surface_model_takes_a_unions_parts():
    """With wall_model = "surface" a slit dam is its piers, each a box of the dam's wall."""
    from debrismps.backends.assemble import build_surfaces
    from debrismps.geometry import wall_shapes
    dam = {"name": "slit_dam", "shape": "check_dam", "x": 0.3, "thickness": 0.02,
           "height": 0.06, "slits": 2, "slit_width": 0.02}
    case = flume_case([dam], numerics={"wall_model": "surface"})
    surfaces = build_surfaces(case, wall_shapes(case))
    assert surfaces.walls == (0, 1, 2, 3, 3, 3)


@pytest.mark.parametrize("change, message", [
    ({"file": "missing.stl"}, "structure 'm': the mesh .* does not exist"),
    ({"scale": 0.0}, "structure 'm': scale = 0.0 must be positive"),
    ({"scale": [1.0, -1.0, 1.0]}, "structure 'm': scale = .* must be positive"),
    ({"translation": [5.0, 0.0, 0.0]}, "structure 'm' spans .* outside the geometry's"),
    ({"translation": [-0.3, 0.0, 0.0]}, "upstream of the inflow plane"),
    ({"name": "bed"}, "the name 'bed' is taken"),
    ({"gauge": 0.2}, "gauge = 0.2 m is not one of measurements.gauges"),
])
def test_bad_structures_are_refused_naming_them(tmp_path, change, message):
    mesh = box_mesh(tmp_path / "block.stl", (0.03, 0.1, 0.05), 0.0, (0.3, 0.035, 0.0))
    table = {"name": "m", "shape": "mesh", "file": str(mesh), **change}
    if "file" in change:
        table["file"] = str(tmp_path / change["file"])
    with pytest.raises(CaseError, match=message):
        flume_case([table])


def test_open_and_thin_meshes_are_refused(tmp_path):
    import trimesh
    open_box = trimesh.creation.box(extents=(0.03, 0.1, 0.05))
    open_box.update_faces(np.arange(len(open_box.faces)) != 0)
    open_box.apply_translation((0.3, 0.035, 0.02))
    open_box.export(tmp_path / "open.stl")
    thin = box_mesh(tmp_path / "thin.stl", (0.004, 0.1, 0.05), 20.0, (0.3, 0.035, 0.02))
    for path, message in ((tmp_path / "open.stl", r"is open: 3 edges belong to one face only "
                                                   r"\(holes at \("),
                          (thin, r"the mesh is 0.004 m thick at .* thinner than one particle")):
        with pytest.raises(CaseError, match=f"structure 'm': .*{message}"):
            flume_case([{"name": "m", "shape": "mesh", "file": str(path)}])
    with pytest.raises(CaseError, match="spans the width of a flume or a tank"):
        parse_case({"geometry": {"type": "walls", "lower": [0, 0, 0], "upper": [0.2, 0.2, 0.2],
                                 "fluid_lower": [0, 0, 0], "fluid_upper": [0.1, 0.1, 0.1],
                                 "walls": [{"name": "bed", "shape": "plane",
                                            "point": [0, 0, 0], "normal": [0, 0, 1]}]},
                    "particles": {"d0": D0}, "time": {"end_time": 0.01},
                    "structures": [{"name": "dam", "shape": "check_dam", "x": 0.1,
                                    "thickness": 0.02, "height": 0.05}]})


def test_a_mesh_structure_is_part_of_the_runs_identity(tmp_path):
    from debrismps.case import data_files, read_case_table
    mesh = box_mesh(tmp_path / "block.stl", (0.03, 0.1, 0.05), 0.0, (0.3, 0.035, 0.0))
    case_file = tmp_path / "case.toml"
    case_file.write_text('[geometry]\ntype = "tank"\nlength = 0.5\nwidth = 0.07\nheight = 0.1\n'
                         'fluid_depth = 0.05\n[particles]\nd0 = 0.01\n[time]\nend_time = 0.1\n'
                         '[[structures]]\nname = "m"\nshape = "mesh"\nfile = "block.stl"\n')
    table = read_case_table(case_file)
    files = data_files(table)
    assert files["structures[0].file"]["path"] == str(mesh.resolve())
    assert len(files["structures[0].file"]["sha256"]) == 64


def test_the_impact_coefficient_divides_by_the_approaching_flow():
    """Rows made to measure: the gauge wets at 0.5 s (2 cm at 2 m/s) and sees the reflected
    wave at 1.5 s (0.5 m/s); the force rises at 0.7 s to a peak of 20 N at 1.0 s and holds
    15 N from 1.2 s. The approach is [0.7, 1.49] s, the load rho v^2 h W = 5.6 N, alpha 20/5.6
    at the peak and 15/5.6 over the last quarter, Fr = 2 / sqrt(g 0.02)."""
    from debrismps.analysis.impact import impact_coefficient
    t = np.round(np.arange(0.0, 2.0 + 1e-9, 0.01), 10)
    depth = np.where(t >= 0.5, 0.02, 0.0)
    velocity = np.where(t < 0.5, np.nan, np.where(t < 1.5, 2.0, 0.5))
    force = np.where(t < 0.7, 0.0, np.where(t < 1.2, 10.0, 15.0))
    force[np.isclose(t, 1.0)] = 20.0
    force[0] = np.nan  # the first row holds no sample
    forces = {"t": t.tolist(), "dam_Fx": force.tolist()}
    gauges = {"t": np.repeat(t, 2).tolist(), "x": [1.0, 1.2] * len(t),
              "depth": np.repeat(depth, 2).tolist(),
              "mean_velocity": np.repeat(velocity, 2).tolist()}
    rows, summary = impact_coefficient(forces, gauges, "dam", 1.2, 1000.0, 9.81, 0.07, 0.005)
    assert summary["approach_window_s"] == pytest.approx([0.7, 1.49])
    assert summary["approach_depth_m"] == pytest.approx(0.02)
    assert summary["approach_velocity_m_s"] == pytest.approx(2.0)
    load = 1000.0 * 4.0 * 0.02 * 0.07
    assert summary["dynamic_load_N"] == pytest.approx(load)
    assert summary["peak_force_N"] == 20.0 and summary["peak_time_s"] == pytest.approx(1.0)
    assert summary["peak_alpha"] == pytest.approx(20.0 / load)
    assert summary["quasi_steady_alpha"] == pytest.approx(15.0 / load)
    assert summary["froude"] == pytest.approx(2.0 / np.sqrt(9.81 * 0.02))
    np.testing.assert_allclose(rows["alpha"][1:], force[1:] / load)
    dry = {**gauges, "depth": [0.0] * len(gauges["t"])}
    assert "message" in impact_coefficient(forces, dry, "dam", 1.2, 1000.0, 9.81, 0.07,
                                           0.005)[1]


def test_a_run_directory_gets_impact_csv_from_its_forces_and_gauges(tmp_path):
    """``run.impacts``: from a run's forces.csv and gauges.csv, the structure's alpha(t) in
    impact.csv and its coefficients in the summary, with the flume's W and rho."""
    from debrismps.io.timeseries import TimeSeriesWriter, read_timeseries
    from debrismps.run import impacts
    dam = {"name": "dam", "shape": "check_dam", "x": 0.4, "thickness": 0.02, "height": 0.05,
           "gauge": 0.2}
    case = flume_case([dam], output={"wall_forces": True},
                      measurements={"gauges": [0.2]})
    forces = TimeSeriesWriter(tmp_path / "forces.csv", ["t", "samples", "dam_Fx"])
    gauges = TimeSeriesWriter(tmp_path / "gauges.csv", ["t", "x", "depth", "mean_velocity"])
    for k in range(11):
        t = 0.1 * k
        forces.append({"t": t, "samples": 5, "dam_Fx": 2.0 if k >= 3 else 0.0})
        gauges.append({"t": t, "x": 0.2, "depth": 0.03, "mean_velocity": 1.0})
    forces.close()
    gauges.close()
    report = impacts(case, tmp_path)["impact"]["structures"]["dam"]
    load = 1000.0 * 1.0 * 0.03 * 0.07
    assert report["width_m"] == pytest.approx(0.07)
    assert report["quasi_steady_alpha"] == pytest.approx(2.0 / load)
    rows = read_timeseries(tmp_path / "impact.csv")
    np.testing.assert_allclose(rows["dam_alpha"], np.array(rows["dam_Fx"]) / load, rtol=1e-8)


def test_a_meshs_grid_is_exact_over_its_faces_and_near_at_its_edges():
    """The step's grid of a mesh (``GRID``: trilinear between nodes d0/2 apart): a box
    turned 30 degrees about z and 20 about x, in double precision. Where a point's grid cell
    lies wholly in front of or behind one face (the distance linear there) the grid is the
    exact distance and normal to 1e-12; within 2 d0 of the surface anywhere, the distance is
    within d0/4 of the exact one (the cells that straddle an edge or the medial plane)."""
    import trimesh
    from debrismps.geometry.shapes import Mesh, shape_table
    from debrismps.physics.wall_surface import surface_distances
    turn = trimesh.transformations.euler_matrix(np.radians(20), 0.0, np.radians(30), "sxyz")
    box = trimesh.creation.box(extents=(0.12, 0.08, 0.04), transform=turn)
    solid = Mesh(box, 0.5 * D0, 5 * D0)
    table = shape_table([solid])
    rng = np.random.default_rng(4)
    # over the middle of a big face (normal: the box's third axis), within 1.5 d0 of it
    u, v = rng.uniform(-0.03, 0.03, 300), rng.uniform(-0.015, 0.015, 300)
    w = 0.02 + rng.uniform(-1.5 * D0, 1.5 * D0, 300)
    points = np.column_stack([u, v, w]) @ turn[:3, :3].T
    d, n = surface_distances(*table, points)
    exact_d, exact_n = solid.distance(points)
    assert np.abs(d - exact_d).max() < 1e-12
    assert np.abs(n - exact_n).max() < 1e-12
    near = box.sample(400) + rng.uniform(-2 * D0, 2 * D0, (400, 3))
    assert np.abs(surface_distances(*table, near)[0] - solid.distance(near)[0]).max() \
        < 0.25 * D0


def test_a_bad_structure_exits_2_from_the_command_line(tmp_path, capsys):
    from debrismps.cli import main
    case_file = tmp_path / "case.toml"
    case_file.write_text('[geometry]\ntype = "tank"\nlength = 0.5\nwidth = 0.07\nheight = 0.1\n'
                         'fluid_depth = 0.05\n[particles]\nd0 = 0.01\n[time]\nend_time = 0.1\n'
                         '[[structures]]\nname = "dam"\nshape = "mesh"\nfile = "gone.stl"\n')
    code = main(["run", str(case_file), "--out", str(tmp_path / "run")])
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err
    assert "structure 'dam': the mesh" in err and "gone.stl" in err


def test_the_force_on_a_structure_is_minus_the_momentum_it_gives_the_fluid():
    """Action and reaction: one fluid particle, no gravity, 0.7 d0 from the first layer of a
    box structure and moving at it at 1 m/s, far from every other wall: its number density is
    far below n0, so its pressure is 0, and in one step only the structure's viscous (no-slip)
    and collision terms change its velocity. The structure's force over that step is
    -m (u_after - u_before) / dt, to round-off."""
    from debrismps.analysis.wall_loads import WallLoads
    from debrismps.backends import make_stepper
    case = parse_case({
        "geometry": {"type": "walls", "lower": [0.0, 0.0, -0.04], "upper": [0.3, 0.12, 0.4],
                     "fluid_lower": [0.17, 0.05, 0.2], "fluid_upper": [0.18, 0.06, 0.21],
                     "walls": [{"name": "bed", "shape": "plane", "point": [0, 0, 0],
                                "normal": [0, 0, 1]}]},
        "structures": [{"name": "block", "shape": "box", "centre": [0.2, 0.06, 0.2],
                        "size": [0.03, 0.1, 0.1]}],
        "particles": {"d0": D0}, "gravity": {"magnitude": 0.0},
        "rheology": {"law": "newtonian", "kinematic_viscosity": 1e-2},
        "numerics": {"sound_speed": 10.0}, "time": {"end_time": 0.01}})
    stepper = make_stepper(case)
    state = stepper.state
    fluid = np.flatnonzero(state.kind == Kind.FLUID)
    assert len(fluid) == 1
    state.position[fluid, 0] += 0.003  # 0.7 d0 from the face's particles at x = 0.185 m
    state.velocity[fluid] = (1.0, 0.0, 0.0)
    loads = WallLoads.attached_to(stepper)
    before = state.velocity[fluid].copy()
    dt = stepper.step()
    samples, mean = loads.take()
    change = stepper.state.velocity[stepper.state.kind == Kind.FLUID] - before
    mass = case.fluid.density * D0**3
    block = loads.names.index("block")
    assert samples == 1 and stepper.counters.collisions > 0
    expected = -mass * change[0] / dt
    assert abs(expected[0]) > 1e-3  # the block takes momentum from the particle
    np.testing.assert_allclose(mean[block, :3], expected, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(mean[loads.names.index("bed"), :3], 0.0, atol=1e-15)
