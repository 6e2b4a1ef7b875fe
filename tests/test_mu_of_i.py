"""The mu(I) law: its effective viscosity against the definitions written out, its pass against
the numpy oracle's strain rate, the Bagnold profile against mu(I) = tan(theta), and bad
parameters."""

import math

import numpy as np
import oracle
import pytest

from debrismps.case import CaseError, parse_case
from debrismps.cpu.drivers import run_pass
from debrismps.kinds import Kind
from debrismps.operators.laplacian import NOT_THE_LAWS
from debrismps.rheology.mu_of_i import MuOfI, mu_of_i_viscosity

# Jop et al.'s glass beads, d = 2 mm, m = 1 s, at phi rho_s = 1470 kg/m^3.
LAW = dict(mu_s=0.38, mu_2=0.64, i_0=0.279, grain_diameter=0.002, grain_density=2450.0,
           regularisation=1.0, density=1470.0, pressure_scale=500.0)


def written_out(g, p, mu_s=0.38, mu_2=0.64, i_0=0.279, d=0.002, rho_s=2450.0, m=1.0):
    """mu(I) p (1 - e^{-m g}) / g of docs/rheology.md with I = g d / sqrt(p / rho_s) computed
    as the definition has it; 0 where p <= 0, mu_s p m at rest."""
    if p <= 0.0:
        return 0.0
    if g == 0.0:
        return mu_s * p * m
    inertial = g * d / math.sqrt(p / rho_s)
    mu = mu_s + (mu_2 - mu_s) / (i_0 / inertial + 1.0)
    return -mu * p * math.expm1(-m * g) / g


@pytest.mark.parametrize("p", [-50.0, 0.0, 1e-3, 30.0, 500.0, 5e4])
def test_viscosity_is_the_law_written_out(p):
    # over eight decades of the rate, p from pulled apart to deep; 1e-12 relative
    for g in np.concatenate([[0.0], np.geomspace(1e-6, 1e4, 41)]):
        mu, used = mu_of_i_viscosity(g, p, 0.38, 0.64, 0.279, 0.002, 2450.0, 1.0, math.inf)
        expected = written_out(g, p)
        assert used == 0
        assert mu == pytest.approx(expected, rel=1e-12, abs=1e-300)


def test_stress_is_the_friction_of_the_inertial_number_once_sheared():
    # m g >> 1: mu_eff g = mu(I) p, between mu_s p and mu_2 p, rising with the rate
    p = 400.0
    stresses = []
    for g in np.geomspace(50.0, 1e5, 30):
        mu, _ = mu_of_i_viscosity(g, p, 0.38, 0.64, 0.279, 0.002, 2450.0, 1.0, math.inf)
        stresses.append(mu * g / p)
        inertial = g * 0.002 / math.sqrt(p / 2450.0)
        assert mu * g / p == pytest.approx(0.38 + 0.26 * inertial / (0.279 + inertial),
                                           rel=1e-12)
    assert 0.38 < stresses[0] < stresses[-1] < 0.64
    assert np.all(np.diff(stresses) > 0)


def test_cap_and_the_first_steps_limit():
    mu, used = mu_of_i_viscosity(0.0, 500.0, 0.38, 0.64, 0.279, 0.002, 2450.0, 1.0, 100.0)
    assert (mu, used) == (100.0, 1)  # mu_s p m = 190 Pa s, capped
    law = MuOfI(**LAW)
    rest = law.viscosity_at(0.0)
    assert rest == pytest.approx(0.38 * 500.0 * 1.0 / 1470.0, rel=1e-12)
    assert law.max_kinematic_viscosity() == rest  # the first step's viscous limit
    assert max(law.viscosity_at(g) for g in np.geomspace(1e-6, 1e4, 200)) <= rest


def overburden_oracle(position, kind, period, listed, d0, weight, i):
    """rho (-g_z) (h + d0/2), h the highest fluid neighbour of i's list with z_j > z_i within
    d0/2 across z (periodic offsets wrapped), written with numpy."""
    js = np.array(sorted(j for j in listed[i] if kind[j] == Kind.FLUID), dtype=np.int64)
    offset = position[js] - position[i] if len(js) else np.zeros((0, 3))
    for a in range(3):
        if period[a] > 0:
            offset[:, a] -= period[a] * np.round(offset[:, a] / period[a])
    on_top = (offset[:, 2] > 0) & (offset[:, 0] ** 2 + offset[:, 1] ** 2 < 0.25 * d0**2)
    return weight * ((offset[on_top, 2].max() if on_top.any() else 0.0) + 0.5 * d0)


