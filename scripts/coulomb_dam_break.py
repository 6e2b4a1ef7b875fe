"""A Coulomb dam break on an incline against the shallow-water solution (Mangeney et al.
2000; Faccanoni & Mangeney 2012): a reservoir h0 = 50 mm deep and 0.5 m long released on a
plane at phi = 30 degrees with a free-slip bed under Coulomb's friction delta = 20 degrees
(tan delta = 0.364) and water's viscosity in the bulk, in a slab periodic across. The front,
from the dam, is x_f(t) = (2 c + m0 t / 2) t, c = sqrt(g h0 cos phi), m0 = g cos phi
(tan phi - tan delta), in the shallow limit. Prints the front and its relative error every
0.05 s (docs/bed.md, "A Coulomb dam break on an incline").

    python scripts/coulomb_dam_break.py [D0] [NORMAL_STRESS]
"""

import math
import sys

from debrismps.analysis.front import front_position
from debrismps.solver.schedules import TimeInterval
from debrismps.validation.common import example_case, simulation_for

PHI, DELTA, DEPTH, LENGTH, G = 30.0, 20.0, 0.05, 0.5, 9.81


def shallow_front(t: float) -> float:
    """The front's distance from the dam at t (Mangeney et al. 2000)."""
    phi = math.radians(PHI)
    c = math.sqrt(G * DEPTH * math.cos(phi))
    m0 = G * math.cos(phi) * (math.tan(phi) - math.tan(math.radians(DELTA)))
    return (2.0 * c + 0.5 * m0 * t) * t


def main() -> None:
    d0 = float(sys.argv[1]) if len(sys.argv) > 1 else 0.005
    normal_stress = sys.argv[2] if len(sys.argv) > 2 else "overburden"
    case = example_case("dam_break", {
        "case": {"name": "coulomb_dam_break"},
        "geometry": {"length": 1.8, "width": 6 * d0, "height": 0.1, "column_length": LENGTH,
                     "column_height": DEPTH, "wall": "slip"},
        "particles": {"d0": d0, "re": 2.1}, "gravity": {"slope_deg": PHI},
        "bed": {"law": "coulomb", "mu": math.tan(math.radians(DELTA)),
                "normal_stress": normal_stress},
        "time": {"end_time": 0.6}, "numerics": {"sound_speed": 15.0}})
    sim = simulation_for(case, False)
    fronts = []
    sim.add_callback("front", lambda s: fronts.append(
        (s.time, front_position(s.state, s.stepper.neighbourhood, d0))), TimeInterval(0.05))
    print(sim.run().message)
    print("t [s], front from the dam [m], shallow solution [m], relative error")
    for t, x in fronts[1:]:
        reference = shallow_front(t)
        print(f"{t:.2f}, {x - LENGTH:.4f}, {reference:.4f}, {(x - LENGTH) / reference - 1:+.3f}")


if __name__ == "__main__":
    main()
