"""The dilatant family (Tsubaki, Takahashi, Egashira): the constants, the stress for a
prescribed shear, the shear-rate pass and the acceleration against the oracle."""

import math

import numpy as np
import oracle
import pytest

from debrismps.kinds import Kind
from debrismps.operators.laplacian import NOT_THE_LAWS
from debrismps.rheology.dilatant import (SHEAR_RATE, STRESS, dilatant_viscosity,
                                         law_coefficients, stress_components)
from debrismps.rheology.tsubaki import concentration_factor, stress_coefficient, tensor_coefficients
from debrismps.cpu.drivers import run_pass

MU = 0.75


def test_constants_of_method():
    # METHOD §4: f(C) = 1.93939 and K0 = 10.0721 sigma d_m^2 for the paper's values.
    assert concentration_factor(0.4, 0.55) == pytest.approx(1.93939, abs=1e-5)
    assert stress_coefficient(1.15, 7.5, 1.0, 1.0, 0.4, 0.55) == pytest.approx(10.0721, abs=1e-4)
    assert stress_coefficient(1.15, 7.5, 2650, 0.005, 0.4, 0.55) == pytest.approx(0.6673, abs=1e-4)


@pytest.mark.parametrize("preset, expected", [
    ("coulomb", (1.0, -1 / MU, -1 / MU)),
    ("collision-angle", (math.sin(math.atan(MU)), -math.cos(math.atan(MU)), -math.cos(math.atan(MU)))),
    ("shear-only", (1.0, 0.0, 0.0)),
])
def test_presets(preset, expected):
    assert tensor_coefficients(preset, MU) == pytest.approx(expected)
    assert tensor_coefficients("custom", MU, (0.3, -0.2, -0.1)) == (0.3, -0.2, -0.1)


def stress_tensor(rate, coefficients):
    """tau of every particle as a 3x3 array, from the law written out (the oracle's input)."""
    c_xx, c_xz, c_zz = coefficients[:3]
    tensor = np.zeros((len(rate), 3, 3))
    tensor[:, 0, 0] = c_xx * rate**2
    tensor[:, 2, 2] = c_zz * rate**2
    tensor[:, 0, 2] = tensor[:, 2, 0] = c_xz * np.abs(rate) * rate
    return tensor


@pytest.mark.parametrize("preset", ["coulomb", "collision-angle", "shear-only"])
@pytest.mark.parametrize("gamma", [-12.5, 3.0, 40.0])
@pytest.mark.parametrize("shear", [True, False])
def test_stress_for_prescribed_shear(preset, gamma, shear):
    # tau_xz = K0 A_xz |g| g keeps the sign of the shear; the normal stresses are K0 A g^2;
    # nu = K0 |A_xz| |g| / rho + nu_w where the shear acts through the Laplacian.
    k0 = stress_coefficient(1.15, 7.5, 2650, 0.005, 0.4, 0.55)
    a_xz, a_xx, a_zz = tensor_coefficients(preset, MU)
    coefficients = law_coefficients(k0, a_xz, a_xx, a_zz, 1660.0, 1e-6, shear)
    t_xx, t_xz, t_zz = stress_components(gamma, coefficients)
    assert t_xx == pytest.approx(k0 * a_xx * gamma**2)
    assert t_zz == pytest.approx(k0 * a_zz * gamma**2)
    assert t_xz == pytest.approx(k0 * a_xz * abs(gamma) * gamma if shear else 0.0)
    expected_nu = 1e-6 if shear else k0 * abs(a_xz) * abs(gamma) / 1660.0 + 1e-6
    assert dilatant_viscosity(gamma, 250.0, coefficients) == pytest.approx(expected_nu)
    assert stress_components(0.0, coefficients) == (0.0, 0.0, 0.0)  # unstressed particles


def viscosity_written_out(rate, pressure, k_nu, background, c_zz, c_y_over_rho, m):
    """The family's viscosity, the formula of ``dilatant``'s docstring in numpy."""
    g = np.abs(rate)
    load = np.maximum(pressure, 0.0) - c_zz * rate**2
    yielded = np.where(g > 0, (1.0 - np.exp(-m * g)) / np.where(g > 0, g, 1.0), m)
    return k_nu * g + background + c_y_over_rho * load * yielded


