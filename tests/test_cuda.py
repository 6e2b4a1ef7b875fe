"""The CUDA backend against the CPU one, on tiny cases.

By default (tests/conftest.py) the kernels run on numba's CUDA simulator, which runs each
thread as Python: a few hundred particles and a few steps only. On a machine with a GPU,
``NUMBA_ENABLE_CUDASIM=0 pytest tests/test_cuda.py`` runs the same checks on the device.
"""

import dataclasses
import math
import sys

import numpy as np
import pytest

from debrismps.bench import dam_break_raw
from debrismps.case import load_case, parse_case
from debrismps.cuda.device import SIMULATED, device_status

usable, where = device_status()
pytestmark = pytest.mark.skipif(not usable, reason=f"no CUDA device nor simulator: {where}")

if usable:
    from numba import cuda

    from debrismps.cuda import CudaExplicitMPS
    from debrismps.cuda.neighbours import DeviceNeighbourList
    from debrismps.io.checkpoint import checkpoint_data, restore
    from debrismps.cuda.scan import Scan
    from debrismps.cuda.sort import CountingSort
    from debrismps.kinds import Kind
    from debrismps.neighbours import NeighbourList
    from debrismps.backends.assemble import assemble
    from debrismps.backends import BACKENDS, make_stepper
    from debrismps.domain import Domain
    from debrismps.solver.simulation import Simulation
    from debrismps.physics.wall_surface import BOX
    from debrismps.state import ParticleState

# The device sums each particle's neighbours with the CPU's per-particle functions, so the
# two differ only where the compilers round differently (the CPU's vectorised loops add in
# four partial sums, the GPU adds one pair at a time; fused multiply-add on the GPU; the scale
# factors computed on the host): about 1e-16 relative per operation. Over a few steps such
# differences grow by the step's sensitivity, far from 1e-10; a wrong index, pair or sign
# shows at 1e-3 or more.
RELATIVE = 1e-10


@pytest.fixture(autouse=True, scope="module")
def quick_thread_switches():
    """The simulator runs each block's 128 threads as Python threads, started one by one and
    polled by the launching thread at every barrier; a thread that wants the interpreter's
    lock waits up to the switch interval (5 ms by default) for the running one to let go,
    and a scan's barriers hand the lock over most. With 1 ms the very same kernels run, to
    the same results, in about two thirds of the time (a scan in half). Restored after this
    module; nothing changes on a GPU."""
    if not SIMULATED:
        yield
        return
    interval = sys.getswitchinterval()
    sys.setswitchinterval(0.001)
    yield
    sys.setswitchinterval(interval)


def trimmed_parts(case, margin: float = 1.0):
    """``assemble(case)`` in a box cut to its particles and ``margin`` d0 on each side along
    the non-periodic axes (never beyond the case's box).

    A case's box leaves the flow room to move into over a run: up to four empty d0 past the
    walls, and room for a free surface to rise (21 d0 above the tiny dam break's bed). Every
    build of the list sorts all the cells of the box (the reorder's keys, 2 cells + 1, then
    the cells), each sort a scan whose barriers cost the simulator about half a second per
    block of 128 cells: in the case's box most of these tests' time (the tiny flume's 2016
    cells, 224 in the cut box). In the tests' few steps no particle moves a tenth of d0, so
    the cut box holds every particle the case's box holds (the CPU gives the same state in
    either box, to 1e-10), and the CPU and the device step the same cut box: every kind of
    particle, every wall and every pass run as in the case's box."""
    parts = assemble(case)
    d0 = parts.kernel.d0
    position, box = parts.state.position, parts.domain
    lower = tuple(box.lower[a] if box.periodic[a]
                  else max(box.lower[a], float(position[:, a].min()) - margin * d0)
                  for a in range(3))
    upper = tuple(box.upper[a] if box.periodic[a]
                  else min(box.upper[a], float(position[:, a].max()) + margin * d0)
                  for a in range(3))
    return dataclasses.replace(parts, domain=Domain(lower, upper, box.periodic))


def cpu_stepper(case):
    """The CPU stepper of ``case`` in the cut box (``trimmed_parts``)."""
    return BACKENDS["cpu"](trimmed_parts(case))


