"""The energy-line check of the terrain (docs/terrain.md, "The energy line"): the synthetic
torrent's release, its fan 600 m longer and the DEM uncropped, with a Coulomb bed (mu = 0.3), a nearly inviscid
bulk (water's viscosity by default) and no other loss. The centre of mass should stop where the line of slope mu from its start
meets its path: z_0 - z = mu L, L the distance travelled in plan. Prints the centre of mass
over time, where it stopped, and the energy line's prediction along the path it took.

    python scripts/energy_line.py [OUT.json] [--d0 D] [--end-time T] [--wall-model surface]
"""

import argparse
import json
import math
import sys
from importlib import resources
from pathlib import Path

import numpy as np

from debrismps.case import parse_case, read_case_table
from debrismps.kinds import Kind
from debrismps.solver.schedules import TimeInterval
from debrismps.validation.common import simulation_for

MU = 0.3


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("out", nargs="?", default="energy_line.json")
    parser.add_argument("--d0", type=float, default=1.0)
    parser.add_argument("--end-time", type=float, default=90.0)
    parser.add_argument("--viscosity", type=float, default=1.0e-6)  # m^2/s
    parser.add_argument("--sound-speed", type=float, default=130.0)  # m/s
    parser.add_argument("--wall-model", choices=["particles", "surface"], default="particles")
    args = parser.parse_args()
    path = resources.files("debrismps").joinpath("examples", "terrain_torrent.toml")
    with resources.as_file(path) as file:
        raw = read_case_table(file, {"particles.d0": args.d0, "time.end_time": args.end_time,
                                     "case.name": "energy_line",
                                     "rheology.kinematic_viscosity": args.viscosity,
                                     "numerics.sound_speed": args.sound_speed,
                                     "numerics.wall_model": args.wall_model})
    # the torrent with a fan 600 m longer, so that the mass stays on it
    sys.path.insert(0, str(Path(__file__).parent))
    from make_torrent_dem import COLUMNS, write
    dem = Path(args.out).with_suffix(".tif")
    write(dem, columns=COLUMNS + 300)
    raw["geometry"]["dem"] = str(dem.resolve())
    del raw["geometry"]["crop"]  # the whole width: the mass spreads on the fan
    raw["bed"] = {"law": "coulomb", "mu": MU}
    case = parse_case(raw)
    sim = simulation_for(case, True)
    track = []

    def centre(s):
        fluid = s.state.kind == Kind.FLUID
        track.append([s.time, int(fluid.sum()), *s.state.position[fluid].mean(axis=0)])

    sim.add_callback("centre_of_mass", centre, TimeInterval(0.5))
    outcome = sim.run()
    track = np.array(track)
    xy, z = track[:, 2:4], track[:, 4]
    path_length = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])
    # where the line of slope mu from the start meets the path: z0 - z(L) = mu L
    excess = (z[0] - z) - MU * path_length
    crossing = int(np.argmax(excess < 0)) if np.any(excess[1:] < 0) else None
    result = {"status": outcome.status, "message": outcome.message, "mu": MU, "d0": args.d0,
              "start": track[0, 2:].tolist(), "end": track[-1, 2:].tolist(),
              "travelled_in_plan_m": float(path_length[-1]),
              "drop_m": float(z[0] - z[-1]),
              "runout_angle_deg": math.degrees(math.atan2(z[0] - z[-1], path_length[-1])),
              "energy_line_angle_deg": math.degrees(math.atan(MU)),
              "energy_line_met_at_m": None if crossing is None else float(path_length[crossing]),
              "fluid_left": int(track[-1, 1]), "track": track.tolist()}
    with open(args.out, "w") as stream:
        json.dump(result, stream, indent=1)
    print({k: v for k, v in result.items() if k != "track"})


if __name__ == "__main__":
    main()