@pytest.mark.parametrize("cap", [np.inf, 5.0])
def test_shear_rate_pass_against_oracle(disordered, cap):
    # du_x/dz of a random velocity field next to walls, as the oracle's velocity gradient
    # gives it, limited to +-cap with every use counted, and the viscosity at that rate and the
    # particle's pressure (some of it negative: floored at 0) with a yield part; particles not
    # targeted keep 0, and the targeted walls' viscosity rows NOT_THE_LAWS (their fluid
    # neighbours take their own against them); the largest viscosity of a fluid particle is
    # reduced.
    from test_operators import kinds_and_normals, neighbourhood, velocity_next_to_walls
    position, domain, kernel, nl = disordered
    kind, normal = kinds_and_normals(position, nl)
    velocity = velocity_next_to_walls(kind, 12)
    pressure = np.random.default_rng(3).normal(300.0, 400.0, len(position))
    targets = np.flatnonzero(kind != Kind.WALL_SLIP)
    rate = np.zeros(len(position))
    viscosity = np.full(len(position), NOT_THE_LAWS)  # as the stepper allocates the field
    coefficients = law_coefficients(0.6673, 0.6, -0.8, -0.8, 1660.0, 1e-6, False, 0.3, 2.0)
    capped, largest = run_pass(SHEAR_RATE, {
        "neighbourhood": neighbourhood(position, domain, kernel, nl, kind, normal),
        "velocity": velocity, "pressure": pressure, "rate_scale": 3 / kernel.n0,
        "gamma_dot_max": cap, "coefficients": coefficients, "rate": rate,
        "viscosity": viscosity}, targets)
    exact = oracle.velocity_gradient(position, velocity, kind, normal, domain.period, kernel.re,
                                     kernel.n0)[:, 0, 2]
    expected = np.clip(exact, -cap, cap)
    assert np.abs(rate[targets] - expected[targets]).max() < 1e-10 * np.abs(exact).max()
    nu = viscosity_written_out(expected, pressure, 0.6673 * 0.6 / 1660.0, 1e-6,
                               0.6673 * -0.8, 0.3 / 1660.0, 2.0)
    fluid = kind == Kind.FLUID
    assert np.abs(viscosity[fluid] - nu[fluid]).max() < 1e-10 * nu[fluid].max()
    assert np.all(rate[kind == Kind.WALL_SLIP] == 0.0)
    assert np.all(viscosity[~fluid] == NOT_THE_LAWS)
    assert capped == np.count_nonzero(np.abs(exact[targets]) > cap)
    assert largest == pytest.approx(nu[kind == Kind.FLUID].max(), rel=1e-10)
    assert np.any(pressure[targets] < 0)  # the floor was exercised
    if cap < np.inf:
        assert capped > 0  # the cap was exercised


@pytest.mark.parametrize("shear", [True, False], ids=["tensor", "viscosity"])
@pytest.mark.parametrize("sign", [-1.0, 1.0], ids=["difference", "sum"])
def test_acceleration_against_oracle(disordered, sign, shear):
    from test_operators import kinds_and_normals, neighbourhood
    position, domain, kernel, nl = disordered
    kind, normal = kinds_and_normals(position, nl)
    normal[kind == Kind.WALL_SLIP] = [0.0, 0.6, 0.8]
    rng = np.random.default_rng(11)
    n = len(position)
    rate = rng.normal(scale=20.0, size=n)
    rate[kind == Kind.WALL_SLIP] = 0.0
    coefficients = law_coefficients(0.6673, 0.6, -0.8, -0.8, 1660.0, 1e-6, shear)
    velocity = rng.normal(size=(n, 3))
    velocity[kind != Kind.FLUID] = 0.0
    fluid = np.flatnonzero(kind == Kind.FLUID)
    out = np.zeros((n, 3))
    viscosity = rng.uniform(1e-4, 5e-2, n)  # any per-particle field: the pass reads it
    field = np.where(kind == Kind.FLUID, viscosity, NOT_THE_LAWS)  # as the rate pass leaves it
    run_pass(STRESS, {"neighbourhood": neighbourhood(position, domain, kernel, nl, kind, normal),
                      "velocity": velocity, "rate": rate, "viscosity": field,
                      "coefficients": coefficients, "form_sign": sign,
                      "divergence_scale": (1 / 1660.0) * 3 / kernel.n0,
                      "laplacian_scale": 2.0 * 3 / (kernel.lam * kernel.n0),
                      "acceleration": out}, fluid)
    form = "difference" if sign < 0 else "sum"
    expected = (oracle.tensor_divergence(position, stress_tensor(rate, coefficients), kind,
                                         normal, domain.period, kernel.re, kernel.n0, form)
                / 1660.0
                + oracle.variable_viscous_acceleration(position, velocity, kind, normal,
                                                       domain.period, kernel.re, kernel.n0,
                                                       kernel.lam, viscosity))
    assert np.abs(out[fluid] - expected[fluid]).max() < 1e-10 * np.abs(expected[fluid]).max()
    assert np.all(out[kind != Kind.FLUID] == 0)


def slope_case(law: dict, slope_deg: float):
    from debrismps.validation.common import example_case
    return example_case("uniform_tsubaki", {"rheology": law, "gravity": {"slope_deg": slope_deg}})