def tiny_dam_break(law: str):
    """A dam break periodic across, 6 particles wide (the fewest a periodic axis allows), a
    column 3 long and 4 high in a tank 8 long and 5 high: 504 particles, four of the
    simulator's blocks of 128 threads (a column and a tank one higher, 558 particles, took a
    fifth block in every kernel): the same column beside the same no-slip walls."""
    d0 = 0.025
    raw = dam_break_raw(d0, law)
    raw["geometry"].update(length=8 * d0, width=6 * d0, height=5 * d0, column_length=3 * d0,
                           column_height=4 * d0, periodic_y=True)
    return parse_case(raw)


def tiny_slope_layer(**changes):
    """The Tsubaki uniform-flow case (periodic in x and y) in a box of 6 x 6 x 4 particles,
    on a bed of 3 layers: 252 particles."""
    from importlib import resources
    path = resources.files("debrismps").joinpath("examples", "uniform_tsubaki.toml")
    with resources.as_file(path) as file:
        return load_case(file, {"geometry.length": 0.03, "geometry.width": 0.03,
                                "geometry.depth": 0.02, **changes})


def by_id(state):
    order = np.argsort(state.id)
    return {name: np.asarray(getattr(state, name))[order]
            for name in ("id", "position", "velocity", "pressure", "number_density")}


def assert_same_state(cpu, gpu):
    a, b = by_id(cpu.state), by_id(gpu.state)
    np.testing.assert_array_equal(a["id"], b["id"])
    # p = rho c^2 (n - n0)/n0 turns the round-off of n (1e-16 relative) into rho c^2 1e-16:
    # at rest, where p itself is that small, only that scale is meaningful.
    bulk_modulus = cpu.model.density * cpu.model.sound_speed ** 2
    for name in ("position", "velocity", "pressure", "number_density"):
        scale = max(float(np.abs(a[name]).max()), 1e-300)
        if name == "pressure":
            scale = max(scale, bulk_modulus)
        error = float(np.abs(a[name] - b[name]).max()) / scale
        assert error <= RELATIVE, f"{name}: relative difference {error:.2e}"
    assert math.isclose(cpu.time, gpu.time, rel_tol=1e-12)


def step_both(case, steps):
    """Both steppers of ``case`` in the cut box (``trimmed_parts``), stepped together."""
    cpu = cpu_stepper(case)
    gpu = CudaExplicitMPS(trimmed_parts(case))
    assert_same_state(cpu, gpu)
    for _ in range(steps):
        assert math.isclose(cpu.step(), gpu.step(), rel_tol=1e-12)
        assert_same_state(cpu, gpu)
    return cpu, gpu


def test_newtonian_dam_break_matches_cpu():
    cpu, gpu = step_both(tiny_dam_break("newtonian"), steps=2)
    assert gpu.counters.steps == 2
    assert gpu.counters.pair_visits == cpu.counters.pair_visits
    assert gpu.speed_stats() == pytest.approx(cpu.speed_stats(), rel=1e-12)
    assert gpu.next_dt() == pytest.approx(cpu.next_dt(), rel=1e-12)
    np.testing.assert_array_equal(gpu.listed, cpu.listed)

    # The host state is a copy made when read, once per change of the device state.
    state = gpu.state
    before = state.position
    assert state.position is before
    with pytest.raises(ValueError):
        before[0, 0] = 1.0  # read-only: writing would not reach the device
    with pytest.raises(AttributeError):
        state.velocity = np.zeros((state.size, 3))
    gpu.step()
    assert gpu.state.position is not before
    assert state.count(Kind.FLUID) == cpu.state.count(Kind.FLUID)


def test_tsubaki_slope_layer_matches_cpu():
    """Without a skin the list is rebuilt at every step: the skin rule, the sort by
    (fluid first, cell) and the periodic wrap run on the device as on the CPU."""
    cpu, gpu = step_both(tiny_slope_layer(**{"numerics.neighbour_skin": 0.0}), steps=2)
    assert gpu.neighbour_list.builds == cpu.neighbour_list.builds > 1
    np.testing.assert_array_equal(gpu.state.id, cpu.state.id)
    largest = cpu.rheology.max_kinematic_viscosity()
    assert largest > cpu.rheology.parameters.background_viscosity  # the law was exercised
    assert gpu.rheology.max_kinematic_viscosity() == pytest.approx(largest, rel=1e-9)
    assert gpu.next_dt() == pytest.approx(cpu.next_dt(), rel=1e-12)


