"""The ``debrismps`` command line: examples, run, paraview, validate, profiles, reproduce,
sensitivity, sweep, bench, laws, plan.

User mistakes (bad case files, bad options, an output directory in the way) end with one
clear message and exit code 2; a run that fails or is interrupted exits 1 after keeping all
it had written.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
from pathlib import Path

from . import __version__
from .case import CaseError
from .sweep.command import add_sweep_parser

EXIT_USAGE = 2
EXIT_RUN_FAILED = 1


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse exits 2 too; keep its message short and plain
        self.print_usage(sys.stderr)
        print(f"debrismps: error: {message}", file=sys.stderr)
        raise SystemExit(EXIT_USAGE)


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not value > 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"{text!r} must be a positive finite number")
    return value


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be at least 1")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="debrismps", description="3-D explicit MPS debris-flow simulator",
                     epilog="Start with 'debrismps examples': the shipped cases, each of them "
                            "runnable by name ('debrismps run flume_water --out DIR').")
    parser.add_argument("--version", action="version", version=f"debrismps {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    examples = sub.add_parser("examples", help="list the shipped example cases, or copy them out")
    actions = examples.add_subparsers(dest="action", parser_class=_Parser)
    copy = actions.add_parser("copy", help="write examples and their data files into a directory")
    copy.add_argument("names", nargs="+", metavar="NAME", help="example names")
    copy.add_argument("--to", type=Path, default=Path("."),
                      help="directory to write them into (default: the current directory)")
    copy.add_argument("--force", action="store_true", help="overwrite files already there")

    run = sub.add_parser("run", help="run a case file or a shipped example")
    run.add_argument("case", help="case file (TOML), or the name of a shipped example "
                                  "(debrismps examples); a file of that name wins")
    run.add_argument("--out", type=Path, help="output directory")
    run.add_argument("--force", action="store_true", help="overwrite a non-empty --out")
    run.add_argument("--resume", type=Path, metavar="DIR",
                     help="continue the run in DIR from its newest checkpoint")
    run.add_argument("--end-time", type=_positive, help="override time.end_time [s]")
    run.add_argument("--d0", type=_positive, help="override particles.d0 [m]")
    run.add_argument("--backend", choices=["cpu", "cuda"],
                     help="override numerics.backend (cuda: an NVIDIA GPU, docs/gpu.md)")
    run.add_argument("--quiet", action="store_true", help="no progress line")
    run.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                     help="override one case value, e.g. --set rheology.d_m=0.002 (repeatable)")

    paraview = sub.add_parser("paraview", help="open a run's particles in ParaView")
    paraview.add_argument("run_dir", type=Path, metavar="DIR", help="run directory")

    validate = sub.add_parser("validate", help="run the validation cases against references")
    validate.add_argument("--out", type=Path, required=True, help="output directory")
    validate.add_argument("--force", action="store_true", help="overwrite a non-empty --out")
    validate.add_argument("--only", nargs="+", metavar="NAME", help="run only these cases")
    validate.add_argument("--quiet", action="store_true", help="no progress line")

    profiles = sub.add_parser("profiles", help="plot the velocity profiles of several runs")
    profiles.add_argument("runs", type=Path, nargs="+", help="run directories")
    profiles.add_argument("--time", type=_positive, required=True, help="time of the profile [s]")
    profiles.add_argument("--png", type=Path, required=True, help="figure to write")

    for name, help_text, d0 in (
            ("reproduce", "run the paper's cases (a) as written and calibrated, (b), (c) and "
                          "compare with its figures", 0.005),
            ("sensitivity", "run case (a) with each choice the paper leaves open changed "
             "(the sweep examples/sweeps/paper_sensitivity.toml)", 0.01)):
        series = sub.add_parser(name, help=help_text)
        series.add_argument("--out", type=Path, required=True,
                            help="output directory (the same again continues the series)")
        series.add_argument("--d0", type=_positive, default=d0,
                            help=f"particle spacing [m] (default {d0:g})")
        series.add_argument("--end-time", type=_positive, default=2.0,
                            help="simulated time per case [s] (default 2.0)")
        series.add_argument("--backend", choices=["cpu", "cuda"], default="cpu",
                            help="run the cases on the CPU (default) or an NVIDIA GPU")
        series.add_argument("--workers", type=_positive_int,
                            help="cases run side by side on local Dask workers (default: "
                                 + ("one after another" if name == "reproduce" else
                                    "one per core") + ")")
        series.add_argument("--threads-per-worker", type=_positive_int,
                            help="numba threads of each case (default: cores / workers)")
        series.add_argument("--force", action="store_true", help="overwrite a non-empty --out")
        series.add_argument("--quiet", action="store_true", help="no progress line")
        if name == "reproduce":
            series.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                                help="override one value of every case, e.g. --set "
                                     "numerics.fluid_collision=fluctuation (repeatable)")

    add_sweep_parser(sub, _positive_int)

    from .bench import CASES as BENCH_CASES
    bench = sub.add_parser("bench", help="measure the speed of the explicit MPS step")
    bench.add_argument("--case", choices=list(BENCH_CASES), default="dam_break",
                       help="benchmark case (default dam_break; flume_check_dam: the flume "
                            "with a closed check dam at x = 1.5 m)")
    bench.add_argument("--particles", type=_positive_int, default=100_000,
                       help="approximate particle count (default 100000)")
    bench.add_argument("--d0", type=_positive, help="particle spacing [m] (overrides --particles)")
    bench.add_argument("--warmup", type=int, default=100,
                       help="untimed steps first, compilation included (default 100)")
    bench.add_argument("--steps", type=_positive_int, default=100, help="timed steps (default 100)")
    bench.add_argument("--threads", type=_positive_int, help="numba threads (default: all cores)")
    bench.add_argument("--rheology", choices=_law_names(), default="newtonian",
                       help="constitutive law of the dam-break fluid, with its default "
                            "parameters (default newtonian)")
    bench.add_argument("--bed", choices=_bed_law_names(),
                       help="a bed law on the dam break, its walls then free-slip (parameters "
                            "in debrismps.bench.BED_LAWS; default none)")
    bench.add_argument("--wall-model", choices=["particles", "surface"], default="particles",
                       help="the walls by their particles (default) or by their surface "
                            "([numerics] wall_model)")
    bench.add_argument("--fluid-collision", choices=_fluid_collision_names(),
                       help="how two close moving particles are kept apart ([numerics] "
                            "fluid_collision; default: the case file's)")
    bench.add_argument("--backend", choices=["cpu", "cuda"], default="cpu",
                       help="cpu (numba threads) or cuda (an NVIDIA GPU; dam break only)")
    bench.add_argument("--json", action="store_true", help="print the result as JSON")
    bench.add_argument("--startup", action="store_true",
                       help="time a cold (empty numba cache) and a warm start instead")

    plan = sub.add_parser("plan", help="print the step a case runs: each pass, its particles, "
                                       "and each argument with where it comes from")
    plan.add_argument("case", help="a case file, or the name of a shipped example")
    plan.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                      help="override one case value (repeatable)")

    laws = sub.add_parser("laws", help="list the laws a case file can name, with their "
                                       "parameters (those other packages install included)")
    laws.add_argument("--markdown", action="store_true",
                      help="print the table of docs/rheology.md")
    return parser


def _bed_law_names() -> list[str]:
    import typing
    from .case import Bed
    return list(typing.get_args(Bed.model_fields["law"].annotation))


def _fluid_collision_names() -> list[str]:
    """The values ``[numerics] fluid_collision`` takes (the case model's)."""
    from typing import get_args

    from .case import Numerics
    return list(get_args(Numerics.model_fields["fluid_collision"].annotation))


def _law_names() -> list[str]:
    """The registered laws' names; an installed law that does not load is reported when a
    case is parsed, or by ``debrismps laws``, not while the options are read."""
    from .rheology import LAWS
    from .rheology.registry import LawRegistryError, registered_laws
    try:
        return sorted(registered_laws())
    except LawRegistryError:
        return sorted(LAWS)


def _plan(args) -> int:
    from .case import load_case, parse_assignment
    from .shipped_examples import locate_case
    from .backends.assemble import assemble
    from .step.plan import StepPlan

    case_file, _ = locate_case(args.case)
    parts = assemble(load_case(case_file, dict(map(parse_assignment, args.set))))
    plan = StepPlan.of(parts, parts.rheology, parts.boundaries,
                       parts.kernel.re + parts.skin * parts.kernel.d0)
    rows = plan.describe()
    widths = [max(len(str(r[c])) for r in rows) for c in range(4)]
    last = None
    for phase, name, over, argument, source in rows:
        head = (phase, name, over) if (phase, name) != last else ("", "", "")
        last = (phase, name)
        print("  ".join(str(v).ljust(w) for v, w in zip((*head, argument), widths)), source)
    return 0


def _laws(args) -> int:
    from .rheology.registry import LawRegistryError, parameter_table, registered_laws
    try:
        laws = registered_laws()
    except LawRegistryError as error:
        raise CaseError(str(error)) from None
    print(parameter_table(laws, markdown=args.markdown))
    return 0


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        if args.command == "examples":
            return _examples(args)
        if args.command == "run":
            return _run(args)
        if args.command == "paraview":
            return _paraview(args.run_dir)
        if args.command == "validate":
            from .validation.runner import run_validation
            report = run_validation(args.out, only=args.only, force=args.force,
                                    progress=not args.quiet)
            return 0 if all(r["passed"] for r in report) else EXIT_RUN_FAILED
        if args.command == "profiles":
            return _profiles(args)
        if args.command in ("sweep", "sensitivity"):
            from .sweep.command import sweep_command
            return sweep_command(args)
        if args.command == "reproduce":
            return _series(args)
        if args.command == "laws":
            return _laws(args)
        if args.command == "plan":
            return _plan(args)
        if args.command == "bench":
            from .bench import measure_startup, run_bench
            if args.startup:
                measure_startup(args.case, args.rheology, as_json=args.json)
                return 0
            if args.warmup < 0:
                raise CaseError(f"--warmup {args.warmup}: must be 0 or more")
            run_bench(particles=args.particles, steps=args.steps, threads=args.threads,
                      as_json=args.json, rheology=args.rheology, case=args.case, d0=args.d0,
                      warmup=args.warmup, backend=args.backend, bed=args.bed,
                      numerics={"wall_model": args.wall_model,
                                **({"fluid_collision": args.fluid_collision}
                                   if args.fluid_collision else {})})
            return 0
    except CaseError as error:
        print(f"debrismps: error: {error}", file=sys.stderr)
        return EXIT_USAGE
    return EXIT_USAGE


def _examples(args) -> int:
    from .shipped_examples import copy_examples, description, example_names

    if args.action == "copy":
        for path in copy_examples(args.names, args.to, force=args.force):
            print(f"wrote {path}")
        return 0
    names = example_names()
    width = max(map(len, names))
    for name in names:
        print(f"{name:<{width}}  {description(name)}")
    print("\nrun one: debrismps run NAME --out DIR; copy one to edit: "
          "debrismps examples copy NAME --to DIR")
    return 0


def _paraview(run_dir: Path) -> int:
    """Open the run in ParaView with its view script; without ParaView, say how to get it."""
    from .io.snapshots import VIEW_SCRIPT, write_view_script

    if not (run_dir / "particles.pvd").is_file() or not (run_dir / "case.json").is_file():
        raise CaseError(f"{str(run_dir)!r} is not a run directory with particle snapshots "
                        f"(no particles.pvd and case.json there)")
    script = run_dir / VIEW_SCRIPT.name
    if not script.is_file():  # a run of an earlier version
        write_view_script(run_dir)
    paraview = shutil.which("paraview")
    if paraview is None:
        print(f"ParaView is not installed (no 'paraview' command found). Get it from "
              f"https://www.paraview.org/download/ (or 'conda install -c conda-forge paraview', "
              f"or your system's package, e.g. 'apt install paraview'), then run "
              f"'debrismps paraview {run_dir}' again, or 'paraview --script={script.name}' in "
              f"{run_dir}.")
        return 0
    print(f"opening {run_dir / 'particles.pvd'} in ParaView ({paraview})")
    # The GUI runs a --script without __file__: the script finds the run from the working
    # directory.
    code = subprocess.call([paraview, f"--script={script.name}"], cwd=run_dir)
    if code:
        print(f"debrismps: ParaView stopped with exit code {code}", file=sys.stderr)
        return EXIT_RUN_FAILED
    return 0


def _profiles(args) -> int:
    from .plots import plot_profiles

    missing = [str(r) for r in args.runs if not (r / "profiles.csv").is_file()]
    if missing:
        raise CaseError(f"no profiles.csv in {', '.join(missing)} (set [measurements] "
                        f"profile_station and profile_times in the case)")
    check_figure_path(args.png, "--png")
    try:
        plot_profiles([(r.name, r) for r in args.runs], args.png, time=args.time)
    except OSError as error:
        raise CaseError(f"--png {str(args.png)!r} cannot be written: {error.strerror}") from None
    print(f"wrote {args.png}")
    return 0


def check_figure_path(path: Path, option: str) -> None:
    """A figure file matplotlib can write: a format it knows, in a folder that exists."""
    from matplotlib.backend_bases import FigureCanvasBase

    formats = FigureCanvasBase.get_supported_filetypes()
    if path.suffix.lstrip(".").lower() not in formats:
        raise CaseError(f"{option} {str(path)!r}: {path.suffix or 'no extension'} is not a figure "
                        f"format; end the name with one of "
                        f"{', '.join('.' + f for f in sorted(formats))}")
    if not path.parent.is_dir():
        raise CaseError(f"{option} {str(path)!r}: the folder {str(path.parent)!r} does not exist")


def _series(args) -> int:
    from .case import parse_assignment
    from .reproduce import run_reproduction

    if args.backend == "cuda" and (args.workers or 1) > 1:
        raise CaseError("--workers: the cases of a series on the GPU run one after another; "
                        "leave --workers out with --backend cuda")
    result, unfinished = run_reproduction(args.out, args.d0, args.end_time, force=args.force,
                                          progress=not args.quiet, backend=args.backend,
                                          workers=args.workers or 1,
                                          threads_per_worker=args.threads_per_worker,
                                          overrides=dict(map(parse_assignment, args.set)))
    if result:
        print(f"wrote the comparison in {args.out}")
    if unfinished:
        print(f"not completed: {', '.join(unfinished)}; run the same command again to continue "
              f"(completed cases are kept)", file=sys.stderr)
        return EXIT_RUN_FAILED
    return 0


def _run(args) -> int:
    from .case import load_case, parse_assignment
    from .run import run_case
    from .shipped_examples import locate_case

    case_file, note = locate_case(args.case)
    options = {"time.end_time": args.end_time, "particles.d0": args.d0,
               "numerics.backend": args.backend}
    overrides = dict(map(parse_assignment, args.set))
    overrides.update({key: value for key, value in options.items() if value is not None})
    case = load_case(case_file, overrides)
    if (args.out is None) == (args.resume is None):
        raise CaseError("give --out DIR for a new run, or --resume DIR to continue one")
    if args.resume and args.force:
        raise CaseError("--resume and --force exclude each other: --force would delete the run")
    out = args.resume or args.out
    if note:
        print(note)
    summary = run_case(case, out, force=args.force, progress=not args.quiet,
                       figures=not args.no_figures, resume=args.resume is not None,
                       case_file=case_file)
    print(f"{summary['status']}: {summary['message']}; {summary['steps']} steps, "
          f"{summary['wall_time_s']:.1f} s wall, {summary['particle_steps_per_s']:.3g} "
          f"particle-steps/s; results in {out}")
    return 0 if summary["status"] == "completed" else EXIT_RUN_FAILED


if __name__ == "__main__":
    sys.exit(main())
