"""``debrismps sweep``: a sweep file in, a directory of member runs and their table out.

The output directory holds ``members/<id>/`` (each an ordinary ``debrismps run`` directory),
``logs/<id>.log`` (what each member's process printed), the results (``results``) and the
figures (``figures``). The same command again keeps completed members (and those the solver
failed: a run is a pure function of its case, it would fail again), resumes interrupted or
crashed ones from their newest checkpoint and starts the rest.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path
from typing import Any

from ..case import CaseError, format_assignment, parse_case, read_case_table
from ..io.files import read_json
from ..io.ownership import DirectoryLock, claim, contents
from .design import Member, expand
from .execute import MemberJob, dask_client, execute
from .figures import plot_sweep
from .results import JSON_FILE, member_row, ranked, write_results
from .spec import Sweep, base_case, load_sweep

KEPT_STATUSES = ("completed", "failed")
STOP_FILE = ".stop"
REPORT_EVERY_S = 10.0


def is_sweep_dir(directory: Path) -> str | None:
    """The ``accept`` rule of a sweep's directory: empty, or holding a sweep (members of any
    sweep are kept: they are named by their case, so another sweep reuses what matches)."""
    if contents(directory) and not (directory / "members").is_dir():
        return "holds files that are not a sweep; choose another directory"
    return None


def prepare_sweep_dir(out: Path, force: bool = False) -> DirectoryLock:
    """Lock ``out`` for this sweep (``io.ownership``), creating it or accepting it if it holds
    a sweep; returns the lock, held while the sweep runs."""
    out = Path(out)
    lock = claim(out, force=force, accept=is_sweep_dir)
    try:
        (out / "members").mkdir(exist_ok=True)
        (out / "logs").mkdir(exist_ok=True)
    except OSError as error:
        lock.release()
        raise CaseError(f"--out {str(out)!r} cannot be written: {error.strerror}") from None
    (out / STOP_FILE).unlink(missing_ok=True)
    return lock


def refusal(member: Member, base: Path) -> str | None:
    """Why the member's case is refused (e.g. C >= C*), or None: such a member fails alone."""
    try:
        parse_case(read_case_table(base, member.overrides), source="its case")
    except CaseError as error:
        return f"refused: {error}"
    return None


def parameter_values(sweep: Sweep, base: Path, members: list[Member]) -> dict[str, dict]:
    """Every parameter of every member: its own value, or the base case's where the design
    leaves it (the unchanged member of one-at-a-time)."""
    defaults = base_case(sweep, base).model_dump(mode="json")
    names = sweep.parameter_names()
    return {m.id: {name: m.values.get(name, _dotted(defaults, name)) for name in names}
            for m in members}


def _dotted(table: dict, key: str) -> Any:
    section, _, name = key.partition(".")
    return (table.get(section) or {}).get(name)


def run_sweep(path: Path, out: Path, *, workers: int | None = None,
              threads_per_worker: int | None = None, scheduler: str | None = None,
              overrides: dict[str, Any] | None = None, progress: bool = True,
              member_figures: bool = True, force: bool = False) -> dict:
    """Run the sweep of ``path`` into ``out`` (``force``: deleting what it held); returns
    sweep.json's content."""
    sweep, base = load_sweep(path, overrides)
    members = expand(sweep, base)
    out = Path(out)
    with prepare_sweep_dir(out, force):
        return _run_members(sweep, base, members, Path(path), out, workers, threads_per_worker,
                            scheduler, progress, member_figures)


