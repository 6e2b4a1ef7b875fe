"""Still water in a closed container of plane walls, every wall judged (docs/walls.md).

``closed_tank``: a box closed on all four sides; ``closed_tank_inclined``: its end wall leans
out at 30 degrees from the vertical and crosses the lattice; ``plate_in_a_tank`` and
``block_in_a_tank``: its end wall a plate one particle layer thick or a block five thick, dry
behind; ``plate_structure_in_a_tank`` and ``plate_structure_inclined``: the plate a structure
from a mesh (``[[structures]]``), upright or leaning out at 30 degrees; ``v_channel_at_rest``:
a V-shaped channel whose two banks cross the lattice at 45 degrees and meet at a right angle,
closed at both ends. All are ``walls`` geometries whose walls are planes, boxes or
structures, each box or structure holding the water back by one face, so every reference
below is computed from the planes and those faces alone. Water at rest with its surface at z = H (H such that the container holds the fluid's
volume N d0^3 below it). After the start-up (from ``AVERAGE_FROM``), averaged over time:

* the pressure of the fluid particles next to each wall that is not horizontal (within d0 of
  its plane) and in the corners (next to two of them), per layer d0 thick, against
  rho g (H - z) at each of those particles (the sums of both over the layer's particles and
  the samples: a layer's few corner particles need not sit at its centre, and a sample may
  find none), every layer from the water's lowest point up to 2 re below the surface (where
  a particle's neighbourhood is cut by the surface) that a particle of the column reached in
  a sample (next to a V's apex the lowest layer holds none: the fluid stands d0/2 off both
  banks);
* each wall's load normal to it (``analysis.wall_loads``) against the integral of
  rho g (H - z) over its wetted face, and the height of its centre of pressure against that
  integral's (the water is the polytope the planes and z = H bound: its volume, faces and
  their integrals are exact). On the box tank these are 1/2 rho g H^2 B at H/3 on
  each vertical wall and the water's weight on the bed; on the inclined wall
  1/2 rho g H^2 B / cos(30 deg) at H/3.

The metric is the largest relative error of all of them, to stay within 5 %, and a horizontal
wall's load within 2 % (``BED_TOLERANCE``, scaled to 5 %): under a horizontal wall's uniform
pressure the load does not depend on how the pressure varies near the walls. Behind a box no
fluid particle may pass its far face at any sampled step: the most found there at once is
added to the metric, so that one fails the case.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy.optimize import brentq  # noqa: E402
from scipy.spatial import ConvexHull, HalfspaceIntersection  # noqa: E402

from ..analysis.wall_loads import WallLoads  # noqa: E402
from ..kinds import Kind  # noqa: E402
from ..solver.schedules import IterationInterval  # noqa: E402
from .common import (CaseResult, example_case, figure_path, run_overrides,  # noqa: E402
                     simulation_for)

TOLERANCE = 0.05
BED_TOLERANCE = 0.02
AVERAGE_FROM = 0.4  # s: the start-up sloshing has been damped


def _box_face(name: str, solid, inside: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """(point, unit normal, the solid's thickness along it) of the face of the box or mesh
    ``solid`` that has the point ``inside`` the water in front of it (the one face that holds
    the water back)."""
    facing = [face for face in solid.faces() if (inside - face[0]) @ face[1] > 0.0]
    if len(facing) != 1:
        raise ValueError(f"wall {name!r} does not hold the water back by one face")
    return facing[0]


def _solids(case) -> list[tuple[str, object]]:
    """(name, solid) of each wall that holds the water back by a face: the geometry's boxes
    and the structures."""
    boxes = [(w.name, w.solid()) for w in case.geometry.walls if w.shape == "box"]
    return boxes + [(s.name, solid) for s, solid in zip(case.structures,
                                                         case.structure_solids())]


def _planes(case, inside: np.ndarray) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """(name, point, unit normal into the fluid) of each wall: a plane, or the face of a box
    or a structure that holds the water back (``inside`` a point of the water)."""
    planes = []
    faced = dict(_solids(case))
    for w in case.geometry.walls:
        if w.shape == "box":
            continue
        point, normal = np.asarray(w.point, dtype=float), np.asarray(w.normal, dtype=float)
        planes.append((w.name, point, normal / np.linalg.norm(normal)))
    for name, solid in faced.items():
        point, normal, _ = _box_face(name, solid, inside)
        planes.append((name, point, normal))
    return planes


def _crossed(far_faces, position: np.ndarray) -> int:
    """How many of the fluid particles at ``position`` lie past a box's far face, each face
    (point, unit normal, the box's thickness) of ``far_faces`` the one that holds the water
    back."""
    return sum(int(np.count_nonzero((position - point) @ normal < -thickness))
               for point, normal, thickness in far_faces)


def _water(planes, level: float, inside: np.ndarray) -> np.ndarray:
    """The corners of the water below z = level: the polytope inside every plane (``inside``
    a point within it)."""
    rows = [np.append(-normal, normal @ point) for _, point, normal in planes]
    rows.append(np.array([0.0, 0.0, 1.0, -level]))
    return HalfspaceIntersection(np.array(rows), inside).intersections


def surface_level(planes, volume: float, inside: np.ndarray) -> float:
    """The height H of the free surface under which the container holds ``volume``."""
    return float(brentq(lambda h: ConvexHull(_water(planes, h, inside)).volume - volume,
                        inside[2] + 1e-9, 1e3))


def face_loads(planes, level: float, rho_g: float,
               inside: np.ndarray) -> list[tuple[float, float]]:
    """(normal force, height of its centre) of rho g (H - z) over each plane's wetted face: the
    water's face on that plane, fanned into triangles, each integrated exactly (the rule of
    the edges' midpoints holds for the quadratic z (H - z))."""
    corners = _water(planes, level, inside)
    loads = []
    for _, point, normal in planes:
        on = corners[np.abs((corners - point) @ normal) < 1e-9]
        if len(on) < 3:  # the water does not touch this plane
            loads.append((0.0, float("nan")))
            continue
        a = np.cross(normal, [1.0, 0.0, 0.0] if abs(normal[0]) < 0.9 else [0.0, 1.0, 0.0])
        a /= np.linalg.norm(a)
        b = np.cross(normal, a)
        ring = on[ConvexHull(np.stack([on @ a, on @ b], axis=1)).vertices]
        force = moment = 0.0
        for p, q in zip(ring[1:-1], ring[2:]):
            area = 0.5 * np.linalg.norm(np.cross(p - ring[0], q - ring[0]))
            mids = np.array([(ring[0] + p) / 2, (p + q) / 2, (q + ring[0]) / 2])[:, 2]
            force += area * np.mean(rho_g * (level - mids))
            moment += area * np.mean(rho_g * mids * (level - mids))
        loads.append((force, moment / force))
    return loads


def centre_height(force: np.ndarray, moment: np.ndarray, point: np.ndarray,
                  normal: np.ndarray) -> float:
    """The height of the point of the plane where ``force`` acts with ``moment`` about the
    origin: c = F x M / |F|^2 + lambda F, on the plane."""
    on_line = np.cross(force, moment) / (force @ force)
    along = (point - on_line) @ normal / (force @ normal)
    return float((on_line + along * force)[2])


def run(out: Path, progress: bool = True, d0: float | None = None,
        end_time: float | None = None, numerics: dict | None = None,
        name: str = "closed_tank") -> CaseResult:
    """The example ``name`` as it is, or with other ``[numerics]`` (a wall model's
    switches)."""
    overrides = run_overrides(d0, end_time)
    if numerics:
        overrides["numerics"] = dict(numerics)
    case = example_case(name, overrides)
    d0 = case.particles.d0
    rho_g = case.fluid.density * case.gravity.magnitude
    sim = simulation_for(case, progress)
    loads = WallLoads.attached_to(sim.stepper, case.output.wall_force_every)
    fluid = sim.state.kind == Kind.FLUID
    inside = sim.state.position[fluid].mean(axis=0)
    planes = _planes(case, inside)
    depth = surface_level(planes, fluid.sum() * d0**3, inside)
    expected = face_loads(planes, depth, rho_g, inside)
    sides = [k for k, (_, _, normal) in enumerate(planes) if abs(normal[2]) < 1.0 - 1e-9]
    bottom = float(_water(planes, depth, inside)[:, 2].min())
    edges = np.arange(bottom, depth + d0, d0)
    start = min(AVERAGE_FROM, 0.5 * case.time.end_time)
    sums = {}
    samples = [0]
    crossed = [0]
    holding_faces = [_box_face(name, solid, inside) for name, solid in _solids(case)]

    def accumulate(s) -> None:
        st = s.state
        fluid = st.kind == Kind.FLUID
        position = st.position[fluid]
        crossed[0] = max(crossed[0], _crossed(holding_faces, position))
        if s.time < start:
            loads.take()  # the loads of the start-up are not judged
            return
        near = {k: (position - planes[k][1]) @ planes[k][2] < d0 for k in sides}
        columns = {planes[k][0]: near[k] for k in sides}
        columns["corners"] = np.count_nonzero(np.stack(list(near.values())), axis=0) >= 2
        for column, members in columns.items():
            z = position[members, 2]
            layer = np.digitize(z, edges) - 1
            kept = (layer >= 0) & (layer < len(edges) - 1)
            # per layer: the particles' pressures, rho g (H - z) where each particle is, and
            # how many, summed over the samples (a layer's particles are not at its centre,
            # and a sample may find it empty)
            totals = np.stack([np.bincount(layer[kept], weights=values[kept],
                                           minlength=len(edges) - 1)
                               for values in (st.pressure[fluid][members],
                                              rho_g * (depth - z), np.ones(len(z)))])
            sums[column] = sums.get(column, 0.0) + totals
        samples[0] += 1

    sim.add_callback("accumulate", accumulate, IterationInterval(case.output.wall_force_every))
    outcome = sim.run()
    sampled, mean = loads.take()

    centres = 0.5 * (edges[1:] + edges[:-1])
    exact = rho_g * (depth - centres)
    judged = centres < depth - 2 * case.particles.re * d0
    with np.errstate(invalid="ignore", divide="ignore"):
        ratios = {column: total[0] / total[1] for column, total in sums.items()}
        columns = {column: total[0] / total[2] for column, total in sums.items()}
    # a layer no particle of a column reached in any sample holds none of it to judge (next to
    # a V's apex the fluid stands d0/2 off both banks, above its lowest layer); a column with
    # no layer held fails (NaN)
    held = {column: judged & (total[2] > 0) for column, total in sums.items()}
    column_error = {column: float(np.max(np.abs(ratio[held[column]] - 1.0)))
                    if held[column].any() else float("nan") for column, ratio in ratios.items()}
    walls = {}
    errors = list(column_error.values())
    for k, (wall, point, normal) in enumerate(planes):
        f = mean[loads.names.index(wall)]
        force, centre = expected[k]
        if force == 0.0:  # a dry wall: nothing to judge
            continue
        normal_force = float(-f[:3] @ normal)  # the water pushes the wall outwards
        walls[wall] = {"force_N": normal_force, "expected_N": force,
                       "force_error": abs(normal_force - force) / force}
        if k in sides:
            height = centre_height(f[:3], f[3:], point, normal)
            walls[wall].update(centre_m=height, expected_centre_m=centre,
                               centre_error=abs(height - centre) / centre)
            errors += [walls[wall]["force_error"], walls[wall]["centre_error"]]
        else:
            errors.append(walls[wall]["force_error"] / BED_TOLERANCE * TOLERANCE)
    errors.append(float(crossed[0]))  # one particle past a box that holds the water fails
    value = float(np.max(errors)) if outcome.status == "completed" else float("nan")  # NaN fails

    png = figure_path(out, name)
    fig, ax = plt.subplots(figsize=(4.8, 4.5), constrained_layout=True)
    ax.plot(exact, centres, "k-", label=r"$\rho g (H - z)$")
    for column, p in columns.items():
        ax.plot(p, centres, "o-" if column == "corners" else ".-", ms=4, label=column)
    ax.axhline(depth - 2 * case.particles.re * d0, color="0.6", lw=0.8, ls=":")
    ax.set_xlabel("pressure [Pa]")
    ax.set_ylabel("z [m]")
    ax.set_title(f"{name}, d0 = {d0} m: columns next to the walls")
    ax.legend(fontsize=7)
    fig.savefig(png, dpi=120)
    plt.close(fig)
    return CaseResult(name, "largest relative error of the wall loads and the pressure next to "
                      "the walls (a horizontal wall's load scaled by 5 %/2 %)", value,
                      TOLERANCE, details={
                          "depth_m": depth, "d0": d0, "status": outcome.status,
                          "load_samples": sampled, "pressure_samples": samples[0],
                          "walls": walls, "column_errors": column_error,
                          "most_particles_past_a_box": crossed[0],
                          "column_layer_ratios": {
                              n: ratio[judged].tolist() for n, ratio in ratios.items()},
                          "column_layer_samples": {
                              n: total[2][judged].tolist() for n, total in sums.items()}},
                      figure=png.name)


def run_inclined(out: Path, progress: bool = True, d0: float | None = None,
                 end_time: float | None = None, numerics: dict | None = None) -> CaseResult:
    """``closed_tank_inclined``: the end wall at x = 0.2 m leaning out at 30 degrees."""
    return run(out, progress, d0, end_time, numerics, name="closed_tank_inclined")


def run_v_channel(out: Path, progress: bool = True, d0: float | None = None,
                  end_time: float | None = None, numerics: dict | None = None) -> CaseResult:
    """``v_channel_at_rest``: a V of two 45-degree banks, across the lattice, closed at both
    ends."""
    return run(out, progress, d0, end_time, numerics, name="v_channel_at_rest")


def run_plate(out: Path, progress: bool = True, d0: float | None = None,
              end_time: float | None = None, numerics: dict | None = None) -> CaseResult:
    """``plate_in_a_tank``: the end wall a plate one particle layer thick, dry behind."""
    return run(out, progress, d0, end_time, numerics, name="plate_in_a_tank")


def run_block(out: Path, progress: bool = True, d0: float | None = None,
              end_time: float | None = None, numerics: dict | None = None) -> CaseResult:
    """``block_in_a_tank``: the end wall a block five particle layers thick, dry behind."""
    return run(out, progress, d0, end_time, numerics, name="block_in_a_tank")


def run_plate_structure(out: Path, progress: bool = True, d0: float | None = None,
                        end_time: float | None = None,
                        numerics: dict | None = None) -> CaseResult:
    """``plate_structure_in_a_tank``: the end wall a structure, a plate from a mesh."""
    return run(out, progress, d0, end_time, numerics, name="plate_structure_in_a_tank")


def run_plate_structure_inclined(out: Path, progress: bool = True, d0: float | None = None,
                                 end_time: float | None = None,
                                 numerics: dict | None = None) -> CaseResult:
    """``plate_structure_inclined``: that plate leaning out at 30 degrees, across the
    lattice."""
    return run(out, progress, d0, end_time, numerics, name="plate_structure_inclined")
