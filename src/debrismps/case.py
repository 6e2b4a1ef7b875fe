"""Case files: TOML validated into typed models.

Every value has a unit in SI and a stated range; anything else is refused with the key, the
value and what is allowed (``CaseError``), before a single particle is allocated.
"""

from __future__ import annotations

import difflib
import functools
import hashlib
import json
import math
import os
import tomllib
import typing
from pathlib import Path
from typing import Annotated, Any, Literal, Union

import numpy as np
from pydantic import (BaseModel, Discriminator, Field, PrivateAttr, Tag, ValidationError,
                      create_model, model_validator)

from .rheology import LAWS
from .rheology.registry import LawRegistryError, registered_laws
from .sections import Positive, Section, validate_strictly


class CaseError(Exception):
    """A case file or command line that cannot be run, with a message for the user."""


WallKind = Literal["noslip", "slip"]


class CaseInfo(Section):
    name: str = "case"
    description: str = ""
    seed: int = Field(0, ge=0)


class TankGeometry(Section):
    """A rectangular tank with walls on the bed and the sides, fluid filling it to a depth."""

    type: Literal["tank"]
    length: Positive  # x, m
    width: Positive  # y, m
    height: Positive  # wall height above the bed, m
    fluid_depth: Positive
    periodic_y: bool = False
    wall: WallKind = "noslip"

    @model_validator(mode="after")
    def _fluid_inside(self):
        if self.fluid_depth > self.height:
            raise ValueError(f"fluid_depth = {self.fluid_depth} m is above the wall height "
                             f"height = {self.height} m: the fluid must lie inside the tank")
        return self

    def fluid_box(self) -> tuple[float, float, float]:
        return (self.length, self.width, self.fluid_depth)


class DamBreakGeometry(Section):
    """A fluid column at the upstream (x = 0) end of a tank, released at t = 0."""

    type: Literal["dam_break"]
    length: Positive
    width: Positive
    height: Positive
    column_length: Positive
    column_height: Positive
    periodic_y: bool = False
    wall: WallKind = "noslip"

    @model_validator(mode="after")
    def _fluid_inside(self):
        if self.column_length > self.length:
            raise ValueError(f"column_length = {self.column_length} m exceeds the tank length "
                             f"length = {self.length} m: the fluid must lie inside the tank")
        if self.column_height > self.height:
            raise ValueError(f"column_height = {self.column_height} m exceeds the wall height "
                             f"height = {self.height} m: the fluid must lie inside the tank")
        return self

    def fluid_box(self) -> tuple[float, float, float]:
        return (self.column_length, self.width, self.column_height)


QuaternionEntry = Annotated[int, Field(ge=-100, le=100)]  # past that the period is kilometres


class TurnedLattice(Section):
    """A plate geometry whose particle lattice may be turned against the plates."""

    # The rotation of the lattice, an integer quaternion (w, x, y, z): the plates then cross the
    # lattice at an angle, as a terrain's surface does (geometry/lattice.py). The turned lattice
    # repeats over m d0 (m = w^2 + x^2 + y^2 + z^2 in lowest terms), so the length and width
    # must be whole multiples of m d0. (1, 0, 0, 0): the lattice along the plates.
    lattice_rotation: tuple[QuaternionEntry, QuaternionEntry, QuaternionEntry,
                            QuaternionEntry] = (1, 0, 0, 0)

    @model_validator(mode="after")
    def _a_rotation(self):
        if not any(self.lattice_rotation):
            raise ValueError("lattice_rotation = [0, 0, 0, 0] is no rotation: give an integer "
                             "quaternion [w, x, y, z] with a nonzero entry ([1, 0, 0, 0]: none)")
        return self


class ChannelGeometry(TurnedLattice):
    """Fluid between two parallel plates z = 0 and z = gap, periodic in x and y."""

    type: Literal["channel"]
    length: Positive
    width: Positive
    gap: Positive
    wall: WallKind = "noslip"

    def fluid_box(self) -> tuple[float, float, float]:
        return (self.length, self.width, self.gap)


class SlopeLayerGeometry(TurnedLattice):
    """A layer of depth ``depth`` on a bed at z = 0 with a free surface, periodic in x and y:
    with a slope it is the uniform-flow case."""

    type: Literal["slope_layer"]
    length: Positive
    width: Positive
    depth: Positive
    bed: WallKind = "noslip"
    initial_velocity: float = 0.0  # of the whole layer down the slope at t = 0, m/s

    def fluid_box(self) -> tuple[float, float, float]:
        return (self.length, self.width, self.depth)


class FlumeGeometry(Section):
    """The paper's straight flume: bed z = 0, side walls y = 0 and y = width, inflow plane
    x = 0, outflow past x = length; fed by the ``[inflow]`` section."""

    type: Literal["flume"]
    length: Positive
    width: Positive
    side_wall_height: Positive
    bed: WallKind = "noslip"
    side_walls: WallKind = "slip"
    # A fluid layer this deep over the whole flume at t = 0, moving at the inflow velocity
    # (a flume already running); 0: the flume starts empty and fills through the inflow.
    initial_depth: float = Field(0.0, ge=0)  # m

    def fluid_box(self) -> tuple[float, float, float]:
        return (self.length, self.width, min(self.initial_depth, self.side_wall_height))


Vector = tuple[float, float, float]


class PlaneWall(Section):
    """The solid behind a plane (``geometry.shapes.HalfSpace``)."""

    shape: Literal["plane"]
    name: str
    point: Vector  # a point of the plane, m
    normal: Vector  # into the fluid; any length but zero
    wall: WallKind = "noslip"

    @model_validator(mode="after")
    def _a_direction(self):
        if not any(self.normal):
            raise ValueError(f"wall {self.name!r}: normal = [0, 0, 0] has no direction; give "
                             f"the direction from the plane into the fluid")
        return self

    def solid(self):
        from .geometry.shapes import HalfSpace  # the geometry package reads cases
        return HalfSpace(self.point, self.normal)


class ParaboloidWall(Section):
    """The solid below a bowl z = z_v + r^2 / (2 R) (``geometry.shapes.Paraboloid``)."""

    shape: Literal["paraboloid"]
    name: str
    vertex: Vector  # the bowl's lowest point, m
    radius: Positive  # its radius of curvature there, m
    wall: WallKind = "noslip"

    def solid(self):
        from .geometry.shapes import Paraboloid
        return Paraboloid(self.vertex, self.radius)