def test_the_fluctuation_collisions_match_cpu():
    """The Tsubaki layer with its fluid jittered by up to 0.2 d0 and sheared, u_x = 20 z:
    close pairs everywhere, so the velocity-gradient pass, its array (made at the build of
    the list) and the fluctuation collisions all act, on the device as on the CPU."""
    case = tiny_slope_layer(**{"numerics.fluid_collision": "fluctuation"})
    parts = trimmed_parts(case)
    state = parts.state
    fluid = state.kind == Kind.FLUID
    rng = np.random.default_rng(3)
    d0 = parts.kernel.d0
    state.position[fluid] += rng.uniform(-0.2 * d0, 0.2 * d0, (int(fluid.sum()), 3))
    state.velocity[fluid, 0] = 20.0 * state.position[fluid, 2]
    cpu = BACKENDS["cpu"](dataclasses.replace(parts, state=ParticleState.from_checkpoint(
        state.checkpoint_state())))
    gpu = CudaExplicitMPS(parts)
    for _ in range(2):
        assert math.isclose(cpu.step(), gpu.step(), rel_tol=1e-12)
        assert_same_state(cpu, gpu)
    assert gpu.counters.collisions == cpu.counters.collisions > 50


def test_bed_friction_matches_cpu():
    """Voellmy's friction on a layer launched down a free-slip bed (``voellmy_layer``, cut to
    6 x 6 x 4 particles)."""
    from debrismps.validation.common import example_case
    case = example_case("voellmy_layer", {
        "geometry": {"length": 0.03, "width": 0.03, "depth": 0.02, "initial_velocity": 1.0}})
    cpu, gpu = step_both(case, steps=2)
    on_bed = cpu.forces[0].on_bed
    assert on_bed == gpu.forces[0].on_bed == 36  # the first layer
    assert cpu.forces[0].force > 0.0
    assert gpu.forces[0].force == pytest.approx(cpu.forces[0].force, rel=1e-9)


def test_herschel_bulkley_dam_break_matches_cpu():
    """The viscosity pass (the strain rate with the no-slip walls' extrapolated velocity) and
    the variable-viscosity Laplacian, on a collapsing column beside no-slip walls."""
    cpu, gpu = step_both(tiny_dam_break("herschel_bulkley"), steps=2)
    viscosity = cpu._fields[cpu.rheology]["viscosity"]
    fluid = cpu.state.kind == Kind.FLUID
    assert np.ptp(viscosity[fluid]) > 0.0  # the rates differ from particle to particle
    assert gpu.rheology.max_kinematic_viscosity() == pytest.approx(
        cpu.rheology.max_kinematic_viscosity(), rel=1e-9)
    assert gpu.next_dt() == pytest.approx(cpu.next_dt(), rel=1e-12)


def test_mu_of_i_slope_layer_matches_cpu():
    """The mu(I) law's viscosity pass (the pressure, and the overburden where it reads 0: at
    the start, everywhere) and the Laplacian with the arithmetic pair mean, on its uniform-flow
    layer cut to 6 x 6 x 4 particles (252 with the bed)."""
    from importlib import resources
    path = resources.files("debrismps").joinpath("examples", "uniform_mu_of_i.toml")
    with resources.as_file(path) as file:
        case = load_case(file, {"geometry.depth": 0.02, "rheology.pressure": "overburden"})
    cpu, gpu = step_both(case, steps=2)
    viscosity = cpu._fields[cpu.rheology]["viscosity"]
    fluid = cpu.state.kind == Kind.FLUID
    assert np.all(viscosity[fluid] > 0.0) and np.ptp(viscosity[fluid]) > 0.0
    assert gpu.rheology.max_kinematic_viscosity() == pytest.approx(
        cpu.rheology.max_kinematic_viscosity(), rel=1e-9)
    assert gpu.next_dt() == pytest.approx(cpu.next_dt(), rel=1e-12)


def test_simulation_checkpoint_and_restore():
    """The stepper runs under ``Simulation``; its checkpoint continues exactly as the run
    did, and is the CPU stepper's format (the CPU stepper resumes it)."""
    case = tiny_slope_layer()
    gpu = make_stepper(tiny_slope_layer(**{"numerics.backend": "cuda"}))
    assert isinstance(gpu, CudaExplicitMPS)
    sim = Simulation(gpu, stop_time=1.5 * gpu.next_dt(), max_speed=22.0, max_particles=10_000)
    assert sim.run().status == "completed"
    assert gpu.counters.steps == 2
    data = checkpoint_data(gpu)
    gpu.step()
    uninterrupted = np.array(gpu.state.position)
    restore(gpu, data)
    gpu.step()
    assert gpu.counters.steps == 3
    np.testing.assert_array_equal(gpu.state.position, uninterrupted)
    cpu = make_stepper(case)
    restore(cpu, data)
    cpu.step()
    assert_same_state(cpu, gpu)


