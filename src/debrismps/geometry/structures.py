"""Structures (``[[structures]]``): check dams, slit dams, baffles, blocks and meshes, each a
named wall added to any geometry on the same lattice.

A structure is a solid shape (``shapes``: a box, a union of boxes, a trimesh mesh). Its wall
particles are the lattice points (i + 1/2) d0 with -3 d0 < d <= 0 under its surface, as
``geometry.walls`` makes them, and where a structure meets a wall of the geometry (a dam on
the bed and against the side walls) a point belongs to the one it lies deepest behind, the
geometry's on a tie: the geometry's walls are the case's ``base_wall_shapes``. So a dam's
face reaches down to the bed's surface and its particles under the bed are the bed's, and
the bed's particles under the dam that lie deeper behind the dam's faces are the dam's. The
fluid inside a structure at t = 0 is removed. A first-layer particle stands for d0^2 of its
surface (``ParticleState.wall_area``), none where its foot lies behind another wall or
structure, half on its surface (``walls._on_its_face``), and the bed's first layer under a
dam stands for none of the bed: the loads integrate the wetted surfaces only.

The built-in shapes span a flume's or a tank's lattice width W (its side walls' surfaces at
y = 0 and y = W) and stand on its bed z = 0, normal to it; each reaches three layers into the
side walls and the bed, so that no gap opens at its foot or its sides.
"""

from __future__ import annotations

import numpy as np

from ..kinds import Kind
from ..state import ParticleState
from .lattice import lattice_counts
from .shapes import Box, Mesh, Union
from .tank import TIE, WALL_LAYERS
from .walls import WALL_KINDS, _index_range, _on_its_face, first_layer_areas

ACROSS = ("flume", "tank", "dam_break")  # the geometries with a width W and a bed z = 0
# A mesh's grid for the walls by their surface: its spacing, and how far it reaches past the
# mesh, in d0 (past the reach of any particle's walls, re + d0/2 <= 4.5 d0)
GRID_SPACING = 0.5
GRID_MARGIN = 5.0


def lattice_width(geometry, d0: float) -> float:
    """The width W between the side walls' surfaces, as the builders round it."""
    return lattice_counts((geometry.width,), d0)[0] * d0


def structure_solid(section, geometry, d0: float):
    """The solid of a ``[[structures]]`` table (``case.Structure``), in the case's frame; a
    ValueError naming the structure where its numbers cannot make one."""
    name = section.name
    if section.shape == "box":
        if min(section.size) < d0:
            raise ValueError(f"structure {name!r}: size = {list(section.size)} m is thinner "
                             f"than one particle layer at d0 = {d0} m; give every size >= d0")
        return Box(section.centre, section.size, section.yaw)
    if section.shape == "mesh":
        return Mesh(_mesh_of(section, d0), GRID_SPACING * d0, GRID_MARGIN * d0)
    if geometry.type not in ACROSS:
        raise ValueError(f"structure {name!r}: shape = {section.shape!r} spans the width of a "
                         f"flume or a tank, and geometry.type = {geometry.type!r} has none; "
                         f"give a box or a mesh")
    width = lattice_width(geometry, d0)
    deep = WALL_LAYERS * d0
    if section.shape == "check_dam":
        t, h = section.thickness, section.height
        if min(t, h) < d0:
            raise ValueError(f"structure {name!r}: thickness = {t} m and height = {h} m must "
                             f"each be at least one particle layer (d0 = {d0} m)")
        centre_x, z_mid, tall = section.x + 0.5 * t, 0.5 * (h - deep), h + deep
        if section.slits == 0:
            if section.slit_width is not None:
                raise ValueError(f"structure {name!r}: slit_width is given, and slits = 0; "
                                 f"give the number of slits, or leave slit_width out")
            return Box((centre_x, 0.5 * width, z_mid), (t, width + 2 * deep, tall))
        if section.slit_width is None:
            raise ValueError(f"structure {name!r}: slits = {section.slits} needs slit_width")
        n, s = section.slits, section.slit_width
        pier = (width - n * s) / (n + 1)
        if s < d0 or pier < d0:
            raise ValueError(f"structure {name!r}: {n} slits {s} m wide across W = "
                             f"{width:.6g} m leave piers {pier:.4g} m wide; slits and piers "
                             f"must each be at least d0 = {d0} m")
        piers = []
        for k in range(n + 1):
            low = k * (pier + s) - (deep if k == 0 else 0.0)
            high = k * (pier + s) + pier + (deep if k == n else 0.0)
            piers.append(Box((centre_x, 0.5 * (low + high), z_mid), (t, high - low, tall)))
        return Union(tuple(piers))
    length, across, h = section.size
    if min(section.size) < d0:
        raise ValueError(f"structure {name!r}: size = {list(section.size)} m is thinner than "
                         f"one particle layer at d0 = {d0} m; give every size >= d0")
    pitch = width / section.count
    if across > pitch - d0:
        raise ValueError(f"structure {name!r}: {section.count} baffles {across} m across in "
                         f"W = {width:.6g} m leave gaps under d0 = {d0} m between them; give "
                         f"fewer or narrower ones, or a check_dam")
    blocks = tuple(Box((section.x + 0.5 * length, (k + 0.5) * pitch, 0.5 * (h - deep)),
                       (length, across, h + deep)) for k in range(section.count))
    return Union(blocks)