class BoxWall(Section):
    """A solid box (``geometry.shapes.Box``): a block, a plate, a weir."""

    shape: Literal["box"]
    name: str
    centre: Vector  # m
    size: tuple[Positive, Positive, Positive]  # its lengths along its own axes, m
    yaw: float = 0.0  # its turn about the vertical, from x towards y, degrees
    wall: WallKind = "noslip"

    def solid(self):
        from .geometry.shapes import Box
        return Box(self.centre, self.size, self.yaw)


class FluidCylinder(Section):
    """The fluid at t = 0 cut to a vertical cylinder: a column released from a cylindrical
    mould (a slump test, an axisymmetric collapse)."""

    axis: tuple[float, float]  # x and y of the cylinder's axis, m
    radius: Positive  # m


BOX_MARGIN = 3  # d0 a box reaches past a periodic computational box


def _box_spans_periodic_axes(wall, along, lower, upper, margin: float) -> None:
    """A box in a box periodic along ``along`` must not change along those axes: not turned
    about the vertical (where x or y is periodic) and reaching ``margin`` (``BOX_MARGIN`` d0)
    past the box on each of them, so that no wall particle or virtual wall point sees its end
    faces."""
    if wall.yaw != 0.0 and {"x", "y"} & set(along):
        raise ValueError(f"wall {wall.name!r} is turned by yaw = {wall.yaw} degrees and so "
                         f"changes along the periodic axis {', '.join(along)}; give yaw = 0")
    for axis in along:
        k = "xyz".index(axis)
        low = wall.centre[k] - 0.5 * wall.size[k]
        high = wall.centre[k] + 0.5 * wall.size[k]
        if low > lower[k] - margin or high < upper[k] + margin:
            raise ValueError(f"wall {wall.name!r} spans {axis} = [{low:.6g}, {high:.6g}] m and "
                             f"so changes along the periodic axis {axis}; a box must reach "
                             f"{margin:.6g} m ({BOX_MARGIN} d0) past the computational box "
                             f"[{lower[k]:.6g}, {upper[k]:.6g}] m on either side")


class WallsGeometry(Section):
    """Named walls of any orientation in the z-up frame, each a solid shape, and the fluid
    filling a box outside them at t = 0, within a vertical cylinder if one is given
    (``geometry.walls``). Particles leaving the box [lower, upper] are removed."""

    type: Literal["walls"]
    lower: Vector  # the computational box, m
    upper: Vector
    periodic: tuple[bool, bool, bool] = (False, False, False)
    fluid_lower: Vector  # the fluid at t = 0: this box, less the walls, m
    fluid_upper: Vector
    fluid_cylinder: FluidCylinder | None = None
    walls: tuple[Annotated[Union[PlaneWall, ParaboloidWall, BoxWall],
                            Field(discriminator="shape")], ...]

    @model_validator(mode="after")
    def _boxes_and_names(self):
        for name, lo, hi in (("", self.lower, self.upper),
                             ("fluid_", self.fluid_lower, self.fluid_upper)):
            for axis, a, b in zip("xyz", lo, hi):
                if b <= a:
                    raise ValueError(f"{name}upper = {list(hi)} is not above {name}lower = "
                                     f"{list(lo)} along {axis}: the box is empty")
        if any(a < lo for a, lo in zip(self.fluid_lower, self.lower)) or \
                any(b > hi for b, hi in zip(self.fluid_upper, self.upper)):
            raise ValueError(f"the fluid's box [{list(self.fluid_lower)}, "
                             f"{list(self.fluid_upper)}] reaches outside the computational box "
                             f"[{list(self.lower)}, {list(self.upper)}]: no particle lives there")
        if not self.walls:
            raise ValueError("walls = []: give at least one [[geometry.walls]]")
        along = [axis for axis, p in zip("xyz", self.periodic) if p]
        for w in self.walls:
            if along and w.shape == "paraboloid" or w.shape == "plane" and any(
                    w.normal["xyz".index(a)] != 0.0 for a in along):  # boxes: Case._resolvable
                raise ValueError(f"wall {w.name!r} changes along the periodic axis "
                                 f"{', '.join(along)}: a periodic box needs walls that do not "
                                 f"(planes whose normal has no {', '.join(along)} part, "
                                 f"boxes through it)")
        names = [w.name for w in self.walls]
        doubled = sorted({n for n in names if names.count(n) > 1})
        if doubled:
            raise ValueError(f"walls: the name {doubled[0]!r} is given twice; each wall needs "
                             f"its own name (forces.csv reports each)")
        return self



class ReleaseArea(Section):
    """Fluid at t = 0 over the ground inside a polygon, to a depth measured vertically: the
    polygon's corners, or the polygons of a vector file (``io.release_areas``)."""

    polygon: tuple[tuple[float, float], ...] | None = None  # corners (x, y), DEM's CRS, m
    file: str | None = None  # GeoJSON, shapefile, GeoPackage: relative to the case file
    layer: str | None = None  # the file's layer (default its first)
    depth: Positive  # of the fluid over the ground, measured vertically, m

    @model_validator(mode="after")
    def _a_polygon(self):
        import shapely
        if (self.polygon is None) == (self.file is None):
            raise ValueError("give exactly one of polygon (its corners) or file (a GeoJSON "
                             "file, a shapefile or a GeoPackage of polygons)")
        if self.layer is not None and self.file is None:
            raise ValueError("layer names a layer of a release file; give file, or leave "
                             "layer out")
        if self.polygon is None:
            return self
        if len(self.polygon) < 3:
            raise ValueError(f"polygon = {[list(p) for p in self.polygon]} has "
                             f"{len(self.polygon)} corners; a release area needs at least 3")
        shape = shapely.Polygon(self.polygon)
        if not shape.is_valid or shape.area <= 0.0:
            raise ValueError(f"polygon = {[list(p) for p in self.polygon]} is not a simple "
                             f"polygon ({shapely.is_valid_reason(shape)}): give its corners "
                             f"in order around it, without crossing edges")
        return self


