"""How much case (a) depends on the choices the paper leaves open: one table, one row per run.

Each row is one run of ``debrismps sensitivity`` (case (a) with d_m, mu or the A preset
changed from the defaults), measured with the same rules as the reproduction
(``analysis.reproduction.case_metrics``): the front at 0.5, 1.0, 1.5 s and, at x = 1.2 m at
the end of the run, the near-bed and surface velocities and the flow depth.
"""

from __future__ import annotations

from pathlib import Path

from ..io.files import write_atomic, write_json
from .reproduction import case_metrics

FRONT_TIMES = (0.5, 1.0, 1.5)


def _front(metrics: dict, t: float):
    fronts = {float(k): v for k, v in (metrics.get("front_m") or {}).items()}
    return fronts.get(t)


def _cell(value, digits: int = 2, unit: str = "") -> str:
    return "—" if value is None else f"{value:.{digits}f}{unit}"


def write_sensitivity(out: Path, runs: dict[str, Path], labels: dict[str, str],
                      settings: dict) -> dict:
    """Write ``sensitivity.json`` and ``sensitivity.md`` for the runs; returns the JSON."""
    profile_time = min(2.0, settings["end_time"])
    rows = {}
    for key, run_dir in runs.items():
        metrics = case_metrics(run_dir, profile_time=profile_time, front_times=FRONT_TIMES)
        rows[key] = {"label": labels.get(key, key),
                     "front_m": {t: _front(metrics, t) for t in FRONT_TIMES},
                     "near_bed_velocity_m_s": metrics.get("near_bed_velocity_m_s"),
                     "surface_velocity_m_s": metrics.get("surface_velocity_m_s"),
                     "flow_depth_m": metrics.get("flow_depth_m"),
                     "wall_time_s": metrics.get("wall_time_s"),
                     "status": metrics.get("status")}
    result = {"settings": settings, "profile_time_s": profile_time, "runs": rows}
    write_json(out / "sensitivity.json", {**result, "runs": {
        k: {**r, "front_m": {str(t): x for t, x in r["front_m"].items()}}
        for k, r in rows.items()}})

    lines = [
        "# Sensitivity of case (a) to the choices the paper leaves open",
        "",
        f"Case (a), the Tsubaki law, at d0 = {settings['d0']:g} m for {settings['end_time']:g} s"
        f", one choice changed per row from the defaults (σ = 2650 kg/m³, d_m = 5 mm, "
        f"μ = 0.75, A = coulomb). Velocities and depth at x = 1.2 m, t = {profile_time:g} s: "
        f"near-bed = the lowest fluid layer, surface = the highest well-filled layer "
        f"(rules of the reproduction report). Machine: {settings['cores']} cores, "
        f"{settings['numba_threads']} numba threads.",
        "",
        f"Command: `{settings['command']}`",
        "",
        "| run | front 0.5 s (m) | front 1.0 s (m) | front 1.5 s (m) | near-bed u (m/s) "
        "| surface u (m/s) | depth (mm) | wall time (s) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows.values():
        depth = None if r["flow_depth_m"] is None else 1e3 * r["flow_depth_m"]
        lines.append(
            f"| {r['label']} | " + " | ".join(_cell(r["front_m"][t]) for t in FRONT_TIMES)
            + f" | {_cell(r['near_bed_velocity_m_s'])} | {_cell(r['surface_velocity_m_s'])} | "
            f"{_cell(depth, 0)} | {_cell(r['wall_time_s'], 0)} |")
    lines += ["", "Paper: front ≈ 0.7 m at 0.5 s, past 1.3 m at 1.0 s; near-bed ≈ 0, surface "
              "≈ 2.5 m/s at x = 1.2 m, t = 2.0 s.", ""]
    write_atomic(out / "sensitivity.md", "\n".join(lines))
    return result