def test_device_neighbour_list_equals_cpu(disordered):
    position, domain, kernel, _ = disordered
    kind = np.full(len(position), Kind.WALL_NOSLIP, dtype=np.int8)
    kind[position[:, 2] > 0.03] = Kind.FLUID  # fixed particles far below get no list
    kind[(kind != Kind.FLUID) & (position[:, 0] < 0.03)] = Kind.WALL_SLIP  # listed last
    skin = 0.3 * kernel.d0
    cpu = NeighbourList(domain, kernel.re, skin)
    cpu.build(position, moving=kind == Kind.FLUID, kind=kind)
    device = DeviceNeighbourList(domain, kernel.re, skin)
    device.build(cuda.to_device(position), cuda.to_device(kind))
    start, neighbours, active = device.host()
    assert not active.all()
    np.testing.assert_array_equal(active, cpu.active)
    np.testing.assert_array_equal(start, cpu.start)
    np.testing.assert_array_equal(neighbours, cpu.neighbours)
    assert device.pair_count == cpu.pair_count
    # The walls' own share of their number density: the same sums in the same order; a
    # device may fuse a multiply-add where the CPU does not, hence round-off only.
    assert (cpu.fixed_density > 0).sum() > 50
    np.testing.assert_allclose(device.fixed_density.copy_to_host(), cpu.fixed_density,
                               rtol=1e-13, atol=0.0)


def test_counting_sort_and_scan():
    rng = np.random.default_rng(3)
    keys = rng.integers(0, 40, 700)
    sorter = CountingSort(40, len(keys))
    sorter.sort(cuda.to_device(keys))
    np.testing.assert_array_equal(sorter.order.copy_to_host(), np.argsort(keys, kind="stable"))
    expected = np.concatenate([[0], np.cumsum(np.bincount(keys, minlength=40))])
    np.testing.assert_array_equal(sorter.bucket_start.copy_to_host(), expected)
    # On the simulator two blocks and a part: the blocks' sums are scanned in turn and
    # added back, as for any length past one block (a scan block costs it half a second).
    values = rng.integers(0, 9, 70_000 if not SIMULATED else 300).astype(np.int32)
    out = cuda.device_array(len(values) + 1, np.int64)
    Scan()(cuda.to_device(values), len(values), out)
    np.testing.assert_array_equal(out.copy_to_host(), np.concatenate([[0], np.cumsum(values)]))


def tiny_flume(initial_depth: float, example: str = "flume_tsubaki"):
    """The paper's flume cut to 5 x 3 particles of 1 cm with low side walls (about 500
    particles with the walls and the inlet conveyor)."""
    from importlib import resources
    path = resources.files("debrismps").joinpath("examples", f"{example}.toml")
    with resources.as_file(path) as file:
        return load_case(file, {"particles.d0": 0.01, "geometry.length": 0.05,
                                "geometry.width": 0.03, "geometry.side_wall_height": 0.025,
                                "geometry.initial_depth": initial_depth,
                                "inflow.discharge": 6e-4, "inflow.layers": 3})


def test_a_law_runs_the_paper_flume_on_the_device():
    """Egashira's flume example, with a layer in it and the inflow running: a step on the
    device as on the CPU. It runs the dilatant family's kernels with the yield part; Tsubaki's
    and Takahashi's laws are these kernels with other constants and no yield part (the
    Tsubaki slope layer above), and the viscoplastic laws share one viscosity kernel (the
    Herschel-Bulkley dam break above; the quadratic law is it with zeta != 0; mu(I) has its
    slope layer): each kernel of
    every law runs on the device in this file, each law's flume on the CPU in
    tests/test_examples.py. A device flume costs about 45 s of the simulator's list build."""
    law = "egashira"
    cpu, gpu = step_both(tiny_flume(0.02, f"flume_{law}"), steps=1)
    assert cpu.rheology.name == law
    assert gpu.rheology.max_kinematic_viscosity() == pytest.approx(
        cpu.rheology.max_kinematic_viscosity(), rel=1e-9)


