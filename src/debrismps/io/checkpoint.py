"""Checkpoints: the full state of a run in one ``.npz`` file, for an exact restart.

A checkpoint holds the particle arrays in their storage order, the positions at which the
neighbour list was last built (rebuilding it from them gives the very same list), the time,
the step counters and the state of the rheology and of the open boundaries, plus the case it
belongs to. Files are written atomically (a temporary file, then a rename) and only the newest
``keep`` are kept, so a crash while writing never destroys the last good checkpoint.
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
    data.update(stepper.checkpoint_state())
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
