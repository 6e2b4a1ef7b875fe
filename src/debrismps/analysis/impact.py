"""The impact coefficient of a structure: its force against the dynamic load of the flow that
approaches it, alpha = F_x / (rho v^2 h w), with that flow's Froude number.

The approaching flow is read at the structure's gauge (a flume station upstream of it,
``analysis.gauges``: h = N d0^3 / (2 d0 W), v the mean u_x of the window) from the impact
(the first force row with F_x >= 10 % of its peak: by then the front has passed the gauge
and the body of the flow runs there) until the wave the structure reflects comes back to the
gauge (its speed falls below half of the mean it had since the impact) or the run ends. h_a
and v_a are the means there, Fr = v_a / sqrt(g_n h_a) with g_n the gravity normal to the
bed. A gauge not wet (h >= d0) at the impact gives no coefficient.

F_x is the force on the structure down the flow (``forces.csv``: each row the mean over the
steps sampled in its interval, the filter the peak is taken through). The peak is the
largest row; the quasi-steady force is the mean of the rows of the last quarter of the run,
once the structure holds back or passes a steady flow. alpha(t) divides each row by the
approaching flow's rho v_a^2 h_a w; w is the width of the flow the structure faces: the
channel's W for the built-in shapes that span it, the extent across y within the channel
of a box or a mesh.
"""

from __future__ import annotations

import math

import numpy as np

IMPACT_FRACTION = 0.1  # of the peak force: the impact's start
WET_DEPTH = 1.0  # in d0: the gauge is wet
SLOWED = 0.5  # of the mean speed seen since the impact: the reflected wave has come back


def flow_width(shape: str, bounds: np.ndarray, width: float) -> float:
    """The width of the flow a structure faces: the channel's ``width`` W for the shapes that
    span it, else the structure's extent across y (``bounds``, its box) within the channel."""
    if shape in ("check_dam", "baffles"):
        return width
    return float(min(bounds[1][1], width) - max(bounds[0][1], 0.0))


def approach_window(gauge_t, depth, velocity, force_t, force_x, d0: float):
    """(start, end) of the times at which the gauge sees the approaching flow, or None where
    the gauge is not wet at the impact."""
    finite = np.isfinite(force_x)
    if not np.any(finite) or np.nanmax(force_x) <= 0:
        return None
    peak = np.nanmax(force_x)
    hit = force_t[np.flatnonzero(finite & (force_x >= IMPACT_FRACTION * peak))[0]]
    first = int(np.searchsorted(gauge_t, hit - 1e-12))
    if first == len(gauge_t) or depth[first] < WET_DEPTH * d0:
        return None
    speed = np.nan_to_num(velocity[first:])  # a dry row has no speed: 0
    running = np.cumsum(speed) / np.arange(1, len(speed) + 1)
    slowed = np.flatnonzero(speed[1:] < SLOWED * running[:-1])
    end = first + (slowed[0] if len(slowed) else len(speed) - 1)
    return float(hit), float(gauge_t[end])


def impact_coefficient(forces: dict, gauges: dict, name: str, station: float, rho: float,
                       g_normal: float, width: float, d0: float) -> tuple[dict, dict]:
    """(the rows of impact.csv, the summary) of structure ``name`` from the rows of
    forces.csv and gauges.csv (``io.timeseries.read_timeseries``)."""
    force_t = np.asarray(forces["t"])
    force_x = np.asarray(forces[f"{name}_Fx"])
    at = np.isclose(np.asarray(gauges["x"]), station)
    gauge_t = np.asarray(gauges["t"])[at]
    depth = np.asarray(gauges["depth"])[at]
    velocity = np.asarray(gauges["mean_velocity"])[at]
    window = approach_window(gauge_t, depth, velocity, force_t, force_x, d0)
    summary = {"gauge_x_m": station, "width_m": width,
               "filter": "force rows: the mean over the steps sampled in each interval"}
    if window is None:
        summary["message"] = ("no approaching flow: the gauge was not wet when the force "
                              "on the structure rose")
        return {}, summary
    seen = (gauge_t >= window[0]) & (gauge_t <= window[1]) & (depth > 0)
    h_a, v_a = float(depth[seen].mean()), float(np.nanmean(velocity[seen]))
    load = rho * v_a * v_a * h_a * width
    finite = np.isfinite(force_x)
    peak = int(np.flatnonzero(finite)[np.argmax(force_x[finite])])
    last = finite & (force_t >= force_t[0] + 0.75 * (force_t[-1] - force_t[0]))
    steady = float(force_x[last].mean())
    summary.update({
        "approach_window_s": list(window), "approach_depth_m": h_a,
        "approach_velocity_m_s": v_a, "froude": v_a / math.sqrt(g_normal * h_a),
        "dynamic_load_N": load,
        "peak_force_N": float(force_x[peak]), "peak_time_s": float(force_t[peak]),
        "peak_alpha": float(force_x[peak]) / load,
        "quasi_steady_force_N": steady, "quasi_steady_alpha": steady / load,
        "quasi_steady_window_s": [float(force_t[last][0]), float(force_t[last][-1])]})
    rows = {"t": force_t, "Fx": force_x, "alpha": force_x / load}
    return rows, summary
