"""The time of each pass of the step, each run alone: where a law's cost goes.

Builds the bench's dam break (``debrismps bench``'s case, about 100 000 particles) with the
given law, steps it ``--warmup`` times (compilation, and a state that has flowed), then runs
each pass of the step by itself ``--repeat`` times, in ``--rounds`` rounds, and prints the
milliseconds per run of each pass in each round. A pass run again on the same state does the
same work (the accelerations it adds are thrown away with the state), so its time is the
pass's own, without the others' effect on the caches.

    .venv/bin/python scripts/pass_times.py herschel_bulkley
    .venv/bin/python scripts/pass_times.py mu_of_i --repeat 40 --rounds 3
"""

from __future__ import annotations

import argparse
import time

from debrismps.backends import BACKENDS
from debrismps.backends.assemble import assemble
from debrismps.bench import bench_case


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("law", help="a registered law's name, as for bench --rheology")
    parser.add_argument("--particles", type=int, default=100_000)
    parser.add_argument("--warmup", type=int, default=60)
    parser.add_argument("--repeat", type=int, default=40)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    stepper = BACKENDS["cpu"](assemble(bench_case("dam_break", args.particles, None,
                                                  args.law)))
    for _ in range(args.warmup):
        stepper.step()
    stepper._dt = stepper.last_dt
    times: dict[str, list[float]] = {}
    for _ in range(args.rounds):
        for _, step_pass, owner in stepper.plan.passes:
            started = time.perf_counter()
            for _ in range(args.repeat):
                stepper._run(step_pass, owner, swap=False)
            elapsed = (time.perf_counter() - started) / args.repeat
            times.setdefault(step_pass.name, []).append(1e3 * elapsed)
    for name, rounds in times.items():
        print(f"{args.law:18s} {name:24s} " + " ".join(f"{t:6.2f}" for t in rounds) + "  ms")


if __name__ == "__main__":
    main()