class TerrainGeometry(Section):
    """A terrain from a DEM as a wall, in the z-up frame (x east, y north, local to the
    DEM's origin: ``io.dem``), and fluid over its release areas at t = 0
    (``geometry.terrain``). Fluid leaving the box across its edges is retired and counted
    (``boundaries.open_edges``)."""

    type: Literal["terrain"]
    dem: str  # a GeoTIFF or an ESRI ASCII grid, relative to the case file
    crop: tuple[float, float, float, float] | None = None  # west, south, east, north; DEM CRS
    wall: WallKind = "noslip"
    headroom: Positive = 10.0  # how far the box reaches above the highest ground, m
    release: tuple[ReleaseArea, ...]

    @model_validator(mode="after")
    def _some_release(self):
        if not self.release:
            raise ValueError("release = []: give at least one [[geometry.release]]")
        return self


Geometry = Annotated[Union[TankGeometry, DamBreakGeometry, ChannelGeometry, SlopeLayerGeometry,
                           FlumeGeometry, WallsGeometry, TerrainGeometry],
                     Field(discriminator="type")]


class Structure(Section):
    """What every ``[[structures]]`` has: a name (its wall's, in forces.csv), a wall rule
    and, for the impact coefficient, the x of a flume's gauge upstream of it
    (``analysis.impact``)."""

    name: str
    wall: WallKind = "noslip"
    gauge: float | None = None  # one of measurements.gauges, upstream of the structure, m


class BoxStructure(Structure):
    """A solid box (``geometry.shapes.Box``) in the case's frame: a block, a plate, a house."""

    shape: Literal["box"]
    centre: Vector  # m
    size: Vector  # its lengths along its own axes, m
    yaw: float = 0.0  # its turn about z, from x towards y, degrees


class CheckDamStructure(Structure):
    """A wall across a flume or a tank, normal to its bed, from the bed to the crest and
    into the side walls: a closed check dam, or with ``slits`` a slit dam of slits
    ``slit_width`` wide, from the bed to the crest, between piers of equal width, the
    outermost against the side walls."""

    shape: Literal["check_dam"]
    x: float  # its upstream face, m
    thickness: float  # along x, m
    height: float  # of the crest above the bed, m
    slits: int = Field(0, ge=0)
    slit_width: float | None = None  # m


class BafflesStructure(Structure):
    """A row of ``count`` blocks across a flume or a tank, equally spaced: the k-th centred
    at y = (k + 1/2) W / count, each ``size`` (along x, across y, height above the bed)."""

    shape: Literal["baffles"]
    x: float  # their upstream faces, m
    count: int = Field(ge=1)
    size: Vector  # m


class MeshStructure(Structure):
    """A closed triangle mesh from an STL, OBJ or PLY file (``io.meshes``), scaled, then
    turned about x, y and z in that order, then moved, in the case's frame."""

    shape: Literal["mesh"]
    file: str  # relative to the case file
    scale: float | Vector = 1.0  # about the mesh's origin; metres per mesh unit
    rotation: Vector = (0.0, 0.0, 0.0)  # degrees about x, then y, then z
    translation: Vector = (0.0, 0.0, 0.0)  # m


StructureSection = Annotated[Union[BoxStructure, CheckDamStructure, BafflesStructure,
                                   MeshStructure], Field(discriminator="shape")]


