"""``debrismps bench``: speed of the explicit MPS step.

Two cases:

* ``dam_break``: a water column a x 2a x a (a = 0.1 m) in a closed tank 4a x a with no-slip
  walls, of Newtonian fluid or of any registered law with its default parameters
  (``--rheology LAW``); with a bed law (``--bed LAW``, ``BED_LAWS``) the walls are free-slip,
  as a bed law needs, and the bed law acts on all of them;
* ``flume_tsubaki``: the paper's flume, case (a), already running: the shipped case file with
  a 5 cm layer of Tsubaki fluid over its whole length at the inflow velocity, plus the inflow.
  Most of its wall particles (side walls above the flow) are held but out of reach of the flow.

Either case runs with the walls by their particles (the default) or by their surface
(``--wall-model surface``, ``[numerics] wall_model``), and with any of the rules between two
close moving particles (``--fluid-collision``, ``[numerics] fluid_collision``).

d0 is chosen to give about the requested particle count (fluid plus walls) unless given.
After warm-up steps (numba compilation, and enough flow that the neighbour list is rebuilt as
in a real run) a fixed number of steps is timed. Particle-steps/s counts every particle held.
The same bench runs on either backend (``backend="cpu"`` or ``"cuda"``): the stepper comes
from ``backends.BACKENDS``; the CUDA stepper times its phases with events on the device's
timeline, the CPU one with the host's clock.

``--startup`` instead times two fresh processes that build a small case and take one step:
the first with an empty numba cache (cold: everything compiles), the second with the cache
the first one filled (warm).
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from importlib import resources

import numba

from .backends import BACKENDS
from .backends.assemble import assemble
from .case import estimate_particles, parse_case, read_case_table
from .kinds import Kind

COLUMN = 0.1
CASES = ("dam_break", "flume_tsubaki", "flume_check_dam")
# A bed law's parameters in the bench: Voellmy's within the ranges RAMMS users calibrate for
# debris flows (mu 0.05-0.4, xi 100-1000 m/s^2), Coulomb's with the same mu.
BED_LAWS = {"voellmy": {"law": "voellmy", "mu": 0.2, "xi": 500.0},
            "coulomb": {"law": "coulomb", "mu": 0.2}}
FLUME_DEPTH = 0.05  # m: the paper's inflow depth, 0.0035 m^3/s at 1 m/s in 7 cm


def dam_break_raw(d0: float, rheology: str = "newtonian", bed: str | None = None,
                  numerics: dict | None = None) -> dict:
    raw = {"case": {"name": "bench_dam_break"}, "rheology": {"law": rheology},
           "geometry": {"type": "dam_break", "length": 4 * COLUMN, "width": COLUMN,
                        "height": 2.5 * COLUMN, "column_length": COLUMN,
                        "column_height": 2 * COLUMN},
           "particles": {"d0": d0}, "time": {"end_time": 1.0},
           "numerics": dict(numerics or {})}
    if bed is not None:
        raw["geometry"]["wall"] = "slip"
        raw["bed"] = BED_LAWS[bed]
    return raw


def flume_case(d0: float, numerics: dict | None = None, structures: tuple = ()):
    path = resources.files("debrismps").joinpath("examples", "flume_tsubaki.toml")
    with resources.as_file(path) as file:
        raw = read_case_table(file, {"particles.d0": d0, "geometry.initial_depth": FLUME_DEPTH,
                                     "case.name": "bench_flume_tsubaki",
                                     **{f"numerics.{k}": v for k, v in (numerics or {}).items()}})
    raw["structures"] = [dict(s) for s in structures]
    return parse_case(raw, source="the bench flume")


# flume_check_dam: the bench flume with the closed check dam of examples/flume_check_dam.toml
CHECK_DAM = {"name": "check_dam", "shape": "check_dam", "x": 1.5, "thickness": 0.02,
             "height": 0.08}


def _d0_for(particles: int, make) -> float:
    """d0 that gives about ``particles`` (the count falls monotonically with d0)."""
    low, high = COLUMN / 400, COLUMN / 4
    for _ in range(40):  # bisect on a log scale
        mid = (low * high) ** 0.5
        if estimate_particles(make(mid)) > particles:
            low = mid
        else:
            high = mid
    return high


def bench_case(name: str, particles: int = 100_000, d0: float | None = None,
               rheology: str = "newtonian", bed: str | None = None,
               numerics: dict | None = None):
    """The bench case ``name`` at d0 or about ``particles``, with the ``[numerics]``
    settings ``numerics`` (the case file's otherwise)."""
    if name == "dam_break":
        def make(spacing):
            return parse_case(dam_break_raw(spacing, rheology, bed, numerics))
    elif name in ("flume_tsubaki", "flume_check_dam"):
        if bed is not None:
            raise ValueError("a bed law is benched on the dam break (--case dam_break)")
        structures = (CHECK_DAM,) if name == "flume_check_dam" else ()

        def make(spacing):
            return flume_case(spacing, numerics, structures)
    else:
        raise ValueError(f"unknown bench case {name!r}; choose from {', '.join(CASES)}")
    return make(d0 if d0 is not None else _d0_for(particles, make))


def dam_break_case(particles: int, rheology: str = "newtonian") -> dict:
    """Raw case dict of the dam break with about ``particles`` particles (tests use it)."""
    return dam_break_raw(_d0_for(particles, lambda d: parse_case(dam_break_raw(d, rheology))),
                         rheology)


def _peak_memory_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def timed_steps(stepper, steps: int) -> tuple[int, float, int]:
    """Step ``steps`` times from fresh counters; returns (particle-steps, counting every
    particle held at each step, seconds, neighbour-list builds)."""
    stepper.counters = type(stepper.counters)()
    builds_before = stepper.neighbour_list.builds
    started = time.perf_counter()
    held = 0
    for _ in range(steps):
        held += stepper.state.size  # the inflow adds particles as it runs
        stepper.step()
    return held, time.perf_counter() - started, stepper.neighbour_list.builds - builds_before


def run_bench(particles: int = 100_000, steps: int = 50, threads: int | None = None,
              as_json: bool = False, warmup: int = 100, rheology: str = "newtonian",
              case: str = "dam_break", d0: float | None = None, backend: str = "cpu",
              bed: str | None = None, numerics: dict | None = None) -> dict:
    """Step a bench case on ``backend`` with the ``[numerics]`` settings ``numerics``;
    prints and returns the throughput, the time of each phase and the memory (the host
    process's)."""
    if threads is not None:
        numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    chosen = bench_case(case, particles, d0, rheology, bed, numerics)
    baseline_mib = _peak_memory_mib()  # interpreter, numpy, numba: before any particle
    compile_started = time.perf_counter()
    stepper = BACKENDS[backend](assemble(chosen))
    for _ in range(warmup):
        stepper.step()
    warm_s = time.perf_counter() - compile_started

    held, elapsed, builds = timed_steps(stepper, steps)
    counters = stepper.counters
    state = stepper.state
    n = state.size
    law = chosen.rheology.law
    result = {
        "backend": backend,
        "device": stepper.device,
        "case": case,
        "rheology": law,
        "bed": bed,
        "wall_model": chosen.numerics.wall_model,
        "fluid_collision": chosen.numerics.fluid_collision,
        "particles": n,
        "fluid_particles": int(state.count(Kind.FLUID)),
        "listed_particles": int(stepper.listed.size),
        "d0": chosen.particles.d0,
        "steps": steps,
        "threads": numba.get_num_threads(),
        "seconds": elapsed,
        "ms_per_step": 1e3 * elapsed / steps,
        "particle_steps_per_s": held / elapsed,
        "pair_interactions_per_s": counters.pair_visits / elapsed,
        "neighbour_pairs_per_listed_particle": stepper.neighbour_list.pair_count / max(
            1, stepper.listed.size),
        "neighbour_list_builds": builds,
        "phase_seconds_per_step": {k: v / steps for k, v in counters.phase_seconds.items()},
        "warmup_steps": warmup,
        "warmup_seconds": warm_s,
        "peak_memory_mib": _peak_memory_mib(),
        "baseline_memory_mib": baseline_mib,
    }
    # What the particles cost: the peak above the baseline of an interpreter with the
    # libraries loaded, per particle held (on the host: the device's arrays are not in it).
    result["memory_bytes_per_particle"] = (result["peak_memory_mib"] - baseline_mib) * 2**20 / n
    if as_json:
        print(json.dumps(result, indent=2))
    else:
        laws = law if bed is None else f"{law}, {bed} bed on free-slip walls"
        laws += ", walls by their surface" if chosen.numerics.wall_model == "surface" else ""
        laws += f", {chosen.numerics.fluid_collision} collisions"
        print(f"{case} ({laws}) on {result['device']}, {n} particles "
              f"({result['fluid_particles']} fluid, {result['listed_particles']} with a "
              f"neighbour list; d0 = {chosen.particles.d0:.4g} m), {steps} steps")
        print(f"  particle-steps/s     {result['particle_steps_per_s']:.3g}")
        print(f"  pair interactions/s  {result['pair_interactions_per_s']:.3g}")
        print(f"  ms/step              {result['ms_per_step']:.2f}")
        print(f"  neighbours/listed    {result['neighbour_pairs_per_listed_particle']:.1f} "
              f"(re + skin), list builds {result['neighbour_list_builds']}")
        for phase, seconds in result["phase_seconds_per_step"].items():
            print(f"  {phase:<20} {1e3 * seconds:8.2f} ms/step")
        print(f"  warm-up ({warmup} steps incl. compilation) {warm_s:.1f} s, peak memory "
              f"{result['peak_memory_mib']:.0f} MiB ({baseline_mib:.0f} MiB before the case: "
              f"{result['memory_bytes_per_particle']:.0f} B/particle)")
    return result


_STARTUP_SCRIPT = """
import time
started = time.perf_counter()
from debrismps.bench import bench_case
from debrismps.backends import make_stepper
stepper = make_stepper(bench_case({case!r}, 5000, rheology={rheology!r}))
stepper.step()
print(time.perf_counter() - started)
"""


def measure_startup(case: str = "dam_break", rheology: str = "newtonian",
                    as_json: bool = False) -> dict:
    """Seconds from a fresh interpreter to the end of the first step, cold and warm cache."""
    script = _STARTUP_SCRIPT.format(case=case, rheology=rheology)
    times = {}
    with tempfile.TemporaryDirectory(prefix="debrismps-numba-cache-") as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for label in ("cold", "warm"):
            begun = time.perf_counter()
            done = subprocess.run([sys.executable, "-c", script], env=env, check=True,
                                  capture_output=True, text=True)
            times[label] = {"process_seconds": time.perf_counter() - begun,
                            "import_to_first_step_seconds": float(done.stdout.split()[-1])}
    result = {"case": case, "rheology": rheology, "startup": times}
    if as_json:
        print(json.dumps(result, indent=2))
    else:
        for label, t in times.items():
            print(f"{label} start ({case}, {rheology}): {t['process_seconds']:.1f} s to the end "
                  f"of the first step ({t['import_to_first_step_seconds']:.1f} s after the "
                  f"interpreter started)")
    return result
