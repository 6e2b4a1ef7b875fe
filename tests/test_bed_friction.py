"""The bed's friction (``[bed]``, boundaries.bed_friction): the rule against a numpy oracle,
the exact layer reference against the rigid plug's closed forms, and bad input."""

import math

import numpy as np
import pytest

from debrismps.boundaries.bed_friction import BAND, BED_FRICTION, FACING, THIN
from debrismps.kinds import Kind
from debrismps.cpu.drivers import run_pass
from debrismps.validation.bed_friction import layer_reference

UP = (-math.sin(math.radians(10.0)), 0.0, math.cos(math.radians(10.0)))


def friction_written_out(position, velocity, pressure, acceleration, kind, normal, period,
                         start, neighbours, body_force, dt, mu, inverse_xi, g, rho, d0,
                         overburden):
    """The module docstring's friction in numpy: the accelerations after it, the particles on
    the bed, the total force and how many took the weight standing on them as sigma_n."""
    out = acceleration.copy()
    on_bed, total, by_weight = 0, 0.0, 0
    up = np.array(UP)

    def offset(i, j):
        d = position[j] - position[i]
        return d - period * np.round(d / np.where(period > 0, period, 1.0))

    for i in np.flatnonzero(kind == Kind.FLUID):
        best, n = np.inf, None
        for j in neighbours[start[i]:start[i + 1]]:
            if kind[j] != Kind.WALL_SLIP or normal[j] @ up <= FACING:
                continue
            d = position[i] - position[j]
            d -= period * np.round(d / np.where(period > 0, period, 1.0))
            if d @ normal[j] < best:
                best, n = d @ normal[j], normal[j]
        if not best < BAND * d0:
            continue
        on_bed += 1
        sigma = max(pressure[i], 0.0) + rho * g * (n @ up) * max(best - d0 / 2, 0.0)
        above = [offset(i, j)[2] for j in neighbours[start[i]:start[i + 1]]
                 if kind[j] == Kind.FLUID and offset(i, j)[2] > 0
                 and offset(i, j)[0] ** 2 + offset(i, j)[1] ** 2 < d0 ** 2 / 4]
        weight = rho * g * (n @ up) * (max(best - d0 / 2, 0.0)
                                       + n[2] * (max(above, default=0.0) + d0 / 2))
        if overburden and max(above, default=0.0) < THIN * d0:
            sigma, by_weight = weight, by_weight + 1
        u = velocity[i]
        sliding = u - (u @ n) * n
        capacity = (mu * sigma + rho * g * (sliding @ sliding) * inverse_xi) / (rho * d0)
        w = u + dt * (acceleration[i] + body_force)
        wt = w - (w @ n) * n
        speed = np.linalg.norm(wt)
        friction = min(capacity, speed / dt)
        out[i] -= friction * wt / speed
        total += friction * rho * d0**3
    return out, on_bed, total, by_weight


