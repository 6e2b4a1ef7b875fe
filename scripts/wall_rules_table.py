"""The effect of each wall and collision switch on every validation case (docs/method.md).

Runs the validation cases (the sliding layer at the case file's d0 only) once per set of
[numerics] switches and prints a markdown table of each case's metric, with a mark where it
fails its tolerance; the numbers go to wall_rules_table.json in the output directory.
``--only TEXT`` runs the rows whose label holds TEXT, ``--cases NAME ...`` those cases only.

    .venv/bin/python scripts/wall_rules_table.py --out runs/wall_rules
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from debrismps.validation import (closed_tank, common, dam_break, hydrostatic, lake_at_rest,
                                  poiseuille, sliding_layer, uniform_flow)

SWITCHES = {
    "default (walls along their normal, collisions at 0.9 d0)": {},
    "fluid pairs separated by position at 0.9 d0": {"fluid_collision": "position"},
    "textbook walls (along the pair), 0.9 d0": {"wall_collision": "pair", "wall_pressure": "pair"},
    "wall collisions along the normal only": {"wall_pressure": "pair"},
    "wall pressure along the normal, the gradient renormalised": {"wall_pressure": "renormalised"},
    "wall particles' pressure from the fluid": {"wall_particle_pressure": "fluid"},
    "wall particles' pressure from the fluid, the gradient renormalised":
        {"wall_particle_pressure": "fluid", "wall_pressure": "renormalised"},
    "wall pressure along the normal only": {"wall_collision": "pair"},
    "pressure gradient in pairs p_i + p_j": {"pressure_gradient": "sum"},
    "pressure gradient in pairs p_i + p_j, wall particles' pressure from the fluid":
        {"pressure_gradient": "sum", "wall_particle_pressure": "fluid"},
    "pressure gradient in pairs p_i + p_j, the candidate wall rules":
        {"pressure_gradient": "sum", "wall_particle_pressure": "fluid",
         "wall_pressure": "renormalised"},
    "walls by their surface": {"wall_model": "surface"},
    "walls by their surface, pressure gradient in pairs p_i + p_j":
        {"wall_model": "surface", "pressure_gradient": "sum"},
    "default walls, collisions at 0.5 d0": {"collision_distance": 0.5},
    "textbook walls, collisions at 0.5 d0": {"wall_collision": "pair", "wall_pressure": "pair",
                                             "collision_distance": 0.5},
}
CASES = {
    "sliding_layer": lambda out: sliding_layer.run(out, progress=False, refined=False),
    "sliding_layer_oblique": lambda out: sliding_layer.run(out, progress=False, refined=False,
                                                           name="sliding_layer_oblique"),
    "uniform_tsubaki_oblique": lambda out: uniform_flow.run_tsubaki_oblique(out, progress=False),
    "lake_in_a_bowl": lambda out: lake_at_rest.run(out, progress=False),
    "hydrostatic": lambda out: hydrostatic.run(out, progress=False),
    "closed_tank": lambda out: closed_tank.run(out, progress=False),
    "closed_tank_inclined": lambda out: closed_tank.run_inclined(out, progress=False),
    "plate_in_a_tank": lambda out: closed_tank.run_plate(out, progress=False),
    "poiseuille": lambda out: poiseuille.run(out, progress=False),
    "dam_break": lambda out: dam_break.run(out, progress=False),
    "uniform_tsubaki": lambda out: uniform_flow.run_tsubaki(out, progress=False),
    "film_newtonian": lambda out: uniform_flow.run_newtonian(out, progress=False),
}
MODULES = (closed_tank, dam_break, hydrostatic, lake_at_rest, poiseuille, sliding_layer,
           uniform_flow)


def with_numerics(numerics: dict):
    """``common.example_case`` with the [numerics] switches added to every case it reads."""
    def example_case(name, overrides=None):
        merged = dict(overrides or {})
        merged["numerics"] = {**merged.get("numerics", {}), **numerics}
        return common.example_case(name, merged)
    return example_case


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--only", default="", help="run the rows whose label holds this")
    parser.add_argument("--cases", nargs="*", default=list(CASES), choices=list(CASES),
                        help="the cases to run (all by default)")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    table: dict[str, dict] = {}
    for label, numerics in SWITCHES.items():
        if args.only not in label:
            continue
        for module in MODULES:
            module.example_case = with_numerics(numerics)
        row = {}
        for name, run in CASES.items():
            if name not in args.cases:
                continue
            result = run(args.out / name).as_dict()
            row[name] = {"value": result["value"], "passed": result["passed"],
                         "tolerance": result["tolerance"]}
            print(f"{label} | {name}: {result['value']:.4g}", flush=True)
        table[label] = {"numerics": numerics, "cases": row}
        (args.out / "wall_rules_table.json").write_text(json.dumps(table, indent=2))
    ran = [name for name in CASES if name in args.cases]
    print("| switches | " + " | ".join(ran) + " |")
    print("|---" * (len(ran) + 1) + "|")
    for label, entry in table.items():
        cells = [f"{c['value']:.3g}" + ("" if c["passed"] else " ✗") for c in entry["cases"].values()]
        print(f"| {label} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