@pytest.mark.parametrize("overburden", [0, 1])
def test_viscosity_pass_against_oracle(disordered, overburden):
    # A random velocity field next to both wall kinds and a random pressure with zeros (a free
    # surface) in it: gamma_dot of the oracle's velocity gradient, the pressure the particle's
    # or, where it is 0 and the law asks, the weight standing on it; the viscosity
    # mu_eff(gamma_dot, p) / rho; 1e-10 relative.
    from test_operators import kinds_and_normals, neighbourhood, velocity_next_to_walls
    position, domain, kernel, nl = disordered
    kind, normal = kinds_and_normals(position, nl)
    normal[kind == Kind.WALL_NOSLIP] = [0.0, 0.0, 1.0]
    velocity = velocity_next_to_walls(kind, 3, scale=0.05)
    pressure = np.maximum(np.random.default_rng(4).uniform(-200.0, 800.0, len(position)), 0.0)
    law = MuOfI(**LAW, overburden=bool(overburden))
    fluid = np.flatnonzero(kind == Kind.FLUID)
    viscosity = np.full(len(position), NOT_THE_LAWS)  # as the stepper allocates the field
    gravity = np.array([1.5, 0.0, -9.7])
    capped, largest = run_pass(law.viscosity_pass, {
        "neighbourhood": neighbourhood(position, domain, kernel, nl, kind, normal),
        "velocity": velocity, "pressure": pressure, "body_force": gravity, "density": 1470.0,
        "d0": kernel.d0, "viscosity": viscosity, **law.constants(kernel, domain, 0.0)}, fluid)
    listed = [set(nl.neighbours[nl.start[i]:nl.start[i + 1]].tolist())
              for i in range(len(position))]
    rate = oracle.strain_rate(position, velocity, kind, normal, domain.period, kernel.re,
                              kernel.n0, listed)
    felt = pressure.copy()
    if overburden:
        for i in fluid[pressure[fluid] == 0.0]:
            felt[i] = overburden_oracle(position, kind, domain.period, listed, kernel.d0,
                                        1470.0 * 9.7, i)
    expected = np.array([written_out(g, p, d=0.002) for g, p in
                         zip(rate[fluid], felt[fluid])]) / 1470.0
    assert np.abs(viscosity[fluid] - expected).max() <= 1e-10 * expected.max()
    assert np.all(viscosity[kind != Kind.FLUID] == NOT_THE_LAWS)
    assert capped == 0 and largest == pytest.approx(expected.max(), rel=1e-12)
    at_surface = fluid[pressure[fluid] == 0.0]
    assert len(at_surface) > 10  # the rule for p = 0 was exercised
    # without the overburden such a particle has no strength; with it, at least its own
    # half-particle's weight, and more where fluid stands on it
    weights = viscosity[at_surface] * 1470.0
    if overburden:
        half = np.array([written_out(g, 1470.0 * 9.7 * 0.5 * kernel.d0, d=0.002)
                         for g in rate[at_surface]])
        assert np.all(weights >= half * (1 - 1e-12)) and np.any(weights > 1.5 * half)
    else:
        assert np.all(weights == 0.0)


@pytest.mark.parametrize("slope_deg", [22.0, 25.0, 30.0])
def test_bagnold_profile_has_the_friction_of_the_slope_at_every_depth(slope_deg):
    # The profile's shear rate (centred differences) and p = rho g cos(theta) (h - z) give
    # I(z); mu(I) = tan(theta) to the differences' accuracy (1e-6) at every depth, u(0) = 0.
    law = MuOfI(**LAW)
    depth, g = 0.0425, 9.81
    z = np.linspace(0.0, depth, 4001)
    u = law.uniform_flow(z, depth, g, slope_deg)
    theta = math.radians(slope_deg)
    rate = np.gradient(u, z)[1:-400]  # away from the surface, where the rate -> 0
    p = law.density * g * math.cos(theta) * (depth - z[1:-400])
    inertial = rate * 0.002 / np.sqrt(p / 2450.0)
    mu = 0.38 + 0.26 * inertial / (0.279 + inertial)
    assert u[0] == 0.0
    assert np.abs(mu - math.tan(theta)).max() < 1e-6


def test_no_steady_flow_outside_the_friction_range():
    law = MuOfI(**LAW)
    for slope_deg in (15.0, 35.0):  # tan below mu_s (at rest), above mu_2 (accelerating)
        with pytest.raises(ValueError, match="no steady uniform flow"):
            law.uniform_flow(np.array([0.01]), 0.04, 9.81, slope_deg)


LAYER = {"geometry": {"type": "slope_layer", "length": 0.03, "width": 0.03, "depth": 0.01},
         "particles": {"d0": 0.005}, "time": {"end_time": 0.1}}


@pytest.mark.parametrize("values, key", [
    ({"mu_2": 0.3}, "mu_2 = 0.3 must exceed mu_s = 0.38"),
    ({"mu_s": -0.1}, "rheology.mu_s"),
    ({"I_0": 0.0}, "rheology.I_0"),
    ({"grain_diameter": 0.0}, "rheology.grain_diameter"),
    ({"solid_fraction": 1.0}, "rheology.solid_fraction"),
    ({"regularisation": -1.0}, "rheology.regularisation"),
])
def test_bad_parameters_are_refused_with_their_key(values, key):
    with pytest.raises(CaseError, match=key):
        parse_case({**LAYER, "rheology": {"law": "mu_of_i", **values}})


def test_the_flowing_density_is_the_grains_at_their_solid_fraction():
    case = parse_case({**LAYER, "rheology": {"law": "mu_of_i", "solid_fraction": 0.55,
                                             "grain_density": 2600.0}})
    assert case.bulk_density() == pytest.approx(1430.0)


def test_the_collapse_is_over_when_the_front_stands_still():
    # a front that runs at 0.5 m/s until 0.3 s and then creeps at 2 cm/s (d0 = 5 mm: under d0
    # per 0.1 s): the first record from which it advances less than d0 in 0.1 s,
    # 0.5 (0.3 - t) + 0.02 (t - 0.2) < 0.005, is the first after t = 0.29375; one that still
    # runs at the end of the record never stops
    from debrismps.validation.collapse import settled_at
    from debrismps.validation.granular_collapse import STILL, lube_runout
    t = np.arange(0.0, 0.8, 0.005)
    front = np.where(t < 0.3, 0.1 + 0.5 * t, 0.25 + 0.02 * (t - 0.3))
    energy = np.exp(-((t - 0.1) / 0.1) ** 2)
    k = settled_at(t, front, energy, 0.005, STILL)
    assert t[k - 1] < 0.29375 < t[k]
    assert settled_at(t, 0.1 + 0.5 * t, energy, 0.005, STILL) is None
    assert lube_runout(1.0) == pytest.approx(1.2) and lube_runout(4.0) == pytest.approx(
        1.9 * 4.0 ** (2.0 / 3.0))