def _run_members(sweep: Sweep, base: Path, members: list[Member], path: Path, out: Path,
                 workers: int | None, threads_per_worker: int | None, scheduler: str | None,
                 progress: bool, member_figures: bool) -> dict:
    outcomes: dict[str, dict] = {}
    for member in members:
        reason = refusal(member, base)
        if reason is not None:
            outcomes[member.id] = {"status": "failed", "reason": reason}
    threads = threads_per_worker or (max(1, (os.cpu_count() or 1) // workers) if workers else 1)
    jobs = [_job(m, base, out, threads, member_figures) for m in members
            if m.id not in outcomes and _kept_status(out, m) is None]
    kept = len(members) - len(jobs) - len(outcomes)
    _say(progress, f"sweep {sweep.name}: {len(members)} members; {kept} kept, "
                   f"{len(outcomes)} refused, {len(jobs)} to run")
    if jobs:
        count = workers or max(1, (os.cpu_count() or 1) // threads)
        with dask_client(count, scheduler) as client:
            _say(progress, f"Dask dashboard: {client.dashboard_link}")
            display = ProgressLine(jobs, enabled=progress)
            outcomes.update(execute(client, jobs, out / STOP_FILE, display.report))
    values = parameter_values(sweep, base, members)
    rows = [member_row(m.id, values[m.id], out / "members" / m.id, outcomes.get(m.id, {}),
                       sweep) for m in members]
    best = ranked(rows)
    header = {"name": sweep.name, "sweep_file": str(path.resolve()), "base": str(base),
              "design": sweep.design, "parameters": sweep.parameter_names(),
              "metrics": sweep.metrics.columns(), "targets": [t.model_dump() for t in
                                                              sweep.targets],
              "set": sweep.set, "numba_threads_per_member": threads,
              "best": best[0]["id"] if best else None}
    result = write_results(out, rows, header)
    result["figures"] = [p.name for p in plot_sweep(out, sweep, rows)]
    completed = sum(r["status"] == "completed" for r in rows)
    _say(progress, f"wrote {out / JSON_FILE}, sweep.csv, sweep.parquet; "
                   f"{completed} of {len(rows)} members completed")
    return result


def _kept_status(out: Path, member: Member) -> str | None:
    status = read_json(out / "members" / member.id / "summary.json").get("status")
    return status if status in KEPT_STATUSES else None


def _job(member: Member, base: Path, out: Path, threads: int, figures: bool) -> MemberJob:
    return MemberJob(id=member.id, base=str(base),
                     assignments=tuple(format_assignment(k, v)
                                       for k, v in member.overrides.items()),
                     run_dir=str(out / "members" / member.id),
                     log=str(out / "logs" / f"{member.id}.log"),
                     stop_file=str(out / STOP_FILE), numba_threads=threads, figures=figures)


class ProgressLine:
    """Done / running / failed and an ETA on stderr, at each change and every few seconds."""

    def __init__(self, jobs: list[MemberJob], enabled: bool = True):
        self.jobs = jobs
        self.enabled = enabled
        self.started = time.time()
        self.last: tuple | None = None
        self.last_time = 0.0

    def running(self, outcomes: dict) -> int:
        """Members whose run has written its summary in this invocation, not yet collected."""
        count = 0
        for job in self.jobs:
            summary = Path(job.run_dir) / "summary.json"
            if (job.id not in outcomes and summary.is_file()
                    and summary.stat().st_mtime >= self.started):
                count += 1
        return count

    def report(self, outcomes: dict[str, dict], stops: int) -> None:
        if not self.enabled:
            return
        done = sum(o["status"] == "completed" for o in outcomes.values())
        failed = sum(o["status"] == "failed" for o in outcomes.values())
        interrupted = len(outcomes) - done - failed
        running = self.running(outcomes)
        state = (done, failed, interrupted, running, stops)
        now = time.time()
        if state == self.last and now - self.last_time < REPORT_EVERY_S:
            return
        self.last, self.last_time = state, now
        elapsed = now - self.started
        left = len(self.jobs) - len(outcomes)
        eta = f"{elapsed / len(outcomes) * left:.0f} s" if outcomes and left else "?"
        line = (f"[sweep] {done} done, {running} running, {failed} failed, "
                f"{left - running} waiting of {len(self.jobs)}; {elapsed:.0f} s, ETA {eta}")
        if interrupted:
            line += f"; {interrupted} interrupted"
        if stops:
            line += ("; stopping: the running members write a checkpoint (Ctrl-C again stops "
                     "them at once)" if stops == 1 else "; stopping at once")
        print(line, file=sys.stderr, flush=True)


def _say(enabled: bool, text: str) -> None:
    if enabled:
        print(text, flush=True)
