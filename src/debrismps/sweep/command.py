"""The ``sweep`` and ``sensitivity`` commands: their options, and from them to ``run_sweep``.

``sensitivity`` is the shipped sweep ``examples/sweeps/paper_sensitivity.toml`` with its options
(d0, end time, backend) set in every member.
"""

from __future__ import annotations

import argparse
import sys
from importlib import resources
from pathlib import Path

EXIT_NOT_COMPLETED = 1
EXIT_INTERRUPTED = 130  # the shell's code for a run stopped by SIGINT


def add_sweep_parser(sub, positive_int) -> None:
    sweep = sub.add_parser("sweep", help="run an ensemble of a case on Dask (docs/sweeps.md)")
    sweep.add_argument("sweep_file", type=Path, help="sweep file (TOML)")
    sweep.add_argument("--out", type=Path, required=True,
                       help="output directory (the same again continues the sweep)")
    sweep.add_argument("--workers", type=positive_int,
                       help="local Dask workers, one member each (default: one per core)")
    sweep.add_argument("--threads-per-worker", type=positive_int,
                       help="numba threads of each member (default: cores / workers)")
    sweep.add_argument("--scheduler", metavar="ADDRESS",
                       help="use the Dask cluster at ADDRESS instead of a local one")
    sweep.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                       help="set a case value in every member (repeatable)")
    sweep.add_argument("--force", action="store_true",
                       help="delete what --out holds first (default: continue the sweep there)")
    sweep.add_argument("--no-member-figures", action="store_true",
                       help="members skip their PNG figures (the sweep's are still drawn)")
    sweep.add_argument("--quiet", action="store_true", help="no progress lines")


def sweep_command(args) -> int:
    """``debrismps sweep`` or ``debrismps sensitivity``; exit code 0 when every member
    completed."""
    if args.command == "sensitivity":
        return _sensitivity(args)
    from ..case import parse_assignment
    from .runner import run_sweep

    try:
        result = run_sweep(args.sweep_file, args.out, workers=args.workers,
                           threads_per_worker=args.threads_per_worker, scheduler=args.scheduler,
                           overrides=dict(map(parse_assignment, args.set)),
                           progress=not args.quiet, member_figures=not args.no_member_figures,
                           force=args.force)
    except KeyboardInterrupt:
        # The members stop on the first Ctrl-C (``execute``); one that comes later, while the
        # tables and figures are written, leaves the members as they are: the tables are
        # replaced whole or not at all, and the same command writes them all again.
        print(f"interrupted; the members in {args.out} are kept: run the same command again "
              f"to continue and to write the results", file=sys.stderr)
        return EXIT_INTERRUPTED
    failed = [m["id"] for m in result["members"] if m["status"] == "failed"]
    stopped = [m["id"] for m in result["members"] if m["status"] not in ("completed", "failed")]
    if failed:
        print(f"not completed, failed: {', '.join(failed)} (the reasons are in sweep.csv)",
              file=sys.stderr)
    if stopped:
        print(f"not completed, interrupted: {', '.join(stopped)}; run the same command again "
              f"to continue (completed members are kept)", file=sys.stderr)
    return EXIT_NOT_COMPLETED if failed or stopped else 0


def _sensitivity(args) -> int:
    """The shipped sweep at the options' d0, end time and backend (one member at a time on a
    GPU)."""
    from ..case import format_assignment

    sweep_file = resources.files("debrismps") / "examples" / "sweeps" / "paper_sensitivity.toml"
    with resources.as_file(sweep_file) as path:
        return sweep_command(argparse.Namespace(
            command="sweep", sweep_file=path, out=args.out,
            workers=1 if args.backend == "cuda" else args.workers,
            threads_per_worker=args.threads_per_worker,
            scheduler=None, quiet=args.quiet, no_member_figures=False, force=args.force,
            set=[format_assignment("particles.d0", args.d0),
                 format_assignment("time.end_time", args.end_time),
                 format_assignment("numerics.backend", args.backend)]))
