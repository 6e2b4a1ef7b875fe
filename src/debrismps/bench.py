"""``debrismps bench``: speed of the explicit MPS step on a 3-D dam break.

The case is a water column a x 2a x a (a = 0.1 m) in a closed tank 4a x a with no-slip walls;
d0 is chosen to give about the requested particle count (fluid plus walls). After warm-up
steps (numba compilation, and enough flow that the neighbour list is rebuilt as in a real run)
a fixed number of steps is timed.
"""

from __future__ import annotations

import json
import resource
import time

import numba

from .case import estimate_particles, parse_case
from .run import build_stepper

COLUMN = 0.1


def dam_break_case(particles: int, rheology: str = "newtonian") -> dict:
    law = {"law": "newtonian"} if rheology == "newtonian" else {"law": "tsubaki"}

    def raw(d0: float) -> dict:
        return {"case": {"name": "bench_dam_break"}, "rheology": law,
                "geometry": {"type": "dam_break", "length": 4 * COLUMN, "width": COLUMN,
                             "height": 2.5 * COLUMN, "column_length": COLUMN,
                             "column_height": 2 * COLUMN},
                "particles": {"d0": d0}, "time": {"end_time": 1.0}}

    low, high = COLUMN / 200, COLUMN / 4
    for _ in range(40):  # the count falls monotonically with d0: bisect on a log scale
        mid = (low * high) ** 0.5
        if estimate_particles(parse_case(raw(mid))) > particles:
            low = mid
        else:
            high = mid
    return raw(high)


def run_bench(particles: int = 100_000, steps: int = 50, threads: int | None = None,
              as_json: bool = False, warmup: int = 100, rheology: str = "newtonian") -> dict:
    if threads is not None:
        numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    case = parse_case(dam_break_case(particles, rheology))
    compile_started = time.perf_counter()
    stepper = build_stepper(case)
    for _ in range(warmup):
        stepper.step()
    warm_s = time.perf_counter() - compile_started

    stepper.counters = type(stepper.counters)()
    started = time.perf_counter()
    for _ in range(steps):
        stepper.step()
    elapsed = time.perf_counter() - started
    counters = stepper.counters
    n = stepper.state.size
    result = {
        "case": "dam_break",
        "rheology": rheology,
        "particles": n,
        "d0": case.particles.d0,
        "steps": steps,
        "threads": numba.get_num_threads(),
        "seconds": elapsed,
        "particle_steps_per_s": n * steps / elapsed,
        "pair_interactions_per_s": counters.pair_visits / elapsed,
        "neighbour_pairs_per_particle": stepper.neighbour_list.pair_count / n,
        "neighbour_list_builds": stepper.neighbour_list.builds,
        "phase_seconds_per_step": {k: v / steps for k, v in counters.phase_seconds.items()},
        "warmup_seconds": warm_s,
        "peak_memory_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }
    if as_json:
        print(json.dumps(result, indent=2))
    else:
        print(f"dam break ({rheology}), {n} particles (d0 = {case.particles.d0:.4g} m), "
              f"{steps} steps, {result['threads']} threads")
        print(f"  particle-steps/s     {result['particle_steps_per_s']:.3g}")
        print(f"  pair interactions/s  {result['pair_interactions_per_s']:.3g}")
        print(f"  neighbours/particle  {result['neighbour_pairs_per_particle']:.1f} "
              f"(re + skin), list builds {result['neighbour_list_builds']}")
        for phase, seconds in result["phase_seconds_per_step"].items():
            print(f"  {phase:<20} {1e3 * seconds:8.2f} ms/step")
        print(f"  warm-up ({warmup} steps incl. compilation) {warm_s:.1f} s, "
              f"peak memory {result['peak_memory_mib']:.0f} MiB")
    return result