class Inflow(Section):
    """Inlet conveyor at x = 0 moving at ``velocity``; give exactly one of ``discharge``,
    ``depth`` or ``hydrograph`` (a CSV file of time [s], discharge [m^3/s])."""

    velocity: Positive  # m/s
    discharge: float | None = Field(None, gt=0)  # m^3/s
    depth: float | None = Field(None, gt=0)  # m
    hydrograph: str | None = None  # path, relative to the case file
    layers: int = Field(4, ge=3, le=20)  # inlet lattice layers upstream of x = 0

    @model_validator(mode="after")
    def _one_source(self):
        given = [k for k in ("discharge", "depth", "hydrograph") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError("give exactly one of discharge, depth or hydrograph"
                             + (f" (got {', '.join(given)})" if given else ""))
        return self


class Bed(Section):
    """A friction law on the bed: the free-slip walls that carry the flow's weight
    (``boundaries.bed_friction``). Voellmy: tau_b = mu sigma_n + rho g |u|^2 / xi; Coulomb:
    tau_b = mu sigma_n (xi -> infinity)."""

    law: Literal["voellmy", "coulomb"]
    mu: float = Field(ge=0)  # friction coefficient, -
    xi: float | None = Field(None, gt=0)  # turbulent friction coefficient, m/s^2 (Voellmy)
    # sigma_n: the pressure continued to the bed, or at least the weight standing on it there
    normal_stress: Literal["overburden", "pressure"] = "overburden"

    @model_validator(mode="after")
    def _xi_with_voellmy(self):
        if self.law == "voellmy" and self.xi is None:
            raise ValueError('law = "voellmy" needs xi, the turbulent friction in m/s^2')
        if self.law == "coulomb" and self.xi is not None:
            raise ValueError('xi is Voellmy\'s turbulent friction; law = "coulomb" has none')
        return self


class Measurements(Section):
    gauges: tuple[float, ...] = ()  # x of gauge stations (depth, mean velocity), m
    profile_station: float | None = None  # x of the velocity-profile station, m
    profile_times: tuple[float, ...] = ()  # s
    planview_times: tuple[float, ...] = ()  # s


class Particles(Section):
    d0: Positive  # particle spacing (diameter), m
    re: float = Field(2.4, gt=1.0, le=4.0)  # radius of influence in units of d0


class Fluid(Section):
    density: Positive = 1000.0  # kg/m^3


def _law_of(value: Any) -> str:
    if isinstance(value, dict):
        return value.get("law", "newtonian")
    return getattr(value, "law", "newtonian")


def rheology_section(laws: dict) -> Any:
    """The [rheology] section: the settings of whichever of ``laws`` it names."""
    return Annotated[Union[tuple(Annotated[law.settings, Tag(name)]
                                 for name, law in laws.items())], Discriminator(_law_of)]


class Gravity(Section):
    magnitude: float = Field(9.81, ge=0)  # m/s^2
    slope_deg: float = Field(0.0, ge=0, lt=90)  # bed inclination; x runs down the slope
    body_force: tuple[float, float, float] = (0.0, 0.0, 0.0)  # extra acceleration, m/s^2

    def vector(self) -> tuple[float, float, float]:
        theta = math.radians(self.slope_deg)
        g = (self.magnitude * math.sin(theta), 0.0, -self.magnitude * math.cos(theta))
        return tuple(a + b for a, b in zip(g, self.body_force))


class Numerics(Section):
    sound_speed: Positive = 22.0  # numerical sound speed c0, m/s
    pressure_gradient: Literal["min_pressure", "sum", "sum_minus_min"] = "min_pressure"
    collision_distance: float = Field(0.9, gt=0, lt=1.0)  # in units of d0
    restitution: float = Field(0.2, ge=0, le=1)
    # How a wall particle acts on a fluid particle in a collision and in the pressure
    # gradient: "normal", along the normal of its wall (a smooth wall), or "pair", along the
    # line between the two (the textbook rule: a lattice-rough wall). docs/method.md.
    wall_collision: Literal["normal", "pair"] = "normal"
    wall_pressure: Literal["normal", "pair", "renormalised"] = "normal"
    wall_particle_pressure: Literal["density", "fluid"] = "density"
    # What the fluid's number density, pressure gradient and wall collisions take the walls
    # from: "particles", the wall particles on the lattice, or "surface", the walls' surfaces
    # (their signed distance and normal, physics.wall_surface). docs/walls.md.
    wall_model: Literal["particles", "surface"] = "particles"

    @model_validator(mode="after")
    def _wall_switches_of_the_model(self):
        particle_rules = {"wall_collision": "normal", "wall_pressure": "normal",
                          "wall_particle_pressure": "density"}
        set_here = [f"{k} = {getattr(self, k)!r}" for k, v in particle_rules.items()
                    if getattr(self, k) != v]
        if self.wall_model == "surface" and set_here:
            raise ValueError(f"{', '.join(set_here)}: a rule of the wall particles, which "
                             f"wall_model = 'surface' does not use; leave it out, or use "
                             f"wall_model = 'particles'")
        return self
    # How two moving particles closer than the collision distance are kept apart: "velocity",
    # they exchange the approaching part of their relative velocity (the textbook's rule);
    # "position", they are moved apart and exchange no momentum; "fluctuation", they are moved
    # apart and exchange the approaching part of their velocity about the pair's linear
    # velocity field. docs/method.md, "Collisions in a sheared flow".
    fluid_collision: Literal["velocity", "position", "fluctuation"] = "velocity"
    courant_acoustic: float = Field(0.2, gt=0, le=1)
    courant_advective: float = Field(0.2, gt=0, le=1)
    courant_viscous: float = Field(0.15, gt=0, le=0.35)
    fixed_dt: float | None = Field(None, gt=0)  # s; replaces the limits when given
    neighbour_skin: float = Field(0.3, ge=0, le=2.0)  # in units of d0
    # Where the step runs: "cpu" (numba, every core) or "cuda" (an NVIDIA GPU through
    # numba-cuda: pip install debrismps[cuda]; docs/gpu.md).
    backend: Literal["cpu", "cuda"] = "cpu"


class Time(Section):
    end_time: Positive  # s


class Output(Section):
    interval: Positive = 0.05  # s between particle snapshots
    timeseries_interval: float | None = Field(None, gt=0)  # s; default interval / 10
    snapshots: bool = True
    checkpoint_interval: float | None = Field(None, gt=0)  # s; default 10 x interval
    checkpoints_kept: int = Field(3, ge=1, le=100)
    # forces.csv: the force and moment on each named wall (analysis.wall_loads; CPU backend),
    # the mean of the steps sampled in each time-series interval
    wall_forces: bool = False
    wall_force_every: int = Field(5, ge=1)  # sample every this many steps (docs/walls.md: cost)
    moment_point: tuple[float, float, float] = (0.0, 0.0, 0.0)  # m; the moments are about it
    # maps/: a terrain's hazard maps (io.maps), sampled every map_interval (default the time
    # series'), on cells of map_cell (default the DEM's cell, at least 2 d0); a cell is reached
    # where its depth is map_threshold (default two particles' volume over the cell's area)
    maps: bool = True
    map_interval: float | None = Field(None, gt=0)  # s
    map_cell: float | None = Field(None, gt=0)  # m
    map_threshold: float | None = Field(None, gt=0)  # m


class Case(Section):
    """A whole case file."""

    case: CaseInfo = CaseInfo()
    geometry: Geometry
    particles: Particles
    fluid: Fluid = Fluid()
    rheology: rheology_section(LAWS) = LAWS["newtonian"].settings()
    gravity: Gravity = Gravity()
    numerics: Numerics = Numerics()
    time: Time
    output: Output = Output()
    inflow: Inflow | None = None
    bed: Bed | None = None
    measurements: Measurements = Measurements()
    structures: tuple[StructureSection, ...] = ()
    _hydrograph: Any = PrivateAttr(None)  # the inflow's, read once when the case is checked
    _dem: Any = PrivateAttr(None)  # a terrain's, read once when the case is checked
    _releases: Any = PrivateAttr(None)  # and its release areas
    _structures: Any = PrivateAttr(())  # the structures' solids, made once when checked

    @model_validator(mode="after")
    def _wall_forces_on_the_cpu(self):
        if self.output.wall_forces and self.numerics.backend != "cpu":
            raise ValueError(f'output.wall_forces = true: the wall loads are measured on the CPU '
                             f'backend only (docs/walls.md), not numerics.backend = '
                             f'"{self.numerics.backend}"; run on "cpu" or set '
                             f'output.wall_forces = false')
        return self

    @model_validator(mode="after")
    def _gauges_across_a_width(self):
        if self.measurements.gauges and self.geometry.type in ("walls", "terrain"):
            raise ValueError("measurements.gauges average across a channel's width, and a "
                             f'geometry.type = "{self.geometry.type}" has none; leave gauges '
                             f'out')
        return self

    @model_validator(mode="after")
    def _bed_law_on_a_free_slip_bed(self):
        if self.bed is None:
            return self
        if self.geometry.type == "walls":
            if not any(w.wall == "slip" for w in self.geometry.walls):
                raise ValueError(f'bed.law = "{self.bed.law}" acts on the free-slip walls, and '
                                 f'this case has none: give the bed\'s [[geometry.walls]] '
                                 f'wall = "slip"')
            return self
        key = "bed" if hasattr(self.geometry, "bed") else "wall"
        kind = getattr(self.geometry, key, None)
        if kind != "slip":
            raise ValueError(f'bed.law = "{self.bed.law}" acts on a free-slip bed, and this '
                             f'case has none (geometry.{key} = "{kind}"): a no-slip bed already '
                             f'holds the fluid; give geometry.{key} = "slip"')
        return self

    def bulk_density(self) -> float:
        """The density of the flowing material (the law's: the fluid's, or a grain-water
        mixture's)."""
        return self.rheology.bulk_density(self.fluid.density)

    def inflow_hydrograph(self):
        """The inflow discharge as a function of time (``boundaries.Hydrograph``)."""
        from .boundaries.hydrograph import Hydrograph
        if self._hydrograph is not None:
            return self._hydrograph
        f = self.inflow
        if f.hydrograph is not None:
            return Hydrograph.from_csv(Path(f.hydrograph))
        width = round(self.geometry.width / self.particles.d0) * self.particles.d0
        discharge = f.discharge if f.discharge is not None else f.depth * f.velocity * width
        return Hydrograph.constant(discharge)

    @model_validator(mode="after")
    def _resolvable(self):
        d0 = self.particles.d0
        for name, value in _resolved_lengths(self.geometry).items():
            if value < 2 * d0:
                raise ValueError(f"geometry.{name} = {value} m is less than two particles "
                                 f"across at d0 = {d0} m")
        along = [a for a, p in zip("xyz", getattr(self.geometry, "periodic", ())) if p]
        for k, w in enumerate(getattr(self.geometry, "walls", ())):
            if w.shape == "box" and along:
                _box_spans_periodic_axes(w, along, self.geometry.lower, self.geometry.upper,
                                         BOX_MARGIN * d0)
            if w.shape == "box" and min(w.size) < d0:
                raise ValueError(f"geometry.walls[{k}] ({w.name!r}): size = {list(w.size)} m "
                                 f"is thinner than one particle layer at d0 = {d0} m, and "
                                 f"might hold no wall particle; give every size >= d0")
        cutoff = (self.particles.re + self.numerics.neighbour_skin) * d0
        from .geometry.lattice import lattice_period  # the geometry package reads cases
        rotation = getattr(self.geometry, "lattice_rotation", (1, 0, 0, 0))
        period = lattice_period(rotation)
        for axis, length in _periodic_lengths(self.geometry).items():
            count = round(length / d0)
            if self.geometry.type == "walls" and not math.isclose(count * d0, length,
                                                                  rel_tol=1e-9):
                raise ValueError(f"geometry.{axis} = {length:.6g} m is periodic and must be a "
                                 f"whole number of particles, not {length / d0:.4g} d0 at "
                                 f"d0 = {d0} m: the lattice meets itself across it")
            if count % period:
                fits = [k * period * d0 for k in (max(1, count // period), count // period + 1)]
                raise ValueError(
                    f"geometry.{axis} = {length} m is {count} particles at d0 = {d0} m; the "
                    f"lattice turned by geometry.lattice_rotation = {list(rotation)} repeats "
                    f"over {period} d0 = {period * d0:.6g} m, so the periodic {axis} must be a "
                    f"whole multiple of it (e.g. {fits[0]:.6g} or {fits[1]:.6g} m)")
            if length < 2 * cutoff:
                raise ValueError(
                    f"geometry.{axis} = {length} m is periodic and must be at least twice the "
                    f"neighbour cutoff (re + skin) d0 = {cutoff:.4g} m, i.e. >= {2 * cutoff:.4g} m")
        return self

    @model_validator(mode="after")
    def _terrain(self):
        g = self.geometry
        if g.type != "terrain":
            return self
        if self.gravity.slope_deg != 0.0:
            raise ValueError(f"gravity.slope_deg = {self.gravity.slope_deg}: a terrain is in the "
                             f"z-up frame, where gravity is (0, 0, -g) and the DEM gives the "
                             f"slopes; leave slope_deg out")
        from .geometry.terrain import columns_without_ground, releases_of  # reads cases
        from .io.dem import DemError, read_dem
        from .io.release_areas import ReleaseFileError
        d0 = self.particles.d0
        try:
            dem = read_dem(g.dem, g.crop, d0)
        except DemError as error:
            raise ValueError(f"geometry.dem: {error}") from None
        width, length = dem.extent
        if min(width, length) < 2 * d0:
            raise ValueError(f"geometry.dem: the terrain is {width:.6g} by {length:.6g} m, less "
                             f"than two particles across at d0 = {d0} m")
        west, south = dem.origin[:2]
        releases = []
        for k, area in enumerate(g.release):
            try:
                found = releases_of(area, dem)
            except ReleaseFileError as error:
                raise ValueError(f"geometry.release[{k}].file: {error}") from None
            for release in found:
                holes, columns = columns_without_ground(release, dem, d0)
                if holes:
                    raise ValueError(f"geometry.release[{k}]: {holes} of the {columns} "
                                     f"particle columns inside it lie over cells of the DEM "
                                     f"without data (nodata): the release would fall through; "
                                     f"fill the DEM there, or move the polygon")
                lo_x, lo_y, hi_x, hi_y = release.polygon.bounds
                if hi_x <= 0.0 or hi_y <= 0.0 or lo_x >= width or lo_y >= length:
                    raise ValueError(f"geometry.release[{k}]: a polygon lies outside the "
                                     f"terrain, which covers x {west:.6g} to "
                                     f"{west + width:.6g}, y {south:.6g} to "
                                     f"{south + length:.6g} in the DEM's coordinates")
            releases += found
        self._dem = dem
        self._releases = releases
        return self

    def terrain_releases(self) -> list:
        """A terrain's release areas (``geometry.terrain.Release``, local coordinates), one
        per polygon, as the case's check read them."""
        return self._releases

    @model_validator(mode="after")
    def _maps_of_a_terrain(self):
        given = [k for k in ("map_interval", "map_cell", "map_threshold")
                 if getattr(self.output, k) is not None]
        if given and self.geometry.type != "terrain":
            raise ValueError(f"output.{given[0]}: hazard maps are drawn over a terrain, and "
                             f'geometry.type = "{self.geometry.type}" has none; leave it out')
        return self

    def map_cell(self) -> float:
        """The hazard maps' cell size: ``output.map_cell``, or the DEM's cell, at least 2 d0."""
        if self.output.map_cell is not None:
            return self.output.map_cell
        return max(self._dem.dx, self._dem.dy, 2.0 * self.particles.d0)

    def terrain_dem(self):
        """A terrain's DEM (``io.dem.Dem``), as the case's check read it."""
        return self._dem

    # After _resolvable: a flume less than a particle wide has no inflow section to divide by.
    @model_validator(mode="after")
    def _flume_and_inflow(self):
        g = self.geometry
        if (g.type == "flume") != (self.inflow is not None):
            raise ValueError("a flume needs an [inflow] section, and only a flume takes one"
                             f" (geometry.type = {g.type!r})")
        if self.inflow is None:
            return self
        try:
            hydrograph = self.inflow_hydrograph()
        except (OSError, ValueError) as error:
            raise ValueError(f"inflow.hydrograph: {error}") from None
        self._hydrograph = hydrograph
        if hydrograph.times[0] >= self.time.end_time:
            raise ValueError(f"inflow.hydrograph: its first time, {hydrograph.times[0]:.6g} s, is "
                             f"not before the end of the run (time.end_time = "
                             f"{self.time.end_time} s): its times are seconds from the start of "
                             f"the run")
        d0 = self.particles.d0
        width = round(g.width / d0) * d0
        depth = hydrograph.peak / self.inflow.velocity / width  # inf, not an error, at 1e-300
        if depth > g.side_wall_height:
            raise ValueError(f"the inflow is {depth:.4g} m deep (discharge {hydrograph.peak:.4g} "
                             f"m^3/s at {self.inflow.velocity} m/s over {width:.4g} m), deeper than "
                             f"geometry.side_wall_height = {g.side_wall_height} m")
        if depth < d0:
            raise ValueError(f"the inflow is {depth:.3g} m deep, less than one particle "
                             f"(d0 = {d0} m)")
        return self

    # After _terrain and _flume_and_inflow: a structure is placed in the geometry they check.
    @model_validator(mode="after")
    def _structures_in_the_geometry(self):
        if not self.structures:
            return self
        from .geometry.names import base_wall_names  # the geometry package reads cases
        from .geometry.structures import structure_solid
        g, d0 = self.geometry, self.particles.d0
        if g.type in ("channel", "slope_layer"):
            raise ValueError(f'structures: geometry.type = "{g.type}" is periodic along the '
                             f'flow, on a turned lattice; put structures in a flume, a tank, '
                             f'a walls or a terrain case')
        if getattr(g, "periodic_y", False) or any(getattr(g, "periodic", ())):
            raise ValueError("structures: the geometry is periodic, and a structure's surface "
                             "is not continued across the seam; give a geometry without "
                             "periodic axes")
        names = [s.name for s in self.structures]
        taken = set(base_wall_names(self))
        for k, structure in enumerate(self.structures):
            name = structure.name
            if name in taken or names.count(name) > 1:
                raise ValueError(f"structures[{k}]: the name {name!r} is taken (walls: "
                                 f"{', '.join(sorted(taken | set(names[:k])))}); each "
                                 f"structure needs a name of its own (forces.csv reports it)")
            if structure.gauge is not None:
                if structure.gauge not in self.measurements.gauges:
                    raise ValueError(f"structure {name!r}: gauge = {structure.gauge} m is not "
                                     f"one of measurements.gauges "
                                     f"{list(self.measurements.gauges)}; add it there")
                if not self.output.wall_forces:
                    raise ValueError(f"structure {name!r}: the impact coefficient at gauge = "
                                     f"{structure.gauge} m divides the force on it; set "
                                     f"output.wall_forces = true")
        solids = []
        for structure in self.structures:
            solid = structure_solid(structure, g, d0)
            low, high = solid.bounds()
            lower, upper = self._structure_room()
            if np.any(high <= lower) or np.any(low >= upper):
                raise ValueError(f"structure {structure.name!r} spans "
                                 f"[{', '.join(f'{v:.4g}' for v in low)}] to "
                                 f"[{', '.join(f'{v:.4g}' for v in high)}] m, outside the "
                                 f"geometry's [{', '.join(f'{v:.4g}' for v in lower)}] to "
                                 f"[{', '.join(f'{v:.4g}' for v in upper)}] m")
            if g.type == "flume" and low[0] < 0.0:
                raise ValueError(f"structure {structure.name!r} reaches x = {low[0]:.4g} m, "
                                 f"upstream of the inflow plane x = 0 (the inlet conveyor "
                                 f"lies there); place it downstream of x = 0")
            solids.append(solid)
        self._structures = tuple(solids)
        return self

    def _structure_room(self) -> tuple[np.ndarray, np.ndarray]:
        """Where a structure may stand: the geometry's extent, in the case's frame."""
        g = self.geometry
        if g.type == "walls":
            return np.asarray(g.lower), np.asarray(g.upper)
        if g.type == "terrain":
            width, length = self._dem.extent
            return np.array([0.0, 0.0, -np.inf]), np.array([width, length, np.inf])
        height = g.side_wall_height if g.type == "flume" else g.height
        return np.zeros(3), np.array([g.length, g.width, height])

    def structure_solids(self) -> tuple:
        """The structures' solids (``geometry.shapes``), as the case's check made them."""
        return self._structures

# The laws ``Case`` itself admits: with no other law registered a case is a ``Case``, which
# pickles by reference (the sweeps send cases to Dask workers).
LAWS_AT_IMPORT = dict(LAWS)


def case_model() -> type[Case]:
    """``Case`` with the [rheology] of every law registered now (``rheology.registry``): a
    law registered after this module was imported is known to the next case parsed."""
    try:
        laws = registered_laws()
    except LawRegistryError as error:
        raise CaseError(str(error)) from None
    return _case_model(tuple(laws.items()))


@functools.cache
def _case_model(laws: tuple) -> type[Case]:
    if dict(laws) == LAWS_AT_IMPORT:
        return Case
    return create_model("Case", __base__=Case, __module__=__name__,
                        rheology=(rheology_section(dict(laws)), LAWS["newtonian"].settings()))


def _resolved_lengths(geometry) -> dict[str, float]:
    names = {"tank": ("length", "width", "fluid_depth"),
             "dam_break": ("length", "width", "column_length", "column_height"),
             "channel": ("length", "width", "gap"),
             "slope_layer": ("length", "width", "depth"),
             "flume": ("length", "width", "side_wall_height"),
             "walls": (), "terrain": ("headroom",)}[geometry.type]
    lengths = {n: getattr(geometry, n) for n in names}
    if geometry.type == "walls":
        lengths.update({f"upper - lower along {axis}": hi - lo
                        for axis, lo, hi in zip("xyz", geometry.lower, geometry.upper)})
        lengths.update({f"walls[{k}].radius": w.radius  # a bowl's curvature resolved
                        for k, w in enumerate(geometry.walls) if w.shape == "paraboloid"})
    return lengths


def _periodic_lengths(geometry) -> dict[str, float]:
    if geometry.type in ("channel", "slope_layer"):
        return {"length": geometry.length, "width": geometry.width}
    if geometry.type == "walls":
        return {f"upper - lower along {axis}": hi - lo for axis, lo, hi, p
                in zip("xyz", geometry.lower, geometry.upper, geometry.periodic) if p}
    return {"width": geometry.width} if getattr(geometry, "periodic_y", False) else {}


# --- loading -------------------------------------------------------------------------------

def _models_in(annotation) -> list[type[BaseModel]]:
    """The models an annotation admits: a model, or the members of a union of models."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    return [m for arg in typing.get_args(annotation) for m in _models_in(arg)]


def _tag_of(model: type[BaseModel]) -> str | None:
    """The discriminator value of a union member (its ``type``, ``law`` or ``shape``
    literal)."""
    for name in ("type", "law", "shape"):
        if name in model.model_fields:
            return typing.get_args(model.model_fields[name].annotation)[0]
    return None


def _walk(loc: tuple, root: type[BaseModel]) -> tuple[list, list[type[BaseModel]]]:
    """The keys of an error's location without the discriminator values pydantic puts in
    after a union (``geometry.walls.3.size``, not ``geometry.walls.walls.3.box.size``), and
    the models the location leads into."""
    keys: list = []
    candidates: list[type[BaseModel]] = [root]
    for part in loc:
        if isinstance(part, int):  # an item of a list: the same models
            keys.append(part)
            continue
        tagged = [m for m in candidates if _tag_of(m) == part]
        if len(candidates) > 1 and tagged:
            candidates = tagged
            continue
        keys.append(part)
        owning = [m for m in candidates if part in m.model_fields]
        candidates = _models_in(owning[0].model_fields[part].annotation) if owning else []
    return keys, candidates


def format_validation_error(error: ValidationError, root: type[BaseModel] | None = None) -> str:
    """One line per error: the dotted key, what is wrong, the value given; ``root`` is the
    model validated (default: a case file)."""
    root = root or case_model()
    lines = []
    for item in error.errors():
        loc, _ = _walk(item["loc"], root)
        key = ".".join(str(p) for p in loc) or f"({root.__name__.lower()})"
        value = item.get("input")
        if item["type"] == "extra_forbidden":
            message = "is not a known key"
            _, owners = _walk(item["loc"][:-1], root)
            if len(owners) == 1:
                owner = owners[0]
                close = difflib.get_close_matches(str(loc[-1]), list(owner.model_fields), n=1)
                allowed = ", ".join(owner.model_fields)
                message += (f"; did you mean '{close[0]}'?" if close else "") + \
                    f" (allowed: {allowed})"
            lines.append(f"{key}: {message}")
            continue
        message = item["msg"].removeprefix("Value error, ")
        shown = "" if isinstance(value, dict) or value is None else f" (got {value!r})"
        lines.append(f"{key}: {message}{shown}")
    return "\n".join(lines)


def set_override(raw: dict, dotted: str, value: Any) -> None:
    section, _, key = dotted.partition(".")
    raw.setdefault(section, {})
    if not isinstance(raw[section], dict):
        raise CaseError(f"{section}: must be a table")
    raw[section][key] = value


def parse_assignment(text: str) -> tuple[str, Any]:
    """``section.key=VALUE`` from a command line: the value read as TOML (``0.002``,
    ``[0.5, 1.0]``, ``true``, ``"sum"``), or else taken as a bare string (``sum``)."""
    key, equals, value = text.partition("=")
    key = key.strip()
    if not equals or key.count(".") != 1 or not all(key.split(".")):
        raise CaseError(f"--set {text!r}: write section.key=VALUE, e.g. rheology.d_m=0.002")
    try:
        return key, tomllib.loads(f"value = {value}")["value"]
    except tomllib.TOMLDecodeError:
        return key, value.strip()


def format_assignment(key: str, value: Any) -> str:
    """The ``--set`` argument that ``parse_assignment`` reads back as the same value (JSON
    numbers, strings, booleans and arrays are TOML too; floats keep every bit)."""
    return f"{key}={json.dumps(value)}"


def parse_case(raw: dict, source: str = "case") -> Case:
    model = case_model()
    try:
        case = validate_strictly(model, raw)
    except ValidationError as error:
        raise CaseError(f"{source} is not a valid case:\n"
                        f"{format_validation_error(error, model)}") from None
    check_memory(case)
    return case


# The values that name a data file, relative to the case file: (section, key), or (section,
# array, key) for the key of each table of an array of tables. Resolved when a case is
# loaded, copied with it by ``debrismps examples copy``, and part of the case's identity by
# their content (``data_files``).
FILE_KEYS = (("inflow", "hydrograph"), ("geometry", "dem"), ("geometry", "release", "file"),
             ("structures", "file"))


def file_values(table: dict) -> list[tuple[str, dict, str]]:
    """(dotted key, the table that holds it, key) of each data file a case table (raw, or a
    case's ``model_dump``) names; an array of tables on the way is walked table by table."""
    def walk(holder, path: tuple, dotted: str) -> list:
        if isinstance(holder, (list, tuple)):
            return [found for k, item in enumerate(holder)
                    for found in walk(item, path, f"{dotted}[{k}]")]
        if not isinstance(holder, dict):
            return []
        key, *rest = path
        name = f"{dotted}.{key}" if dotted else key
        if rest:
            return walk(holder.get(key), tuple(rest), name)
        return [(name, holder, key)] if isinstance(holder.get(key), str) else []

    return [found for path in FILE_KEYS for found in walk(table, path, "")]


def data_files(table: dict) -> dict[str, dict[str, str]]:
    """The data files a case table (raw, or a case's ``model_dump``) names, by dotted key:
    each one's path and the SHA-256 of its content ("missing" where it cannot be read)."""
    return {dotted: {"path": holder[key], "sha256": file_digest(Path(holder[key]))}
            for dotted, holder, key in file_values(table)}


def file_digest(path: Path) -> str:
    digest = hashlib.sha256()
    try:
        with open(path, "rb") as stream:
            while block := stream.read(1 << 20):
                digest.update(block)
    except OSError:
        return "missing"
    return digest.hexdigest()


def load_case(path: str | os.PathLike, overrides: dict[str, Any] | None = None) -> Case:
    return parse_case(read_case_table(path, overrides), source=f"case file {str(path)!r}")


def read_toml(path: Path, what: str) -> dict:
    """The table of a TOML file; a missing, non-UTF-8 or malformed file is a CaseError
    naming ``what`` it should have been."""
    if not path.is_file():
        raise CaseError(f"{what} {str(path)!r} does not exist or is not a file")
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise CaseError(f"{what} {str(path)!r} is not UTF-8 text") from None
    except tomllib.TOMLDecodeError as error:
        raise CaseError(f"{what} {str(path)!r} is not valid TOML: {error}") from None


def read_case_table(path: str | os.PathLike, overrides: dict[str, Any] | None = None) -> dict:
    """The TOML table of a case file with ``overrides`` (dotted keys) applied and the
    paths of ``FILE_KEYS`` made absolute: everything a case is made from, before validation."""
    path = Path(path)
    raw = read_toml(path, "case file")
    for dotted, value in (overrides or {}).items():
        if value is not None:
            set_override(raw, dotted, value)
    for dotted, table, key in file_values(raw):
        try:
            table[key] = str((path.parent / table[key]).resolve())
        except (OSError, ValueError) as error:  # a NUL byte, a loop of links
            raise CaseError(f"case file {str(path)!r}: {dotted} = {table[key]!r} is not a "
                            f"path: {error}") from None
    return raw


# --- size and memory -----------------------------------------------------------------------

BYTES_PER_PARTICLE = 1200  # state, scratch, stress tensors and a neighbour list of ~90 pairs
WALL_LAYERS = 3


def estimate_particles(case: Case) -> float:
    """Fluid plus wall particles, from the geometry and the structures, without building
    anything. Counted in floats from sizes in units of d0, so that a vanishing d0 gives an
    infinite count (refused by ``check_memory``), not an overflow."""
    return _geometry_particles(case) + _structure_particles(case)


def _structure_particles(case: Case) -> float:
    """The lattice points of each structure's solid (its volume over d0^3) by the share of
    its box within reach of the fluid, three layers past the geometry (a walls geometry's
    fluid box): a structure's particles are points of its solid, those under its surface (all
    of them, in a plate or a dam a few layers thick), and the geometry's walls hold the rest."""
    if not case.structures:
        return 0.0
    d0 = case.particles.d0
    total = 0.0
    g = case.geometry
    lower, upper = ((np.asarray(g.fluid_lower), np.asarray(g.fluid_upper))
                    if g.type == "walls" else case._structure_room())
    walls = WALL_LAYERS * d0
    for solid in case.structure_solids():
        low, high = solid.bounds()
        inside = np.minimum(high, upper + walls) - np.maximum(low, lower - walls)
        share = float(np.prod(np.clip(inside / (high - low), 0.0, 1.0)))
        total += share * solid.volume() / d0**3
    return total


def _geometry_particles(case: Case) -> float:
    g = case.geometry
    d0 = case.particles.d0

    def across(length: float) -> float:  # particles along a length, as the builders round
        return float(np.rint(length / d0))

    def volume(cubic_metres: float) -> float:
        return float(np.rint(cubic_metres / d0 / d0 / d0))

    if g.type == "terrain":
        from .geometry.terrain import estimate_terrain_particles
        return estimate_terrain_particles(case.terrain_dem(), case.terrain_releases(), d0,
                                          g.headroom)
    if g.type == "walls":
        from .geometry.walls import estimate_particles as walls_estimate
        return walls_estimate([w.solid() for w in g.walls], g.lower, g.upper, g.periodic,
                              g.fluid_lower, g.fluid_upper, d0, g.fluid_cylinder)
    fx, fy, fz = g.fluid_box()
    fluid = across(fx) * across(fy) * across(fz)
    t = WALL_LAYERS * d0
    if g.type == "flume":
        inflow = case.inflow
        depth = (inflow.depth if inflow.depth is not None
                 else (inflow.discharge or 0.1) / inflow.velocity / g.width)
        depth = max(depth, g.initial_depth)
        fluid = volume(g.length * g.width * min(depth, g.side_wall_height))
        # the walls reach upstream under the inlet conveyor and three layers beyond it
        length = g.length + (inflow.layers + WALL_LAYERS) * d0
        walls = volume(length * ((g.width + 2 * t) * t + 2 * t * g.side_wall_height))
        return fluid + walls
    if g.type in ("channel", "slope_layer"):
        plates = 2 if g.type == "channel" else 1
        walls = plates * across(g.length) * across(g.width) * WALL_LAYERS
    else:
        wy = 0.0 if g.periodic_y else 2 * t
        outer = (g.length + 2 * t) * (g.width + wy) * (g.height + t)
        walls = volume(outer - g.length * g.width * g.height)
    return fluid + walls


def available_memory() -> int:
    try:
        with open("/proc/meminfo") as handle:
            for line in handle:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


def check_memory(case: Case) -> None:
    particles = estimate_particles(case)
    need = particles * BYTES_PER_PARTICLE
    have = available_memory()
    if need > 0.8 * have:
        raise CaseError(
            f"particles.d0 = {case.particles.d0} m gives about {particles:.3g} particles, "
            f"which needs about {need / 2**30:.1f} GiB; this machine has {have / 2**30:.1f} GiB "
            f"available. Use a larger d0 or a smaller geometry.")