@pytest.mark.parametrize("overburden", [1, 0], ids=["overburden", "pressure"])
@pytest.mark.parametrize("dt, xi", [(1e-4, 50.0), (2e-2, math.inf)], ids=["sliding", "holding"])
def test_the_rule_against_the_oracle(disordered, dt, xi, overburden):
    # A disordered block: free-slip walls below z = 0.02, most of them facing up (tilted, so
    # that the normals are off the axes), some facing across (a side wall: not the bed); a
    # random velocity, pressure (some negative) and acceleration. With the long step the
    # friction holds some particles (it takes all of their bed-parallel trial velocity).
    from test_operators import neighbourhood
    position, domain, kernel, nl = disordered
    n = len(position)
    rng = np.random.default_rng(7)
    kind = np.full(n, Kind.FLUID, dtype=np.int8)
    kind[position[:, 2] < 0.02] = Kind.WALL_SLIP
    walls = kind == Kind.WALL_SLIP
    normal = np.zeros((n, 3))
    tilt = rng.normal(scale=0.2, size=(n, 3))
    normal[walls] = np.array(UP) + tilt[walls]
    across = walls & (rng.uniform(size=n) < 0.2)
    normal[across] = [0.0, 1.0, 0.0]
    normal[walls] /= np.linalg.norm(normal[walls], axis=1)[:, None]
    nl.build(position, kind=kind)
    velocity = rng.normal(scale=0.5, size=(n, 3))
    velocity[walls] = 0.0
    pressure = rng.normal(200.0, 300.0, n)
    acceleration = rng.normal(scale=2.0, size=(n, 3))
    body_force = np.array([1.7, 0.0, -9.66])
    parameters = (0.4, 1.0 / xi, 9.81, 1800.0, kernel.d0, float(overburden))
    expected, on_bed, total, by_weight = friction_written_out(
        position, velocity, pressure, acceleration, kind, normal, domain.period, nl.start,
        nl.neighbours, body_force, dt, *parameters)
    out = acceleration.copy()
    counted, force = run_pass(BED_FRICTION, {
        "neighbourhood": neighbourhood(position, domain, kernel, nl, kind, normal),
        "velocity": velocity, "pressure": pressure, "body_force": body_force, "dt": dt,
        "bed_parameters": parameters, "up": UP, "acceleration": out},
        np.flatnonzero(kind == Kind.FLUID))
    assert 0 < on_bed < np.count_nonzero(kind == Kind.FLUID)  # the band was exercised
    assert (by_weight > 0) == bool(overburden)  # and the weight, where it is asked for
    assert counted == on_bed
    assert force == pytest.approx(total, rel=1e-10)
    assert np.abs(out - expected).max() < 1e-10 * np.abs(expected).max()
    changed = np.any(out != acceleration, axis=1)
    assert 0 < changed.sum() <= on_bed  # (no friction where sigma_n = 0 and xi = inf)
    if dt > 1e-3:  # some are held: their bed-parallel trial velocity is taken whole
        trial = velocity + dt * (out + body_force)
        held = 0
        for i in np.flatnonzero(changed):
            j = nl.neighbours[nl.start[i]:nl.start[i + 1]]
            held += any(np.linalg.norm(np.cross(trial[i], normal[k])) < 1e-9 for k in j)
        assert held > 0


@pytest.mark.parametrize("cells", [100, 200])
def test_the_reference_is_the_rigid_plug_when_the_layer_is_stiff(cells):
    # nu large: the layer slides as a plug. Voellmy: u_inf tanh(t / tau), u_inf =
    # sqrt(xi h (sin - mu cos)), tau = u_inf / (g (sin - mu cos)); Coulomb, launched at u0 with
    # tan(theta) < mu: u0 - g (mu cos - sin) t, at rest after t = u0 / (g (mu cos - sin)), at
    # the distance s = u0^2 / (2 g (mu cos - sin)). To 1e-4 of the speed scale.
    g, h = 9.81, 0.05
    theta = math.radians(30.0)
    drive = math.sin(theta) - 0.2 * math.cos(theta)
    u_inf = math.sqrt(200.0 * h * drive)
    tau = u_inf / (g * drive)
    times = [0.1, 0.3, 0.6, 1.0, 1.5]
    _, u = layer_reference(h, 50.0, g, 30.0, 0.2, 200.0, 0.0, times, cells=cells)
    plug = [u_inf * math.tanh(t / tau) for t in times]
    assert np.abs(u.mean(axis=1) - plug).max() < 1e-4 * u_inf
    theta = math.radians(10.0)
    decel = g * (0.5 * math.cos(theta) - math.sin(theta))
    stop = 1.0 / decel
    times = np.linspace(0.02, 0.6, 30)
    _, u = layer_reference(h, 50.0, g, 10.0, 0.5, math.inf, 1.0, times, cells=cells)
    mean = u.mean(axis=1)
    assert np.abs(mean - np.maximum(1.0 - decel * times, 0.0)).max() < 2e-3  # dt = 2e-4 at the stop
    assert np.all(np.abs(mean[times > stop + 0.01]) < 1e-4)  # at rest, and it stays
    travelled = np.trapezoid(np.concatenate([[1.0], mean]), np.concatenate([[0.0], times]))
    assert travelled == pytest.approx(1.0 / (2 * decel), rel=2e-2)  # the trapezoids' error


def test_the_reference_converges():
    # the validation's Voellmy layer (nu = 0.02): 200 cells against 400, layer means
    g, h = 9.81, 0.05
    times = [0.25, 0.5, 1.0]
    z, fine = layer_reference(h, 0.02, g, 30.0, 0.2, 200.0, 0.0, times, cells=400, dt=1e-4)
    _, coarse = layer_reference(h, 0.02, g, 30.0, 0.2, 200.0, 0.0, times)
    fine = fine.reshape(len(times), 200, 2).mean(axis=2)
    assert np.abs(fine - coarse).max() < 1e-3 * 1.81


