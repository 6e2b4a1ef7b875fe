"""Structures' triangle meshes: an STL, OBJ or PLY file read with trimesh, checked to be a
closed solid, and placed by scale, rotation and translation.

A mesh is refused where it cannot be a wall: unreadable, empty, open (edges with one face:
holes, named by where they are), wound inconsistently, or enclosing no volume. One wound
inwards (negative volume) is turned outwards. A plate thinner than one particle layer (d0)
is refused too (``thinnest_part``: between faces within 30 degrees of parallel; a wedge's
edge is thin too, but no plate): no lattice point might lie in it, and the fluid would pass.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

THICKNESS_SAMPLES = 2000  # surface points where the thickness is measured
PARALLEL_DEG = 30.0  # faces within this of parallel bound a plate


class MeshError(ValueError):
    """A mesh file that is no closed solid; the message says what is wrong and where."""


def _where(points: np.ndarray, most: int = 3) -> str:
    return ", ".join("(" + ", ".join(f"{c:.4g}" for c in p) + ")" for p in points[:most])


def read_mesh(path: str | Path):
    """The mesh in ``path`` as one ``trimesh.Trimesh`` (the parts of a scene merged), as read."""
    import trimesh
    path = Path(path)
    if not path.is_file():
        raise MeshError(f"the mesh {str(path)!r} does not exist or is not a file")
    try:
        mesh = trimesh.load_mesh(path, process=True)
    except Exception as error:  # trimesh raises what its readers raise
        raise MeshError(f"the mesh {str(path)!r} is not a mesh trimesh can read "
                        f"({error})") from None
    if isinstance(mesh, trimesh.Scene):
        mesh = mesh.to_mesh()
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise MeshError(f"the mesh {str(path)!r} holds no triangles")
    return mesh


def closed_solid(mesh, source: str):
    """``mesh`` if it bounds a solid (turned outwards if wound inwards), else a MeshError
    naming what is wrong and where."""
    import trimesh
    edges = mesh.edges_sorted
    open_edges = trimesh.grouping.group_rows(edges, require_count=1)
    if len(open_edges):
        middles = mesh.vertices[edges[open_edges]].mean(axis=1)
        raise MeshError(f"{source} is open: {len(open_edges)} edges belong to one face only "
                        f"(holes at {_where(middles)}, mesh units); close the surface")
    if not mesh.is_watertight:
        raise MeshError(f"{source} is not watertight: some edges belong to more than two "
                        f"faces; give a closed surface of one solid")
    if not mesh.is_winding_consistent:
        raise MeshError(f"{source}: its faces are wound inconsistently, so inside and outside "
                        f"are undefined; fix the normals (e.g. trimesh's fix_normals)")
    if mesh.volume < 0:
        mesh = mesh.copy()
        mesh.invert()
    if not mesh.volume > 0:
        raise MeshError(f"{source} encloses no volume")
    return mesh


def placed(mesh, scale, rotation_deg, translation):
    """A copy of ``mesh`` scaled (a positive number, or one per axis) about its origin, turned by
    ``rotation_deg`` about x, then y, then z (degrees, right-handed, about the origin), then
    moved by ``translation``."""
    import trimesh
    mesh = mesh.copy()
    factors = np.broadcast_to(np.asarray(scale, dtype=np.float64), (3,))
    mesh.apply_transform(np.diag([*factors, 1.0]))
    for axis, angle in zip(np.eye(3), rotation_deg):
        if angle:
            mesh.apply_transform(trimesh.transformations.rotation_matrix(np.radians(angle),
                                                                         axis))
    mesh.apply_translation(translation)
    return mesh


def thinnest_part(mesh, samples: int = THICKNESS_SAMPLES, seed: int = 0):
    """(the least thickness of ``mesh`` at ``samples`` points of its surface and its faces'
    centres, where it is): from each point the ray into the solid along the inward normal,
    to the next face it meets that faces back within ``PARALLEL_DEG`` of it."""
    import trimesh
    points, faces = trimesh.sample.sample_surface_even(mesh, samples, seed=seed)
    points = np.concatenate([points, mesh.triangles_center])
    faces = np.concatenate([faces, np.arange(len(mesh.faces))])
    inward = -mesh.face_normals[faces]
    hits, rays, hit_faces = mesh.ray.intersects_location(points, inward, multiple_hits=True)
    length = np.linalg.norm(hits - points[rays], axis=1)
    # a ray from a point on an edge meets the faces there at once: no thickness; and only a
    # face facing back within PARALLEL of the ray makes a plate (a wedge's edge is no plate)
    facing = np.einsum("ij,ij->i", mesh.face_normals[hit_faces], inward[rays])
    plate = (length > 1e-6 * mesh.scale) & (facing > np.cos(np.radians(PARALLEL_DEG)))
    thickness = np.full(len(points), np.inf)
    np.minimum.at(thickness, rays[plate], length[plate])
    k = int(np.argmin(thickness))
    return float(thickness[k]), points[k]
