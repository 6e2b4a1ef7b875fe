"""Where each layer of the sliding layer gains or loses speed: the x-velocity each term of the
step (the law's viscous term, the collisions, the pressure gradient) has given it, per layer,
as a share of g sin(theta) t (docs/validation.md, "The no-slip start-up").

Each step, the fluid particles are binned by layer (z / d0 at the step's start) and each term's
x-velocity change is summed per layer (``analysis.stress_budget.StressBudget.layer_changes``)
and divided by the layer's particles at the start; every ``--every`` seconds a row shows each
layer's u / (g sin(theta) t) and the three terms' shares of g sin(theta) t (what is left of
1 - u/(g sin t) is the particles' moving between layers). ``--numerics`` takes a [numerics]
table as JSON, ``--jitter`` moves each fluid particle from the lattice by up to that share of
d0 (a uniform random offset on each axis, seed 1) before the first step.

    .venv/bin/python scripts/sliding_layer_budget.py --bed noslip --d0 0.005 --end 0.35
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np

from debrismps.analysis.stress_budget import StressBudget
from debrismps.kinds import Kind
from debrismps.solver.schedules import TimeInterval
from debrismps.validation.common import example_case, simulation_for

# the budget's terms, as ``StressBudget`` names them: the law's (here the viscous term), the
# collisions', the pressure gradient's
TERMS = ("law", "collision", "pressure")


def layer_of(z: np.ndarray, d0: float, layers: int) -> np.ndarray:
    return np.clip((z / d0).astype(int), 0, layers - 1)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bed", choices=("slip", "noslip"), default="noslip")
    parser.add_argument("--d0", type=float, default=0.005)
    parser.add_argument("--end", type=float, default=0.35)
    parser.add_argument("--every", type=float, default=0.05)
    parser.add_argument("--numerics", type=json.loads, default={})
    parser.add_argument("--jitter", type=float, default=0.0)
    args = parser.parse_args()
    case = example_case("sliding_layer", {"geometry": {"bed": args.bed},
                                          "particles": {"d0": args.d0},
                                          "numerics": args.numerics,
                                          "time": {"end_time": args.end}})
    sim = simulation_for(case, False)
    if args.jitter:
        fluid = sim.state.kind == Kind.FLUID
        offset = np.random.default_rng(1).uniform(-1.0, 1.0, (fluid.sum(), 3))
        sim.state.position[fluid] += args.jitter * args.d0 * offset
    layers = round(case.geometry.depth / args.d0)
    along = case.gravity.magnitude * math.sin(math.radians(case.gravity.slope_deg))
    budget = StressBudget(np.arange(1, layers) * args.d0, area=1.0, particle_mass=1.0,
                          gravity_along=along, start_time=0.0)  # the layers' planes
    sim.stepper.pass_observers.append(budget)
    fluid = sim.state.kind == Kind.FLUID
    count = np.bincount(layer_of(sim.state.position[fluid, 2], args.d0, layers),
                        minlength=layers)
    print("t [s] | u / (g sin t), layers from the bed | "
          + " | ".join(f"{t} / (g sin t)" for t in TERMS))

    def row(s) -> None:
        if s.time <= 0.0:
            return
        fluid = s.state.kind == Kind.FLUID
        layer = layer_of(s.state.position[fluid, 2], args.d0, layers)
        u = np.bincount(layer, weights=s.state.velocity[fluid, 0], minlength=layers) \
            / np.bincount(layer, minlength=layers)
        scale = along * s.time
        changes = budget.layer_changes()
        print(f"{s.time:.3f} | " + " ".join(f"{x:.3f}" for x in u / scale) + " | "
              + " | ".join(" ".join(f"{x:+.3f}" for x in changes[t] / count / scale)
                           for t in TERMS), flush=True)

    sim.add_callback("budget", row, TimeInterval(args.every))
    sim.run()


if __name__ == "__main__":
    main()
