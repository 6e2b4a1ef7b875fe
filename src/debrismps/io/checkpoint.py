"""Checkpoints: the full state of a run in one ``.npz`` file, for an exact restart.

This module owns the format. A checkpoint is made of named sections, each written and taken
back by its owner (``checkpoint_state()`` / ``restore_state``), stored as ``section.key``:
``state`` (the particle arrays in their storage order), ``stepper`` (time, step counters and
the positions at which the neighbour list was last built: rebuilding it from them gives the
very same list), ``rheology`` and ``boundary0``, ``boundary1``, ... (the open boundaries, in
the order of the case), beside the case it belongs to and the run's wall time so far.
``checkpoint_data`` gathers them and ``restore`` gives each owner its section back.

A file is written under a temporary name, flushed to the disk, read back and compared array by
array, and only then renamed into place; only the newest ``keep`` are kept. A crash while
writing therefore never leaves a torn file under a checkpoint's name, and never destroys the
last good one. A file damaged later (a full disk, a copy cut short, a flipped bit: the zip's
CRC of every array catches it) is ``Unreadable``: ``intact_checkpoint`` passes over it to the
newest one that reads whole.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import numpy as np

VERSION = 3  # 2: the particles' ``wall`` (which named wall); 3: their ``wall_area``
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
            stream.flush()
            os.fsync(stream.fileno())
        _verify(Path(temporary), data)
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
    _sync_directory(directory)
    for old in sorted(directory.glob(PATTERN))[:-keep]:
        old.unlink(missing_ok=True)
    return path


def _verify(path: Path, data: dict) -> None:
    """Read ``path`` back whole and compare it with what was meant to be written."""
    try:
        written = read_checkpoint(path)
    except Unreadable as error:
        raise OSError(f"checkpoint {path} does not read back: {error}") from None
    if set(written) != set(data) or not all(
            np.array_equal(written[k], np.asarray(v)) for k, v in data.items()):
        raise OSError(f"checkpoint {path} does not read back as written")


def _sync_directory(directory: Path) -> None:
    """Make the rename durable (the directory's entry on the disk)."""
    descriptor = os.open(directory, os.O_RDONLY)
    try:
        os.fsync(descriptor)
    finally:
        os.close(descriptor)


def sections(stepper) -> dict[str, dict]:
    """Every owner's section of a stepper, by name."""
    found = {"state": stepper.state.checkpoint_state(), "stepper": stepper.checkpoint_state(),
             "rheology": stepper.rheology.checkpoint_state()}
    for number, boundary in enumerate(stepper.boundaries):
        found[f"boundary{number}"] = boundary.checkpoint_state()
    for observer in _kept_observers(stepper):
        found[observer.name] = observer.checkpoint_state()
    return found


def _kept_observers(stepper) -> list:
    """The stepper's pass observers that keep a state across steps (``analysis.wall_loads``)."""
    return [o for o in getattr(stepper, "pass_observers", ()) if hasattr(o, "checkpoint_state")]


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
    for observer in _kept_observers(stepper):
        observer.restore_state(section.get(observer.name, {}))


class Checkpointer:
    """The output writer of checkpoints (``Simulation.outputs``): the stepper's state with the
    case it belongs to and the run's wall time so far, the newest ``keep`` kept."""

    def __init__(self, out: Path, schedule, case_json: str, keep: int = 3):
        self.out, self.schedule, self.case_json, self.keep = Path(out), schedule, case_json, keep

    def __call__(self, sim) -> Path:
        return write_checkpoint(self.out, sim.stepper, self.case_json, self.keep,
                                sim.elapsed_wall_s())


class Unreadable(Exception):
    """A checkpoint file that does not read whole; the message says why."""


def checkpoints(out: Path) -> list[Path]:
    """The checkpoint files of a run directory, oldest first."""
    return sorted(checkpoint_dir(out).glob(PATTERN))


def newest_checkpoint(out: Path) -> Path | None:
    found = checkpoints(out)
    return found[-1] if found else None


def read_checkpoint(path: Path, keys=()) -> dict:
    """Every array of the file at ``path``, read whole; ``Unreadable`` if anything fails (a
    truncated or empty file, a bad CRC, another version) or one of ``keys`` is missing."""
    try:
        with np.load(path, allow_pickle=False) as archive:
            data = {k: archive[k] for k in archive.files}
        version = int(data["version"])
    except Exception as error:  # noqa: BLE001 - whatever a damaged file raises
        raise Unreadable(f"{type(error).__name__}: {error}" if str(error)
                         else type(error).__name__) from None
    if version != VERSION:
        raise Unreadable(f"checkpoint version {version}, expected {VERSION}")
    missing = sorted(set(keys) - set(data))
    if missing:
        raise Unreadable(f"it lacks {', '.join(missing)}")
    return data


def intact_checkpoint(out: Path, keys=()) -> tuple[Path | None, dict, list[tuple[Path, str]]]:
    """The newest checkpoint of ``out`` that reads whole with ``keys``, its data, and the newer
    ones passed over with the reason for each; (None, {}, skipped) if none is intact."""
    skipped = []
    for path in reversed(checkpoints(out)):
        try:
            return path, read_checkpoint(path, keys), skipped
        except Unreadable as error:
            skipped.append((path, str(error)))
    return None, {}, skipped


def checkpoint_case(data: dict) -> dict:
    return json.loads(str(data["case"]))
