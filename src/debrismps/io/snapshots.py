"""Particle snapshots for ParaView: one VTU file per output time plus a PVD index.

The index is rewritten after every snapshot, so a run that stops early still leaves a valid
series. Beside it, ``paraview_view.py`` opens the series in ParaView with the points shown as
"Point Gaussian" spheres coloured by speed (``paraview --script=paraview_view.py``, or
``debrismps paraview DIR``).
"""

from __future__ import annotations

import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import meshio
import numpy as np

from ..kinds import Kind
from ..state import ParticleState
from .files import write_atomic

# ParaView's view of a run, run by ParaView's Python; copied into every run directory.
VIEW_SCRIPT = Path(__file__).with_name("paraview_view.py")


class SnapshotWriter:
    """With ``resume_after``, the snapshots of an earlier run up to that time are kept in the
    index and later ones are deleted (a resumed run writes them again)."""

    def __init__(self, directory: Path, resume_after: float | None = None):
        self.directory = Path(directory)
        (self.directory / "snapshots").mkdir(parents=True, exist_ok=True)
        write_view_script(self.directory)
        self.entries: list[tuple[float, str]] = []
        index = self.directory / "particles.pvd"
        if resume_after is not None and index.exists():
            for item in ET.parse(index).getroot().iter("DataSet"):
                time, name = float(item.get("timestep")), item.get("file")
                if time <= resume_after + 1e-12:
                    self.entries.append((time, name))
                else:
                    (self.directory / name).unlink(missing_ok=True)

    def write(self, state: ParticleState, time: float,
              extra: dict[str, np.ndarray] | None = None) -> Path:
        """``extra``: more fields, one value per particle of ``state``."""
        name = f"snapshots/particles_{len(self.entries):05d}.vtu"
        mesh = snapshot_mesh(state, extra)
        meshio.write(self.directory / name, mesh, file_format="vtu")
        self.entries.append((time, name))
        self._write_index()
        return self.directory / name

    def _write_index(self) -> None:
        root = ET.Element("VTKFile", type="Collection", version="0.1")
        collection = ET.SubElement(root, "Collection")
        for time, name in self.entries:
            ET.SubElement(collection, "DataSet", timestep=f"{time:.9g}", part="0", file=name)
        write_atomic(self.directory / "particles.pvd",
                     ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n")


def write_view_script(directory: Path) -> Path:
    target = Path(directory) / VIEW_SCRIPT.name
    shutil.copyfile(VIEW_SCRIPT, target)
    return target


def snapshot_mesh(state: ParticleState,
                  extra: dict[str, np.ndarray] | None = None) -> meshio.Mesh:
    """The particles of the flow; removed ones, parked until the next rebuild, are left out."""
    keep = state.kind != Kind.REMOVED
    n = int(np.count_nonzero(keep))
    cells = [("vertex", np.arange(n, dtype=np.int64).reshape(-1, 1))]
    velocity = state.velocity[keep]
    point_data = {
        "velocity": velocity,
        "speed": np.linalg.norm(velocity, axis=1),
        "pressure": state.pressure[keep],
        "number_density": state.number_density[keep],
        "kind": state.kind[keep].astype(np.int32),
        "id": state.id[keep],
        "wall": state.wall[keep],  # the named wall of a wall particle (summary.json), else -1
        **{name: values[keep] for name, values in (extra or {}).items()},
    }
    return meshio.Mesh(state.position[keep], cells, point_data=point_data)


def read_snapshot(path: Path) -> dict[str, np.ndarray]:
    """Arrays of one snapshot, keyed as written plus ``position``."""
    mesh = meshio.read(path)
    data = {k: np.asarray(v) for k, v in mesh.point_data.items()}
    data["position"] = np.asarray(mesh.points)
    return data