def both_from(case, change):
    """A CPU stepper of ``case`` whose state and boundaries ``change(stepper)`` altered (then
    sorted and listed), and its device twin with boundaries of its own."""
    import copy
    cpu = cpu_stepper(case)  # in the cut box (``trimmed_parts``), which the twin takes
    change(cpu)
    cpu._rebuild()
    cpu._update_density()  # as the device stepper does when it is made
    gpu = CudaExplicitMPS(dataclasses.replace(cpu.parts,
                                              boundaries=copy.deepcopy(tuple(cpu.boundaries))))
    assert_same_state(cpu, gpu)
    return cpu, gpu


def test_inflow_on_the_device_matches_cpu():
    """The conveyor moved on by almost a slice: in the first step its front slice is
    released into the flume and a new slice is added at its back."""
    from debrismps.boundaries.inflow import Inflow
    case = tiny_flume(0.0)
    shift = 0.01 - 0.5 * cpu_stepper(case).next_dt() * case.inflow.velocity

    def move_conveyor(stepper):
        inlet = stepper.state.kind == Kind.INLET
        stepper.state.position[inlet, 0] += shift
        next(b for b in stepper.boundaries if isinstance(b, Inflow))._back += shift

    cpu, gpu = both_from(case, move_conveyor)
    inflow_cpu, inflow_gpu = cpu.boundaries[0], gpu.boundaries[0]
    builds = cpu.neighbour_list.builds, gpu.neighbour_list.builds
    spawned = inflow_gpu.spawned
    assert math.isclose(cpu.step(), gpu.step(), rel_tol=1e-12)
    assert_same_state(cpu, gpu)  # the same ids: the new slice's particles included
    assert inflow_gpu.released == inflow_cpu.released > 0
    assert inflow_gpu.spawned == inflow_cpu.spawned > spawned  # a slice was added
    assert gpu.state.count(Kind.FLUID) == inflow_gpu.released
    assert gpu.neighbour_list.builds - builds[1] == cpu.neighbour_list.builds - builds[0] == 1


def test_outflow_on_the_device_matches_cpu():
    """The filled flume moved on so that its last layer is past the end: the first step
    retires it on the device; a checkpoint with the retired particles waiting resumes on the
    CPU."""
    from debrismps.boundaries.outflow import Outflow
    case = tiny_flume(0.02)

    def move_fluid(stepper):
        fluid = stepper.state.kind == Kind.FLUID
        stepper.state.position[fluid, 0] += 0.0051

    cpu, gpu = both_from(case, move_fluid)
    builds = cpu.neighbour_list.builds, gpu.neighbour_list.builds
    assert math.isclose(cpu.step(), gpu.step(), rel_tol=1e-12)
    assert_same_state(cpu, gpu)
    outflow_cpu, outflow_gpu = cpu.boundaries[1], gpu.boundaries[1]
    assert isinstance(outflow_gpu, Outflow)
    assert outflow_gpu.removed == outflow_cpu.removed == 6  # one layer: 3 across, 2 deep
    assert np.count_nonzero(gpu.state.kind == Kind.REMOVED) == 6
    # No rebuild for the retirement (the skin test may still ask for one).
    assert gpu.neighbour_list.builds - builds[1] == cpu.neighbour_list.builds - builds[0]
    data = checkpoint_data(gpu)
    resumed = cpu_stepper(case)  # the same cut box: a checkpoint holds no box
    restore(resumed, data)
    assert math.isclose(resumed.step(), gpu.step(), rel_tol=1e-12)
    assert_same_state(resumed, gpu)
    assert resumed.boundaries[1].removed == outflow_gpu.removed



def test_a_terrains_open_edges_on_the_device_match_cpu(tmp_path):
    """A block on a plane DEM, moved to 0.05 d0 short of the east edge and launched east: the
    first step retires the column that crosses, on the device as on the CPU, each counted on
    the east edge."""
    from test_terrain import block_on_the_plane
    from debrismps.boundaries.open_edges import OpenEdges
    case = block_on_the_plane(tmp_path, 6, 3, 9, 6, d0=1.0, end_time=1.0, columns=6, rows=6,
                              headroom=2.0)

    def to_the_edge(stepper):
        fluid = stepper.state.kind == Kind.FLUID
        east = stepper.boundaries[0].bounds["east"]
        shift = east - 0.05 - float(stepper.state.position[fluid, 0].max())
        stepper.state.position[fluid, 0] += shift
        stepper.state.velocity[fluid] = (20.0, 0.0, 0.0)

    cpu, gpu = both_from(case, to_the_edge)
    released = gpu.state.count(Kind.FLUID)
    assert math.isclose(cpu.step(), gpu.step(), rel_tol=1e-12)
    assert_same_state(cpu, gpu)
    edges_cpu, edges_gpu = cpu.boundaries[0], gpu.boundaries[0]
    assert isinstance(edges_gpu, OpenEdges)
    assert edges_gpu.removed == edges_cpu.removed
    assert edges_gpu.removed["east"] == released - gpu.state.count(Kind.FLUID) > 0
    assert sum(edges_gpu.removed.values()) == edges_gpu.removed["east"]
    assert gpu.counters.removed_outside == cpu.counters.removed_outside == 0


