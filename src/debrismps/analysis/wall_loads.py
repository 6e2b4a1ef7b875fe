"""The force and moment the fluid exerts on each named wall.

Every term by which a wall acts on a fluid particle is a sum over the particle's neighbours:
the law's stress and the bed's friction (the passes that add to ``acceleration``), the
collisions and the pressure gradient. The loads take

* the law's, the bed's and the collisions' as the pair terms that act on the fluid (action
  equals reaction): a wall's part of each is the same sum taken over that wall's particles
  alone, and the force on wall W is minus the momentum they give the fluid per unit time,
  F_W = -m sum_i a_i^W, M_W = -m sum_i (x_i - x_P) x a_i^W, with m = rho d0^3, a_i^W the
  acceleration wall W gives fluid particle i in one step (a collision's velocity change
  counted as du_i / dt) and x_i where the particle is when the term acts. A law's pair sums
  are taken in their equal-and-opposite form (``tau_i + tau_j``: a law's
  ``symmetric_constants``);
* the pressure as the fluid's pressure at the wall's surface, integrated over it:
  F_W = -sum_j p_s,j A_j n_j over the wall's particles of the first layer, each standing for
  A_j of the surface d0/2 out along its normal n_j (``ParticleState.wall_area``), p_s,j the
  fluid's pressure there (``physics.wall_pressure.surface_pressure_at``), the moment taken at
  the surface point.

Why not the pressure's pair terms: the minimum-pressure gradient is a symmetric pair sum
(p_i + p_j) less a term of particle i alone that pushes no neighbour back, and the wall's part
of the step's own sums carries half the weight of still water; the symmetric pair terms
carry all of it, but only while the fluid's first layer sits at d0/2 from the wall's surface:
they fall by 3.5 times any change of that standoff (docs/walls.md).

``WallLoads`` is a pass observer of the CPU stepper (``ExplicitMPS.pass_observers``): on the
steps it samples, before each such pass it runs the pass's rule once more per wall, with the
neighbour list of each fluid particle cut down to that wall's particles and its outputs into
scratch arrays, so the pass then runs on inputs it has not changed. A pass that adds to
``acceleration`` must write nothing else (every law's and the bed's does). With the walls by
their surface (``physics.wall_surface``) a wall's collisions are those with its surface."""

from __future__ import annotations

import numpy as np
from numba import njit

from ..cpu.drivers import run_pass
from ..geometry.shapes import shape_table, surface_parts
from ..physics.wall_pressure import surface_pressure_at
from ..physics.wall_surface import BOX, collision_reach, surface_collisions
from ..step.declare import ParticlePass
from ..step.plan import COLLIDE_AND_COMPRESS, CORRECT

SURFACE_PRESSURE = ParticlePass("surface_pressure", surface_pressure_at, "walls")
_NONE = np.zeros(0, dtype=np.int64)
COMPONENTS = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")


@njit(cache=True)
def surface_collision_changes(position, velocity, rows, code, parameters, reach, restitution,
                              only):
    """The velocity change that wall ``only`` of the walls by their surface gives each of the
    fluid particles ``rows`` in the step's collisions."""
    change = np.zeros((rows.size, 3))
    for k in range(rows.size):
        change[k, 0], change[k, 1], change[k, 2], _ = surface_collisions(
            position, velocity, code, parameters, reach, restitution, only, rows[k])
    return change


def wall_boxes(shapes) -> np.ndarray:
    """The rows of ``shape_table`` of the boxes among the walls' ``shapes`` (None skipped):
    what the fluid's pressure at a wall's surface is not taken through."""
    return shape_table([part for s in shapes if s is not None for part in surface_parts(s)
                        if part.code == BOX])[1]


def surface_pressure(stepper, rows: np.ndarray | None = None) -> np.ndarray:
    """The fluid's pressure at the wall's surface over each wall particle of the first layer
    (``rows``, by default all of them; 0 for every other particle), from the CPU stepper's
    current pressure and neighbour list, not through the walls' boxes: what the loads
    integrate, and what the snapshots show as ``wall_pressure``."""
    s = stepper.state
    if rows is None:
        rows = np.flatnonzero((s.wall_area > 0.0) & stepper.neighbour_list.active)
    pressure = np.zeros(s.size)
    run_pass(SURFACE_PRESSURE, stepper._names(None, surface_pressure=pressure,
                                              boxes=wall_boxes(stepper.wall_shapes)),
             rows, _NONE)
    return pressure