def test_takahashi_against_his_mean_velocity():
    # Takahashi (1978): the mean velocity of a uniform stony debris flow,
    # U = (2 / (5 d)) [g sin(theta) / (a_i sin(alpha))]^(1/2) [C + (1 - C) rho / sigma]^(1/2)
    #     [(C*/C)^(1/3) - 1] h^(3/2),
    # written out here; the family's profile (0.6 u_s) must give it to round-off.
    from debrismps.backends.assemble import build_rheology
    a_i, tan_alpha, sigma, c, c_star, d, h = 0.042, 0.75, 2650.0, 0.4, 0.55, 0.01, 0.05
    case = slope_case({"law": "takahashi", "a_i": a_i, "tan_alpha": tan_alpha, "d_m": d}, 15.0)
    law = build_rheology(case)
    g, theta, alpha = 9.81, math.radians(15.0), math.atan(tan_alpha)
    takahashi = (2 / (5 * d) * math.sqrt(g * math.sin(theta) / (a_i * math.sin(alpha)))
                 * math.sqrt(c + (1 - c) * 1000.0 / sigma) * ((c_star / c) ** (1 / 3) - 1)
                 * h**1.5)
    assert 0.6 * float(law.uniform_flow(h, h, case.gravity.magnitude, 15.0)) == \
        pytest.approx(takahashi, rel=1e-12)
    assert case.gravity.magnitude == g
    assert (law.parameters.a_xx, law.parameters.a_zz) == (-math.cos(alpha), -math.cos(alpha))


@pytest.mark.parametrize("slope_deg", [20.0, 25.0, 30.0])
def test_egashira_against_the_depth_averaged_resistance(slope_deg):
    # Egashira et al.'s law integrated over the depth (the bed resistance that depth-averaged
    # sabo models use): rho_m g h sin(theta) = tau_y + rho f_b U^2 with
    #   tau_y = (C/C*)^(1/5) (sigma - rho) C g h cos(theta) tan(phi_s),
    #   f_b = (25/4) [k_f (1 - C)^(5/3) / C^(2/3) + k_d (sigma/rho) (1 - e^2) C^(1/3)] (h/d)^-2;
    # the family's uniform flow (U = 0.6 u_s) must satisfy it to round-off.
    from debrismps.backends.assemble import build_rheology
    k_d, k_f, e, tan_phi, sigma, rho, c, c_star, d, h = \
        0.0828, 0.16, 0.85, 0.75, 2650.0, 1000.0, 0.4, 0.55, 0.03, 0.05
    case = slope_case({"law": "egashira", "d_m": d}, slope_deg)
    law = build_rheology(case)
    g, theta = case.gravity.magnitude, math.radians(slope_deg)
    rho_m = sigma * c + rho * (1 - c)
    mean = 0.6 * float(law.uniform_flow(h, h, g, slope_deg))
    tau_y = (c / c_star) ** 0.2 * (sigma - rho) * c * g * h * math.cos(theta) * tan_phi
    f_b = 25 / 4 * (k_f * (1 - c) ** (5 / 3) / c ** (2 / 3)
                    + k_d * sigma / rho * (1 - e**2) * c ** (1 / 3)) * (h / d) ** -2
    assert mean > 0.0
    assert rho_m * g * h * math.sin(theta) == pytest.approx(tau_y + rho * f_b * mean**2, rel=1e-12)
    # the dispersive pressure k_g sigma e^2 C^(1/3) d^2 g^2 as the normal stresses
    k_g = 0.0828
    assert -law.parameters.k0 * law.parameters.a_zz == pytest.approx(
        k_g * sigma * e**2 * c ** (1 / 3) * d**2, rel=1e-12)


def test_egashira_does_not_flow_below_its_friction():
    # tan(theta) <= c_y: the yield part carries the whole weight of a uniform layer
    from debrismps.backends.assemble import build_rheology
    law = build_rheology(slope_case({"law": "egashira"}, 15.0))
    assert math.tan(math.radians(15.0)) < law.parameters.yield_coefficient
    assert float(law.uniform_flow(0.05, 0.05, 9.81, 15.0)) == 0.0


@pytest.mark.parametrize("law, key, value", [
    ("takahashi", "a_i", -0.042), ("takahashi", "tan_alpha", 0.0), ("takahashi", "C", 0.6),
    ("egashira", "restitution", 1.0), ("egashira", "k_f", -0.16),
    ("egashira", "regularisation", 0.0), ("egashira", "tan_phi", -1.0)])
def test_bad_dilatant_parameters_exit_2_naming_the_key(law, key, value, tmp_path, capsys):
    from debrismps.cli import main
    case = tmp_path / "case.toml"
    text = (resources_text("uniform_tsubaki.toml").split("[rheology]")[0]
            + f'[rheology]\nlaw = "{law}"\n{key} = {value}\n\n[gravity]\nslope_deg = 25.0\n'
            + '[time]\nend_time = 0.01\n')
    case.write_text(text)
    assert main(["run", str(case), "--out", str(tmp_path / "run")]) == 2
    assert key in capsys.readouterr().err


def resources_text(name: str) -> str:
    from importlib import resources
    return resources.files("debrismps").joinpath("examples", name).read_text()
