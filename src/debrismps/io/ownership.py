"""A run directory belongs to one process: an exclusive lock held for the whole run.

``claim`` creates (or accepts) a directory and takes an exclusive ``flock`` on its ``.lock``
file before it looks at what the directory holds, so two processes can never both find a
directory empty and both write into it: the second waits for nothing and is refused, naming
the process that holds it. The kernel releases the lock when the process ends, however it
ends (kill -9 included), so a crashed run never leaves a directory locked. The lock file
itself stays: removing it would let a late comer lock a file that a third process no longer
sees.

A run, a resume, a sweep and a series each hold the lock of their own directory (the cases of
a series and the members of a sweep hold their run directories' as well).
"""

from __future__ import annotations

import fcntl
import json
import os
import shutil
import sys
import time
from collections.abc import Callable
from pathlib import Path

from ..case import CaseError

LOCK_FILE = ".lock"


class DirectoryLock:
    """An exclusive lock of a directory, released by ``release`` or at the process's end."""

    def __init__(self, descriptor: int):
        self._descriptor: int | None = descriptor

    def release(self) -> None:
        if self._descriptor is not None:
            os.close(self._descriptor)  # closing the descriptor drops its flock
            self._descriptor = None

    def __enter__(self) -> "DirectoryLock":
        return self

    def __exit__(self, *exc) -> None:
        self.release()


def holder(directory: Path) -> str:
    """Who holds the lock of ``directory``, as its lock file says."""
    try:
        info = json.loads((Path(directory) / LOCK_FILE).read_text(encoding="utf-8"))
        since = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(info["since"]))
        return (f"process {info['pid']} on {info['host']} ({' '.join(info['command'])}, "
                f"since {since})")
    except (OSError, ValueError, KeyError, TypeError):
        return "another process (it has not yet written its name)"


def contents(directory: Path) -> list[Path]:
    """What a directory holds besides its lock file."""
    return sorted(p for p in Path(directory).iterdir() if p.name != LOCK_FILE)


def empty_only(directory: Path) -> str | None:
    """The ``accept`` rule of a new run: nothing may be there yet."""
    if contents(directory):
        return "already holds files; choose another directory or pass --force to overwrite it"
    return None


def accept_any(directory: Path) -> None:
    """The ``accept`` rule of a resume: what the directory holds is the run's."""
    return None


def claim(directory: Path, *, option: str = "--out", force: bool = False,
          accept: Callable[[Path], str | None] = empty_only) -> DirectoryLock:
    """Lock ``directory`` for this process, creating it if need be; then ask
    ``accept(directory)`` whether what it holds may be used (None, or why not). A refusal, and
    a directory another process holds, are ``CaseError``s naming ``option``. With ``force``
    whatever the directory holds is deleted instead of judged (a link is never followed)."""
    directory = Path(directory)
    shown = f"{option} {str(directory)!r}"
    if directory.exists() and not directory.is_dir():
        raise CaseError(f"{shown} exists and is not a directory")
    if force and directory.is_symlink():
        raise CaseError(f"{shown} is a symbolic link (to {str(directory.resolve())!r}); --force "
                        f"deletes nothing through a link: give the directory itself")
    try:
        directory.mkdir(parents=True, exist_ok=True)
        descriptor = os.open(directory / LOCK_FILE, os.O_RDWR | os.O_CREAT, 0o666)
    except OSError as error:
        raise CaseError(f"{shown} is not writable: {error.strerror}") from None
    try:
        fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(descriptor)
        raise CaseError(f"{shown} is in use by {holder(directory)}: a directory belongs to "
                        f"one run at a time; wait for it to end or choose another "
                        f"directory") from None
    lock = DirectoryLock(descriptor)
    try:
        _sign(descriptor)
        if force:
            _clear(directory, shown)
        else:
            refused = accept(directory)
            if refused:
                raise CaseError(f"{shown} {refused}")
    except BaseException:
        lock.release()
        raise
    return lock


def _clear(directory: Path, shown: str) -> None:
    for entry in contents(directory):
        try:
            if entry.is_dir() and not entry.is_symlink():
                shutil.rmtree(entry)
            else:
                entry.unlink()
        except OSError as error:
            raise CaseError(f"{shown}: --force cannot delete {str(entry)!r}: "
                            f"{error.strerror}") from None


def _sign(descriptor: int) -> None:
    """Write this process's name into the lock file it holds."""
    info = {"pid": os.getpid(), "host": os.uname().nodename, "command": sys.argv,
            "since": time.time()}
    os.ftruncate(descriptor, 0)
    os.pwrite(descriptor, (json.dumps(info) + "\n").encode("utf-8"), 0)