BED_CASE = """
[geometry]
type = "slope_layer"
length = 0.03
width = 0.03
depth = 0.02
bed = "{bed}"

[particles]
d0 = 0.005

[bed]
{bed_section}

[gravity]
slope_deg = 20.0

[time]
end_time = 0.001
"""


@pytest.mark.parametrize("bed, section, key", [
    ("noslip", 'law = "voellmy"\nmu = 0.2\nxi = 200.0', "bed.law"),
    ("slip", 'law = "voellmy"\nmu = 0.2', "xi"),
    ("slip", 'law = "voellmy"\nmu = 0.2\nxi = 0.0', "xi"),
    ("slip", 'law = "voellmy"\nmu = -0.1\nxi = 200.0', "mu"),
    ("slip", 'law = "coulomb"\nmu = 0.5\nxi = 200.0', "xi"),
    ("slip", 'law = "ramms"\nmu = 0.5', "law"),
])
def test_bad_bed_input_exits_2_naming_the_key(bed, section, key, tmp_path, capsys):
    from debrismps.cli import main
    case = tmp_path / "case.toml"
    case.write_text(BED_CASE.format(bed=bed, bed_section=section))
    assert main(["run", str(case), "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    assert key in err and "Traceback" not in err


def test_a_run_reports_its_bed(tmp_path):
    import json

    from debrismps.cli import main
    case = tmp_path / "case.toml"
    case.write_text(BED_CASE.format(bed="slip", bed_section='law = "coulomb"\nmu = 0.5'))
    assert main(["run", str(case), "--out", str(tmp_path / "run"), "--quiet",
                 "--no-figures"]) == 0
    bed = json.loads((tmp_path / "run" / "summary.json").read_text())["bed"]
    assert bed["law"] == "coulomb" and bed["mu"] == 0.5 and bed["xi"] is None
    assert bed["particles_on_bed_last_step"] == 36  # the first layer of 6 x 6


def test_the_plan_shows_the_bed_after_the_law(capsys):
    from debrismps.cli import main
    assert main(["plan", "voellmy_layer"]) == 0
    passes = [line.split()[1] for line in capsys.readouterr().out.splitlines()
              if line and not line.startswith(" ")]
    assert passes[:3] == ["viscous", "bed_friction", "predict"]


@pytest.mark.parametrize("normal_stress, within", [("overburden", True), ("pressure", False)])
def test_a_layer_two_particles_thin_has_its_coulomb_friction(normal_stress, within):
    # Launched at 1 m/s on 10 degrees, mu = 0.5 > tan 10 deg, a layer two particles deep (nu =
    # 0.02 m^2/s: a plug) decelerates at g (mu cos - sin) = 3.13 m/s^2 and stops at 0.32 s.
    # Its particles' pressure is nearly 0 (n < n0 at the free surface): with the weight
    # standing on the bed as sigma_n the mean velocity follows the plug within 5 % of u0 at
    # every 0.01 s to 0.25 s (measured 3.3 %), with the pressure it does not (12.2 %)
    from debrismps.solver.schedules import TimeInterval
    from debrismps.validation.common import example_case, simulation_for
    case = example_case("voellmy_layer", {
        "case": {"name": "thin_coulomb_layer"},
        "geometry": {"depth": 0.01, "initial_velocity": 1.0},
        "bed": {"law": "coulomb", "mu": 0.5, "normal_stress": normal_stress, "xi": None},
        "gravity": {"slope_deg": 10.0}, "time": {"end_time": 0.25}})
    sim = simulation_for(case, False)
    samples = []
    sim.add_callback("mean_velocity", lambda s: samples.append(
        (s.time, s.state.velocity[s.state.kind == Kind.FLUID, 0].mean())), TimeInterval(0.01))
    assert sim.run().status == "completed"
    t, u = np.array(samples).T
    theta = math.radians(10.0)
    plug = np.maximum(1.0 - 9.81 * (0.5 * math.cos(theta) - math.sin(theta)) * t, 0.0)
    assert len(t) == 26 and (np.abs(u - plug).max() <= 0.05) == within