@pytest.mark.parametrize("rule, fluid, wall_gradient", [
    ("normal", "velocity", "normal"), ("pair", "velocity", "pair"),
    ("normal", "position", "normal"), ("normal", "fluctuation", "normal"),
    ("normal", "velocity", "renormalised")])
def test_collision_rules_on_the_device_match_cpu(disordered, rule, fluid, wall_gradient):
    """Collisions with walls and between fluid particles (with the velocity gradients the
    fluctuation rule takes), and the pressure gradient's wall terms, by each rule, on a
    disordered block whose lowest layers are walls (tilted normals) with fluid pushed into
    them: the device kernels against the CPU ones, on the same neighbour list."""
    from debrismps.physics.collision import FLUID_RULES, WALL_RULES
    from debrismps.cuda import drivers
    from debrismps.operators.gradient import MIN_PRESSURE, WALL_GRADIENTS
    from debrismps.step.declare import neighbourhood_of
    from debrismps.cpu.drivers import run_pass
    from debrismps.step.plan import (COLLIDE_AND_COMPRESS, CORRECT, CORRECT_RENORMALISED,
                                     VELOCITY_GRADIENT)
    from test_operators import wall_normals_for

    position, domain, kernel, nl = disordered
    n = len(position)
    normal = wall_normals_for(position)
    kind = np.where(np.linalg.norm(normal, axis=1) > 0, Kind.WALL_NOSLIP, Kind.FLUID)
    kind = kind.astype(np.int8)
    rng = np.random.default_rng(7)
    velocity = np.where((kind == Kind.FLUID)[:, None], rng.normal(0.0, 1.0, (n, 3)), 0.0)
    velocity[:, 2] -= 2.0 * (kind == Kind.FLUID)  # towards the bed
    fluid_set = np.flatnonzero(kind == Kind.FLUID)
    names = {"position": position, "velocity": velocity, "kind": kind, "normal": normal,
             "start": nl.start, "neighbours": nl.neighbours, "period": domain.period,
             "re": kernel.re, "n0": kernel.n0, "limit2": (0.9 * kernel.d0) ** 2,
             "restitution": 0.2, "wall_rule": WALL_RULES[rule],
             "fluid_rule": FLUID_RULES[fluid], "density": 1000.0,
             "sound_speed": 22.0, "form": MIN_PRESSURE,
             "wall_gradient": WALL_GRADIENTS[wall_gradient],
             "dt": 1e-4, "active": np.ones(n, dtype=np.bool_), "fixed_density": np.zeros(n),
             "velocity_gradient": np.zeros((n, 9))}
    names["neighbourhood"] = neighbourhood_of(names)
    run_pass(VELOCITY_GRADIENT, names, fluid_set)
    correct = CORRECT_RENORMALISED if wall_gradient == "renormalised" else CORRECT

    def on_cpu(**changed):
        """Collisions with density and pressure, then the correction, as the step runs them."""
        out = {**names, "velocity_work": velocity.copy(), "position_work": np.empty((n, 3)),
               "number_density": np.zeros(n), "pressure": np.zeros(n), **changed}
        (collisions,) = run_pass(COLLIDE_AND_COMPRESS, out, np.arange(n))
        out.update(velocity=out["velocity_work"], velocity_work=np.empty((n, 3)),
                   position=out["position_work"], position_work=np.empty((n, 3)))
        out["neighbourhood"] = neighbourhood_of(out)
        collided_at = out["position"]
        run_pass(correct, out, fluid_set)
        return collisions, out, collided_at

    collisions, cpu, cpu_collided_at = on_cpu()
    assert collisions > 0
    _, other, _ = on_cpu(wall_rule=1 - WALL_RULES[rule])
    assert np.abs(other["velocity"] - cpu["velocity"]).max() > 1e-3  # collisions with walls
    for other_rule in set(FLUID_RULES.values()) - {FLUID_RULES[fluid]}:
        _, other, other_at = on_cpu(fluid_rule=other_rule)
        moved = np.abs(other_at - cpu_collided_at).max()
        changed = np.abs(other["velocity"] - cpu["velocity"]).max()
        assert max(moved, changed) > 1e-5  # each fluid rule acts on the fluid pairs

    d = {name: cuda.to_device(value) if isinstance(value, np.ndarray) else value
         for name, value in names.items()}
    d["neighbourhood"] = neighbourhood_of(d)
    d.update(velocity_work=cuda.device_array((n, 3)), position_work=cuda.device_array((n, 3)),
             number_density=cuda.device_array(n), pressure=cuda.device_array(n),
             velocity_gradient=cuda.to_device(np.zeros((n, 9))))
    summary = cuda.to_device(np.zeros(1))
    is_fluid = cuda.to_device((kind == Kind.FLUID).astype(np.uint8))
    drivers.run_pass(VELOCITY_GRADIENT, d, n, is_fluid, summary, ())
    host_gradient = d["velocity_gradient"].copy_to_host()
    assert float(np.abs(host_gradient - names["velocity_gradient"]).max()) <= \
        RELATIVE * float(np.abs(names["velocity_gradient"]).max())
    drivers.run_pass(COLLIDE_AND_COMPRESS, d, n, d["active"], summary, (0,))
    collided, collided_at = d["velocity_work"], d["position_work"]
    d.update(velocity=collided, velocity_work=cuda.device_array((n, 3)),
             position=collided_at, position_work=cuda.device_array((n, 3)))
    d["neighbourhood"] = neighbourhood_of(d)
    drivers.run_pass(correct, d, n, is_fluid, summary, ())
    for cpu_value, device_value in ((cpu["velocity"], collided),
                                    (cpu_collided_at, collided_at),
                                    (cpu["pressure"], d["pressure"]),
                                    (cpu["velocity_work"], d["velocity_work"]),
                                    (cpu["position_work"], d["position_work"])):
        host = device_value.copy_to_host()
        scale = max(float(np.abs(cpu_value).max()), 1e-300)
        assert float(np.abs(host - cpu_value).max()) / scale <= RELATIVE
    assert int(summary.copy_to_host()[0]) == collisions