def _mesh_of(section, d0: float):
    """The structure's mesh, read, checked and placed (``io.meshes``)."""
    from ..io.meshes import MeshError, closed_solid, placed, read_mesh, thinnest_part
    name = section.name
    scale = np.broadcast_to(np.asarray(section.scale, dtype=np.float64), (3,))
    if np.any(scale <= 0):
        raise ValueError(f"structure {name!r}: scale = {section.scale} must be positive (a "
                         f"number, or one per axis)")
    try:
        mesh = closed_solid(read_mesh(section.file), f"the mesh {section.file!r}")
    except MeshError as error:
        raise ValueError(f"structure {name!r}: {error}") from None
    mesh = placed(mesh, scale, section.rotation, section.translation)
    thickness, where = thinnest_part(mesh)
    if thickness < (1.0 - 1e-6) * d0:
        raise ValueError(f"structure {name!r}: the mesh is {thickness:.4g} m thick at "
                         f"({', '.join(f'{c:.4g}' for c in where)}) m, thinner than one "
                         f"particle layer (d0 = {d0} m): the fluid might pass through it; "
                         f"thicken it to d0 or more, or use a finer d0")
    return mesh


def _lattice_points(lower, upper, d0: float) -> np.ndarray:
    axes = [(np.asarray(_index_range(lo, hi, d0, False)) + 0.5) * d0
            for lo, hi in zip(lower, upper)]
    return np.stack([g.ravel() for g in np.meshgrid(*axes, indexing="ij")], axis=1)


def _keys(position: np.ndarray, d0: float) -> np.ndarray:
    """One integer per lattice point: its indices (i, j, k) packed."""
    index = np.rint(position / d0 - 0.5).astype(np.int64) + (1 << 20)
    return (index[:, 0] << 42) | (index[:, 1] << 21) | index[:, 2]


def _near(position: np.ndarray, candidates: np.ndarray, solids, pad: float) -> np.ndarray:
    """The ``candidates`` (indices) whose positions lie within ``pad`` of the box around
    some solid."""
    near = np.zeros(len(candidates), dtype=bool)
    for solid in solids:
        low, high = solid.bounds()
        near |= np.all((position[candidates] >= low - pad)
                       & (position[candidates] <= high + pad), axis=1)
    return candidates[near]


def _depth_behind(shapes, points: np.ndarray) -> np.ndarray:
    """How deep each point lies behind the deepest of ``shapes`` (negative in front of all)."""
    if not shapes or not len(points):
        return np.full(len(points), -np.inf)
    return -np.min([s.distance(points)[0] for s in shapes], axis=0)


def add_structures(state: ParticleState, domain, base_shapes, solids, kinds, first_wall: int,
                   d0: float) -> ParticleState:
    """``state`` with the structures ``solids`` (kinds "slip" or "noslip") as walls
    ``first_wall``, ``first_wall`` + 1, ...: their wall particles added, the particles they
    take from the geometry and the fluid inside them removed. ``base_shapes`` are the
    geometry's walls (None for a wall without a shape of its own), by wall index."""
    base = [s for s in base_shapes if s is not None]
    found = []
    for k, solid in enumerate(solids):
        low, high = solid.bounds()
        margin = WALL_LAYERS * d0
        lower = np.maximum(low - margin, domain.lower)
        upper = np.minimum(high + margin, domain.upper)
        points = _lattice_points(lower, upper, d0)
        distances = np.stack([s.distance(points)[0] for s in solids])
        least = distances.min(axis=0)
        mine = np.argmax(distances <= least + TIE * d0, axis=0) == k  # the first of a tie
        shell = mine & (least <= TIE * d0) & (least > -WALL_LAYERS * d0)
        points, depth = points[shell], -least[shell]
        keep = depth > _depth_behind(base, points) + TIE * d0
        found.append((points[keep], depth[keep], k))
    position = np.concatenate([p for p, _, _ in found])
    depth = np.concatenate([d for _, d, _ in found])
    which = np.concatenate([np.full(len(p), k) for p, _, k in found])
    normal = np.zeros_like(position)
    for k, solid in enumerate(solids):
        normal[which == k] = solid.distance(position[which == k])[1]

    taken = np.isin(_keys(state.position, d0), _keys(position, d0))
    fluid = _near(state.position, np.flatnonzero(state.kind == Kind.FLUID), solids, d0)
    inside = fluid[_depth_behind(list(solids), state.position[fluid]) >= -TIE * d0]
    taken[inside] = True
    state.take(np.flatnonzero(~taken))

    shapes = [*base, *solids]
    own = len(base) + which
    area = np.where(depth < d0, d0 * d0, 0.0)
    first = area > 0
    area[first] *= _on_its_face(shapes, position[first], -depth[first], own[first],
                                normal[first], d0)
    flat = np.array([isinstance(s, (Box, Union)) for s in solids])
    area = first_layer_areas(area, -depth, normal, which, d0, flat)
    _cover_base(state, base_shapes, solids, d0)
    kind = np.array([WALL_KINDS[k] for k in kinds])[which]
    return ParticleState.concatenate([
        state, ParticleState.from_arrays(position, kind, normal=normal, wall=first_wall + which,
                                         wall_area=area)])


def _cover_base(state: ParticleState, base_shapes, solids, d0: float) -> None:
    """The geometry's first-layer wall particles whose foot on their wall's surface lies
    behind a structure stand for none of it, those on a structure's surface for half."""
    first = np.flatnonzero(state.wall_area > 0.0)
    foot = state.position[first].copy()
    for w, shape in enumerate(base_shapes):
        mine = state.wall[first] == w
        if shape is None or not np.any(mine):
            continue
        d, n = shape.distance(foot[mine])
        foot[mine] -= d[:, None] * n
    near = _near(foot, np.arange(len(first)), solids, d0)
    if not len(near):
        return
    d = np.min([s.distance(foot[near])[0] for s in solids], axis=0)
    share = np.where(d < -TIE * d0, 0.0, np.where(np.abs(d) <= TIE * d0, 0.5, 1.0))
    state.wall_area[first[near]] *= share


__all__ = ["add_structures", "structure_solid", "lattice_width"]
