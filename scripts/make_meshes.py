"""Write the shipped meshes: examples/gravity_dam.stl and examples/unit_cube.stl.

gravity_dam.stl is a check dam of a gravity dam's section, in metres. Its section in the
x-z plane: the upstream face vertical at x = 0, the crest 2 cm wide at z = 8 cm, the
downstream face sloping 1:2 to 6 cm wide at z = 0, and a foundation 2 cm deep under z = 0
(a structure on a bed reaches into it, so that no gap opens at its foot); extruded across y
from -3 cm to 10 cm, so that it reaches through the side walls of a flume 7 cm wide (y = 0
to 0.07 m).

unit_cube.stl is the cube of side 1 centred at the origin, which a case scales, turns and
moves into a plate or a block (the plates of the structure validations).

Run: python scripts/make_meshes.py
"""

from pathlib import Path

import numpy as np
import trimesh

SECTION = [(0.0, -0.02), (0.07, -0.02), (0.02, 0.08), (0.0, 0.08)]  # (x, z), m
ACROSS = (-0.03, 0.10)  # y, m


def gravity_dam() -> trimesh.Trimesh:
    """The section is convex: the dam is the convex hull of its corners at either end."""
    corners = [(x, y, z) for y in ACROSS for x, z in SECTION]
    return trimesh.convex.convex_hull(np.array(corners))


if __name__ == "__main__":
    examples = Path(__file__).resolve().parents[1] / "src/debrismps/examples"
    for name, mesh in (("gravity_dam", gravity_dam()),
                       ("unit_cube", trimesh.creation.box(extents=(1.0, 1.0, 1.0)))):
        assert mesh.is_watertight and mesh.volume > 0
        path = examples / f"{name}.stl"
        mesh.export(path)
        print(f"{path}: {len(mesh.faces)} faces, bounds {mesh.bounds.tolist()}")