def test_the_candidate_wall_rules_on_the_device_match_cpu():
    """``wall_particle_pressure = "fluid"`` (its pass over the listed walls) and
    ``wall_pressure = "renormalised"`` (its correction rule) in a small closed tank: 3 x 3
    x 4 fluid particles in walls 5 high, 639 particles, five of the simulator's blocks (a
    tank 5 long and 6 high took seven). Every fluid particle has walls within re on two
    sides or more, as in the longer tank, and the tank keeps its bed, four side walls,
    their edges and corners, and walls above the free surface."""
    case = parse_case({
        "case": {"name": "tiny_closed_tank"},
        "geometry": {"type": "tank", "length": 0.06, "width": 0.06, "height": 0.1,
                     "fluid_depth": 0.08, "periodic_y": False, "wall": "noslip"},
        "particles": {"d0": 0.02}, "rheology": {"law": "newtonian"},
        "numerics": {"sound_speed": 10.0, "wall_particle_pressure": "fluid",
                     "wall_pressure": "renormalised"},
        "time": {"end_time": 0.01}})
    cpu, gpu = step_both(case, steps=3)
    names = [p.name for _, p, _ in cpu.plan.passes]
    assert names.index("wall_pressure") == names.index("collide_and_compress") + 1
    walls = cpu.state.kind != Kind.FLUID
    assert np.any(cpu.state.pressure[walls] > 0)


