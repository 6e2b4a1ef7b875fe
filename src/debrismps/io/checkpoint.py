"""Checkpoints: the full state of a run in one ``.npz`` file, for an exact restart.

This module owns the format. A checkpoint is made of named sections, each written and taken
back by its owner (``checkpoint_state()`` / ``restore_state``), stored as ``section.key``:
``state`` (the particle arrays in their storage order), ``stepper`` (time, step counters and
the positions at which the neighbour list was last built: rebuilding it from them gives the
very same list), ``rheology`` and ``boundary0``, ``boundary1``, ... (the open boundaries, in
the order of the case), beside the case it belongs to and the run's wall time so far.
``checkpoint_data`` gathers them and ``restore`` gives each owner its section back. Files are
written atomically (a temporary file, then a rename) and only the newest ``keep`` are kept,
so a crash while writing never destroys the last good checkpoint.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import numpy as np

VERSION = 1
PATTERN = "checkpoint_*.npz"


def checkpoint_dir(out: Path) -> Path:
    return Path(out) / "checkpoints"


def write_checkpoint(out: Path, stepper, case_json: str, keep: int = 3,
                     wall_time_s: float = 0.0) -> Path:
    """Write the stepper's state; ``wall_time_s`` (the run's so far) lets a resumed run
    report the wall time of the whole run."""
    directory = checkpoint_dir(out)
    directory.mkdir(parents=True, exist_ok=True)
    data = {"version": np.array(VERSION), "case": np.array(case_json),
            "run.wall_time_s": np.array(float(wall_time_s))}
    data.update(checkpoint_data(stepper))
    path = directory / f"checkpoint_{stepper.counters.steps:010d}.npz"
    handle, temporary = tempfile.mkstemp(dir=directory, prefix=".checkpoint-", suffix=".npz")
    try:
        with os.fdopen(handle, "wb") as stream:
            np.savez(stream, **data)
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
    for old in sorted(directory.glob(PATTERN))[:-keep]:
        old.unlink(missing_ok=True)
    return path


def sections(stepper) -> dict[str, dict]:
    """Every owner's section of a stepper, by name."""
    found = {"state": stepper.state.checkpoint_state(), "stepper": stepper.checkpoint_state(),
             "rheology": stepper.rheology.checkpoint_state()}
    for number, boundary in enumerate(stepper.boundaries):
        found[f"boundary{number}"] = boundary.checkpoint_state()
    return found


def checkpoint_data(stepper) -> dict[str, np.ndarray]:
    """The sections as one flat dictionary of arrays (the keys of the file)."""
    return {f"{name}.{key}": np.asarray(value) for name, section in sections(stepper).items()
            for key, value in section.items()}


def restore(stepper, data: dict) -> None:
    """Continue ``stepper`` (either backend, built from the same case) from ``data``
    (``checkpoint_data`` or a file's ``read_checkpoint``)."""
    section = {}
    for key, value in data.items():
        name, dot, rest = key.partition(".")
        if dot:
            section.setdefault(name, {})[rest] = value
    stepper.restore(section["state"], section["stepper"])
    stepper.rheology.restore_state(section.get("rheology", {}))
    for number, boundary in enumerate(stepper.boundaries):
        boundary.restore_state(section.get(f"boundary{number}", {}))


class Checkpointer:
    """The output writer of checkpoints (``Simulation.outputs``): the stepper's state with the
    case it belongs to and the run's wall time so far, the newest ``keep`` kept."""

    def __init__(self, out: Path, schedule, case_json: str, keep: int = 3):
        self.out, self.schedule, self.case_json, self.keep = Path(out), schedule, case_json, keep

    def __call__(self, sim) -> Path:
        return write_checkpoint(self.out, sim.stepper, self.case_json, self.keep,
                                sim.elapsed_wall_s())


def newest_checkpoint(out: Path) -> Path | None:
    found = sorted(checkpoint_dir(out).glob(PATTERN))
    return found[-1] if found else None


def read_checkpoint(path: Path) -> dict:
    with np.load(path, allow_pickle=False) as archive:
        data = {k: archive[k] for k in archive.files}
    if int(data["version"]) != VERSION:
        raise ValueError(f"{path}: checkpoint version {int(data['version'])}, expected {VERSION}")
    return data


def checkpoint_case(data: dict) -> dict:
    return json.loads(str(data["case"]))
