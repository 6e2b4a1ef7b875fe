"""Running members on a Dask cluster, each as its own ``debrismps run`` process.

A Dask task (``run_member``) starts ``python -m debrismps run BASE --set ...`` for its member
and waits for it, so a crash of the solver (a numba segfault, the memory killer) fails that
member only; the task then reads what the process left in the run directory. The worker
decides between a fresh start and ``--resume`` when the task starts, from the checkpoints it
finds there.

Ctrl-C is the client's: the local workers are started with SIGINT ignored and the member
processes in sessions of their own, so the terminal's signal reaches none of them. The client
asks for a stop by appending a line to the sweep's stop file (the output directory is shared by
the client and every worker, local or on a cluster); each task that sees a new line passes
SIGTERM on to its process, which stops after its step with a checkpoint (a second request
stops it at once, as a second Ctrl-C does to ``debrismps run``).
"""

from __future__ import annotations

import logging
import os
import shlex
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from ..case import CaseError
from ..io.checkpoint import newest_checkpoint
from ..io.files import read_json

POLL_S = 0.5
CONNECT_TIMEOUT_S = 20
FINAL_STATUSES = ("completed", "failed", "interrupted")


@dataclass(frozen=True)
class MemberJob:
    """What a worker needs to run one member (plain values: it travels to the worker)."""

    id: str
    base: str  # the base case file
    assignments: tuple[str, ...]  # --set arguments
    run_dir: str
    log: str
    stop_file: str
    numba_threads: int
    figures: bool


def stop_requests(stop_file: Path) -> int:
    try:
        return len(Path(stop_file).read_text().splitlines())
    except OSError:
        return 0


def request_stop(stop_file: Path) -> None:
    with open(stop_file, "a") as stream:
        stream.write("stop\n")


def member_command(job: MemberJob, resume: bool) -> list[str]:
    target = ["--resume", job.run_dir] if resume else ["--out", job.run_dir, "--force"]
    figures = [] if job.figures else ["--no-figures"]
    sets = [item for assignment in job.assignments for item in ("--set", assignment)]
    return [sys.executable, "-m", "debrismps", "run", job.base, *target, "--quiet", *figures,
            *sets]


def run_process(command: list[str], env: dict, log: Path, stop_file: Path) -> int:
    """Run ``command`` with its output appended to ``log``; each new stop request sends it
    SIGTERM. Returns the exit code (negative: killed by that signal)."""
    signalled = stop_requests(stop_file)
    with open(log, "a") as stream:
        stream.write(f"$ {shlex.join(command)}\n")  # the member's command, to rerun it alone
        stream.flush()
        process = subprocess.Popen(command, stdout=stream, stderr=subprocess.STDOUT, env=env,
                                   start_new_session=True)
        while True:
            try:
                return process.wait(timeout=POLL_S)
            except subprocess.TimeoutExpired:
                requested = stop_requests(stop_file)
                if requested > signalled:
                    process.send_signal(signal.SIGTERM)
                    signalled = requested


def run_member(job: MemberJob) -> dict:
    """The Dask task: run (or resume) one member; returns its status and reason."""
    if stop_requests(Path(job.stop_file)):
        return {"status": "interrupted", "reason": "not started: the sweep was stopped"}
    run_dir = Path(job.run_dir)
    resume = run_dir.is_dir() and newest_checkpoint(run_dir) is not None
    env = {**os.environ, "NUMBA_NUM_THREADS": str(job.numba_threads)}
    Path(job.log).parent.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    code = run_process(member_command(job, resume), env, Path(job.log), Path(job.stop_file))
    return {**member_outcome(run_dir, code, Path(job.log)), "resumed": resume,
            "process_wall_s": time.perf_counter() - started}


def member_outcome(run_dir: Path, code: int, log: Path) -> dict:
    """Status and reason of a member's process from its summary, or from how it ended."""
    summary = read_json(run_dir / "summary.json")
    if summary.get("status") in FINAL_STATUSES:
        return {"status": summary["status"], "reason": summary.get("message", "")}
    if code < 0:
        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = f"signal {-code}"
        return {"status": "failed", "reason": f"the member process died of {name}"}
    return {"status": "failed", "reason": _error_in(log) or f"the member process exited with "
                                                            f"code {code}"}


def _error_in(log: Path) -> str:
    """The last ``debrismps: error:`` message of the log (a refused case), or ''."""
    try:
        lines = log.read_text(errors="replace").splitlines()
    except OSError:
        return ""
    errors = [i for i, line in enumerate(lines) if line.startswith("debrismps: error:")]
    if not errors:
        return ""
    return " ".join(line.strip() for line in lines[errors[-1]:]).removeprefix(
        "debrismps: error: ")


@contextmanager
def dask_client(workers: int, scheduler: str | None) -> Iterator:
    """A client of the cluster at ``scheduler``, or of a new LocalCluster of ``workers``
    single-threaded worker processes (one member each at a time)."""
    from distributed import Client, LocalCluster

    if scheduler:
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError, ValueError) as error:
            raise CaseError(f"--scheduler {scheduler}: no Dask scheduler answers there "
                            f"({error})") from None
        with client:
            yield client
        return
    previous = _ignore_sigint()
    try:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               silence_logs=logging.ERROR)
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)
    with cluster, Client(cluster) as client:
        yield client


def _ignore_sigint():
    """Ignore SIGINT while the workers start (they inherit it); returns the handler to put
    back, None where signals cannot be set (not the main thread)."""
    try:
        return signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:
        return None


def execute(client, jobs: list[MemberJob], stop_file: Path,
            report: Callable[[dict[str, dict], int], None]) -> dict[str, dict]:
    """Run ``jobs`` on ``client``; returns id -> outcome. ``report(outcomes, stops)`` is called
    about every second with the outcomes so far. Ctrl-C asks the members to stop (they write
    a checkpoint); the third one stops waiting for them."""
    futures = {job.id: client.submit(run_member, job, key=f"member-{job.id}-{time.time_ns()}",
                                     pure=False) for job in jobs}
    outcomes: dict[str, dict] = {}
    stops = 0
    while len(outcomes) < len(futures):
        try:
            for member_id, future in futures.items():
                if member_id not in outcomes and future.done():
                    outcomes[member_id] = _outcome_of(future)
            report(outcomes, stops)
            time.sleep(POLL_S)
        except KeyboardInterrupt:
            stops += 1
            request_stop(stop_file)
            report(outcomes, stops)
            if stops >= 3:
                break
    for member_id in futures:
        outcomes.setdefault(member_id, {"status": "interrupted",
                                        "reason": "the sweep stopped waiting for it"})
    return outcomes


def _outcome_of(future) -> dict:
    if future.status == "finished":
        return future.result()
    why = repr(future.exception()) if future.status == "error" else future.status
    return {"status": "failed", "reason": f"the Dask task failed: {why}"}
