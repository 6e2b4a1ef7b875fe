"""``debrismps validate``: run every validation case, write its figure and validation.json."""

from __future__ import annotations

import sys
from pathlib import Path

from ..io.files import write_json
from ..io.ownership import claim
from . import (bed_friction, closed_tank, dam_break, granular_collapse, hydrostatic,
               jet_on_a_plate, lake_at_rest, operators, poiseuille, sliding_layer, slump,
               uniform_flow, viscoplastic)
from ..case import CaseError
from ..solver.simulation import StopRequest, restore_signals, route_stop_signals

CASES = {
    "operators": operators.run,
    "hydrostatic": hydrostatic.run,
    "closed_tank": closed_tank.run,
    "closed_tank_inclined": closed_tank.run_inclined,
    "plate_in_a_tank": closed_tank.run_plate,
    "block_in_a_tank": closed_tank.run_block,
    "plate_structure_in_a_tank": closed_tank.run_plate_structure,
    "plate_structure_inclined": closed_tank.run_plate_structure_inclined,
    "jet_on_a_plate": jet_on_a_plate.run,
    "v_channel_at_rest": closed_tank.run_v_channel,
    "lake_in_a_bowl": lake_at_rest.run,
    "poiseuille": poiseuille.run,
    "dam_break": dam_break.run,
    "uniform_tsubaki": uniform_flow.run_tsubaki,
    "uniform_tsubaki_oblique": uniform_flow.run_tsubaki_oblique,
    "uniform_takahashi": uniform_flow.run_takahashi,
    "uniform_egashira": uniform_flow.run_egashira,
    "uniform_mu_of_i": uniform_flow.run_mu_of_i,
    "film_newtonian": uniform_flow.run_newtonian,
    "sliding_layer": sliding_layer.run,
    "sliding_layer_oblique": sliding_layer.run_oblique,
    "bingham": viscoplastic.run_bingham,
    "bingham_at_rest": viscoplastic.run_at_rest,
    "herschel_bulkley_thickening": viscoplastic.run_thickening,
    "herschel_bulkley_thinning": viscoplastic.run_thinning,
    "quadratic": viscoplastic.run_quadratic,
    "voellmy_layer": bed_friction.run_voellmy,
    "coulomb_layer": bed_friction.run_coulomb,
    "granular_collapse_a0.5": granular_collapse.run_a05,
    "granular_collapse_a1": granular_collapse.run_a1,
    "granular_collapse_a2": granular_collapse.run_a2,
    "granular_collapse_a4": granular_collapse.run_a4,
    "slump_bingham_tau0.1": slump.run_tau01,
    "slump_bingham_tau0.2": slump.run_tau02,
}


def run_validation(out: Path, only: list[str] | None = None, force: bool = False,
                   progress: bool = True) -> list[dict]:
    names = only or list(CASES)
    unknown = [n for n in names if n not in CASES]
    if unknown:
        raise CaseError(f"--only {' '.join(unknown)}: unknown case; choose from {', '.join(CASES)}")
    out = Path(out)
    report: list[dict] = []
    stop = StopRequest()
    with claim(out, force=force):
        previous = route_stop_signals(stop)
        try:
            for number, name in enumerate(names):
                result = CASES[name](out, progress=progress).as_dict()
                if stop.requested:  # the case's run was cut short: its value judges nothing
                    result.update(passed=False, interrupted=True)
                report.append(result)
                write_json(out / "validation.json", {"cases": report})
                mark = "INTERRUPTED" if stop.requested else "pass" if result["passed"] else "FAIL"
                print(f"{mark}  {name:<12} {result['metric']}: {result['value']:.4g} "
                      f"(tolerance {result['tolerance']:.3g})  figure {result['figure']}")
                if stop.requested:
                    print(f"validate: interrupted; not run: {', '.join(names[number + 1:])}"
                          if number + 1 < len(names) else "validate: interrupted",
                          file=sys.stderr)
                    break
        finally:
            restore_signals(previous)
    return report
