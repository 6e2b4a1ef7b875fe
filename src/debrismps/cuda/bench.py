"""Throughput of the CUDA backend on the bench cases of ``debrismps.bench`` (``run_cuda_bench``)."""

from __future__ import annotations

import json
import time

from ..bench import bench_case, timed_steps
from ..solver.assemble import assemble
from .stepper import CudaExplicitMPS


def run_cuda_bench(particles: int = 100_000, steps: int = 50, warmup: int = 10,
                   rheology: str = "newtonian", as_json: bool = False,
                   case: str = "dam_break", d0: float | None = None) -> dict:
    """Step a bench case (the dam break of about ``particles`` particles, or the running
    flume) on the device; prints and returns particle-steps/s (every particle held) and the
    seconds per step of each phase.

    The ``warmup`` steps first compile the kernels (the first run of a process) and are not
    timed. Phase times come from CUDA events on the device's timeline.
    """
    started = time.perf_counter()
    chosen = bench_case(case, particles, d0, rheology)
    stepper = CudaExplicitMPS(assemble(chosen))
    for _ in range(warmup):
        stepper.step()
    warm_s = time.perf_counter() - started
    held, elapsed, builds = timed_steps(stepper, steps)
    n = stepper.state.size
    result = {
        "backend": "cuda",
        "case": case,
        "device": stepper.device,
        "rheology": chosen.rheology.law,
        "particles": n,
        "d0": chosen.particles.d0,
        "steps": steps,
        "seconds": elapsed,
        "particle_steps_per_s": held / elapsed,
        "pair_interactions_per_s": stepper.counters.pair_visits / elapsed,
        "ms_per_step": 1e3 * elapsed / steps,
        "phase_ms_per_step": {k: 1e3 * v / steps
                              for k, v in stepper.counters.phase_seconds.items()},
        "neighbour_list_builds": builds,
        "neighbour_pairs": stepper.neighbour_list.pair_count,
        "setup_and_warmup_s": warm_s,
    }
    if as_json:
        print(json.dumps(result, indent=2))
    else:
        phases = "  ".join(f"{k} {v:.2f}" for k, v in result["phase_ms_per_step"].items())
        print(f"cuda {case} ({result['rheology']}) on {result['device']}: {n} particles, "
              f"{steps} steps: "
              f"{result['particle_steps_per_s']:.3g} particle-steps/s, "
              f"{result['ms_per_step']:.2f} ms/step ({phases} ms), "
              f"{result['neighbour_list_builds']} list builds; setup+warmup {warm_s:.1f} s")
    return result