# one worker compiles the surface passes once for both
@pytest.mark.xdist_group("surface_on_the_device")
def test_a_plate_by_its_surface_on_the_device_matches_cpu():
    """``wall_model = "surface"`` on the device (its density and correction rules, with the
    walls' shapes as array constants): 3 x 3 x 4 fluid particles held by a plate one layer
    thick (d0 = 2 cm, a box: the points seen past it) between two side walls, on a bed, with
    the wall at x = 0 behind them; every fluid particle next to two walls or more, along the
    edges and in the corners where the walls' lattices are anchored, 2 steps against the
    CPU."""
    plane = {"shape": "plane", "point": [0.0, 0.0, 0.0]}
    case = parse_case({
        "case": {"name": "tiny_plate"},
        "geometry": {"type": "walls", "lower": [-0.06, -0.06, -0.06],
                     "upper": [0.1, 0.12, 0.12], "fluid_lower": [0.0, 0.0, 0.0],
                     "fluid_upper": [0.06, 0.06, 0.08],
                     "walls": [{**plane, "name": "wall_x_min", "normal": [1.0, 0.0, 0.0]},
                               {**plane, "name": "wall_y_min", "normal": [0.0, 1.0, 0.0]},
                               {"shape": "plane", "name": "wall_y_max",
                                "point": [0.0, 0.06, 0.0], "normal": [0.0, -1.0, 0.0]},
                               {"shape": "box", "name": "plate", "centre": [0.07, 0.03, 0.03],
                                "size": [0.02, 0.18, 0.18]},
                               {**plane, "name": "bed", "normal": [0.0, 0.0, 1.0]}]},
        "particles": {"d0": 0.02}, "rheology": {"law": "newtonian"},
        "numerics": {"sound_speed": 10.0, "wall_model": "surface"},
        "time": {"end_time": 0.01}})
    cpu, gpu = step_both(case, steps=2)
    assert [s.code for s in cpu.plan.surfaces.shapes].count(BOX) == 1
    fluid = cpu.state.kind == Kind.FLUID
    assert np.count_nonzero(fluid) == 36 and np.any(cpu.state.pressure[fluid] > 0)


# one worker compiles the surface passes once for both
@pytest.mark.xdist_group("surface_on_the_device")
def test_a_mesh_and_a_height_field_by_their_surface_on_the_device_match_cpu():
    """The grids of ``wall_model = "surface"`` on the device (``GRID``, ``HEIGHT_FIELD``: their
    samples in the parameters' rows after the walls'): 3 x 3 x 3 fluid particles (d0 = 2 cm)
    on a bed, against a block from a mesh (unit_cube.stl, 4 d0 thick), the bed by its surface
    a height field's plane tilted 5 degrees instead of the plane (a terrain's band is too
    large for the simulator; the wall particles stay the plane's); 2 steps against the CPU."""
    from importlib import resources
    from debrismps.geometry.shapes import HeightField, shape_table
    from debrismps.physics.wall_surface import GRID, HEIGHT_FIELD
    cube = resources.files("debrismps").joinpath("examples", "unit_cube.stl")
    case = parse_case({
        "case": {"name": "tiny_mesh_block"},
        "geometry": {"type": "walls", "lower": [-0.06, -0.06, -0.06],
                     "upper": [0.16, 0.12, 0.12], "fluid_lower": [0.0, 0.0, 0.0],
                     "fluid_upper": [0.06, 0.06, 0.06],
                     "walls": [{"name": "bed", "shape": "plane", "point": [0.0, 0.0, 0.0],
                                "normal": [0.0, 0.0, 1.0]}]},
        "structures": [{"name": "block", "shape": "mesh", "file": str(cube),
                        "scale": [0.08, 0.1, 0.16], "translation": [0.1, 0.03, 0.0]}],
        "particles": {"d0": 0.02}, "rheology": {"law": "newtonian"},
        "numerics": {"sound_speed": 10.0, "wall_model": "surface"},
        "time": {"end_time": 0.01}})
    xs = np.arange(-0.1, 0.22, 0.02)
    tilted = np.tan(np.radians(5.0)) * np.broadcast_to(xs[None, :], (len(xs), len(xs)))
    ground = HeightField(tilted.copy(), xs[0], xs[0], 0.02, 0.02)

    def parts():
        made = trimmed_parts(case)
        surfaces = made.surfaces
        surfaces.shapes = tuple(ground if made.wall_names[w] == "bed" else s
                                for w, s in zip(surfaces.walls, surfaces.shapes))
        surfaces.code, surfaces.parameters = shape_table(surfaces.shapes)
        return made

    cpu, gpu = BACKENDS["cpu"](parts()), CudaExplicitMPS(parts())
    assert sorted(cpu.plan.surfaces.code.tolist()) == [HEIGHT_FIELD, GRID]
    assert_same_state(cpu, gpu)
    for _ in range(2):
        assert math.isclose(cpu.step(), gpu.step(), rel_tol=1e-12)
        assert_same_state(cpu, gpu)
    fluid = cpu.state.kind == Kind.FLUID
    assert np.count_nonzero(fluid) == 27 and np.any(cpu.state.pressure[fluid] > 0)