@njit(cache=True)
def wall_parts(start, neighbours, wall, rows, walls):
    """(starts, flat): for each wall w < ``walls`` a list in compressed-row form, row i at
    ``flat[starts[w, i]:starts[w, i + 1]]``, holding the neighbours of each particle of
    ``rows`` that belong to wall w, in the order of the whole list (so free-slip walls stay
    last); the other rows are empty."""
    n = start.shape[0] - 1
    counts = np.zeros((walls, n), dtype=np.int64)
    for i in rows:
        for k in range(start[i], start[i + 1]):
            w = wall[neighbours[k]]
            if w >= 0:
                counts[w, i] += 1
    starts = np.empty((walls, n + 1), dtype=start.dtype)
    base = 0
    for w in range(walls):
        starts[w, 0] = base
        for i in range(n):
            starts[w, i + 1] = starts[w, i] + counts[w, i]
        base = starts[w, n]
    flat = np.empty(base, dtype=neighbours.dtype)
    fill = starts[:, :n].copy()
    for i in rows:
        for k in range(start[i], start[i + 1]):
            w = wall[neighbours[k]]
            if w >= 0:
                flat[fill[w, i]] = neighbours[k]
                fill[w, i] += 1
    return starts, flat


class WallLoads:
    """Samples the force and moment on each named wall every ``every`` steps and keeps their
    sum since ``take`` was last called; the moments are about ``point``."""

    name = "wall_loads"

    def __init__(self, names: tuple[str, ...], every: int, point, mass: float):
        self.names = tuple(names)
        self.every = int(every)
        self.point = np.asarray(point, dtype=np.float64)
        self.mass = float(mass)
        self._sum = np.zeros((len(self.names), 6))
        self._samples = 0
        self._step = None  # this step's loads while it is sampled
        self._parts = self._surface = None
        self._cut_from = None  # (list build, fluid set) the parts were cut from

    @classmethod
    def attached_to(cls, stepper, every: int = 1, point=(0.0, 0.0, 0.0)) -> "WallLoads":
        """Loads on the stepper's named walls, observing it from its next step."""
        if not hasattr(stepper, "pass_observers"):
            raise ValueError(f"the wall loads observe the passes of the CPU stepper; "
                             f"{type(stepper).__name__} has no pass observers")
        loads = cls(stepper.wall_names, every, point,
                    stepper.model.density * stepper.kernel.d0 ** 3)
        loads.attach(stepper)
        return loads

    @property
    def present(self) -> list[int]:
        """The walls that have particles."""
        return self._present

    def attach(self, stepper) -> None:
        wall = stepper.state.wall
        self._present = np.unique(wall[wall >= 0]).tolist()
        self._first = stepper.plan.passes[0][1].name
        self._terms = {p.name: (p, owner) for phase, p, owner in stepper.plan.passes
                       if phase == "viscosity" and "acceleration" in p.args}
        stepper.pass_observers.append(self)

    def __call__(self, name: str, stepper) -> None:
        if name == self._first:
            self._step = None
            if stepper.counters.steps % self.every == 0:
                self._step = np.zeros((len(self.names), 6))
                self._prepare(stepper)
        if self._step is None:
            return
        if name == "end":
            self._sum += self._step
            self._samples += 1
            self._step = None
        elif name in self._terms:
            self._add_acceleration_term(stepper, *self._terms[name])
        elif name == COLLIDE_AND_COMPRESS.name:
            self._add_collisions(stepper)
        elif name == CORRECT.name:
            self._add_pressure(stepper)

    # --- one sampled step ------------------------------------------------------------------

    def _prepare(self, stepper) -> None:
        """Each wall's part of the list, cut anew only when the list or the fluid changed."""
        nl = stepper.neighbour_list
        cut_from = (nl.builds, stepper.fluid)
        if self._cut_from is not None and cut_from[0] == self._cut_from[0] \
                and cut_from[1] is self._cut_from[1]:
            return
        self._cut_from = cut_from
        starts, flat = wall_parts(nl.start, nl.neighbours, stepper.state.wall, stepper.fluid,
                                  len(self.names))
        self._parts = [(w, starts[w], flat, np.flatnonzero(np.diff(starts[w])))
                       for w in range(len(self.names))]
        self._parts = [p for p in self._parts if p[3].size]
        self._surface = np.flatnonzero((stepper.state.wall_area > 0.0) & nl.active)

    def _part_names(self, stepper, owner, starts, flat, **override) -> dict:
        s = stepper.state
        part = (s.position, s.kind, s.normal, starts, flat, stepper.kernel.re,
                stepper.neighbour_list.period)
        return stepper._names(owner, start=starts, neighbours=flat, neighbourhood=part,
                              **override)

    def _add(self, w: int, position: np.ndarray, acceleration: np.ndarray) -> None:
        """Wall w's reaction to the accelerations it gave the particles at ``position``."""
        force = -self.mass * acceleration
        self._step[w, :3] += force.sum(axis=0)
        self._step[w, 3:] += np.cross(position - self.point, force).sum(axis=0)

    def _add_acceleration_term(self, stepper, step_pass, owner) -> None:
        before = stepper._acceleration
        symmetric = getattr(owner, "symmetric_constants", {})
        for w, starts, flat, rows in self._parts:
            scratch = before.copy()
            run_pass(step_pass, self._part_names(stepper, owner, starts, flat,
                                                 acceleration=scratch, **symmetric), rows, _NONE)
            self._add(w, stepper.state.position[rows], scratch[rows] - before[rows])

    def _add_collisions(self, stepper) -> None:
        s = stepper.state
        surfaces = stepper.plan.surfaces
        if surfaces is not None:  # the walls by their surface: each wall's own collisions
            rows = stepper.fluid
            d0 = stepper.kernel.d0
            reach = collision_reach((stepper.model.collision_distance * d0) ** 2, d0)
            for k, w in enumerate(surfaces.walls):
                change = surface_collision_changes(
                    s.position, s.velocity, rows, surfaces.code, surfaces.parameters, reach,
                    stepper.model.restitution, k)
                self._add(w, s.position[rows], change / stepper._dt)
            return
        for w, starts, flat, rows in self._parts:
            velocity = s.velocity.copy()
            run_pass(COLLIDE_AND_COMPRESS, self._part_names(
                stepper, None, starts, flat, velocity_work=velocity,
                position_work=s.position.copy(), number_density=s.number_density.copy(),
                pressure=s.pressure.copy()), rows, _NONE)
            self._add(w, s.position[rows], (velocity[rows] - s.velocity[rows]) / stepper._dt)

    def _add_pressure(self, stepper) -> None:
        s = stepper.state
        rows = self._surface
        pressure = surface_pressure(stepper, rows)
        normal = s.normal[rows]
        force = -(pressure[rows] * s.wall_area[rows])[:, None] * normal
        at = s.position[rows] + 0.5 * stepper.kernel.d0 * normal
        loads = np.concatenate([force, np.cross(at - self.point, force)], axis=1)
        walls = len(self.names)
        for c in range(6):
            self._step[:, c] += np.bincount(s.wall[rows], weights=loads[:, c], minlength=walls)

    # --- what the output takes --------------------------------------------------------------

    def take(self) -> tuple[int, np.ndarray]:
        """(samples, mean loads (walls, 6): F and M) since the last call, and start anew."""
        samples = self._samples
        mean = self._sum / samples if samples else np.full_like(self._sum, np.nan)
        self._sum = np.zeros_like(self._sum)
        self._samples = 0
        return samples, mean

    def checkpoint_state(self) -> dict:
        """The sums since the last row, so that a resumed run writes the rows it would have."""
        return {"sum": self._sum.copy(), "samples": np.array(self._samples)}

    def restore_state(self, section: dict) -> None:
        if section:
            self._sum = np.array(section["sum"], dtype=np.float64)
            self._samples = int(section["samples"])
