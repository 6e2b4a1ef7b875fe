"""The viscoplastic laws (Herschel-Bulkley, Bingham, quadratic): the viscosity against the
formula written out, the passes against the numpy oracle, the exact uniform-flow profiles
against quadrature, and bad parameters."""

import math

import numpy as np
import oracle
import pytest
from scipy.integrate import quad

from debrismps.case import CaseError, parse_case
from debrismps.kinds import Kind
from debrismps.operators.laplacian import NOT_THE_LAWS
from debrismps.rheology.generalized_newtonian import VARIABLE_VISCOUS
from debrismps.rheology.herschel_bulkley import HerschelBulkley, uniform_flow_velocity
from debrismps.rheology.viscoplastic import viscoplastic_viscosity
from debrismps.cpu.drivers import run_pass

LAW = dict(yield_stress=25.0, consistency=2.0, flow_index=1.0, quadratic=0.0,
           regularisation=2.0, density=1000.0)


def written_out(g, tau_y, k, n, zeta, m, cap=math.inf):
    """mu of docs/rheology.md, term by term (1 - e^-x as -expm1(-x), exact to round-off at
    small x, where 1 - exp(-x) would lose its digits)."""
    yielded = -tau_y * math.expm1(-m * g) / g if g > 0 else tau_y * m
    return min(yielded + k * max(g, 1.0 / m) ** (n - 1.0) + zeta * g, cap)


@pytest.mark.parametrize("n, zeta", [(0.5, 0.0), (1.0, 0.0), (2.0, 0.0), (1.0, 0.03)],
                         ids=["thinning", "bingham", "thickening", "quadratic"])
@pytest.mark.parametrize("g", [0.0, 1e-9, 0.3, 0.5, 4.0, 250.0])
def test_viscosity_is_the_formula(n, zeta, g):
    # 1e-9 relative: the same terms, in another order; at rest the limit tau_y m + K m^(1-n)
    mu, used = viscoplastic_viscosity(g, 25.0, 2.0, n, zeta, 2.0, math.inf)
    assert mu == pytest.approx(written_out(g, 25.0, 2.0, n, zeta, 2.0), rel=1e-9)
    assert used == 0
    mu, used = viscoplastic_viscosity(g, 25.0, 2.0, n, zeta, 2.0, 7.0)
    assert mu == pytest.approx(min(7.0, written_out(g, 25.0, 2.0, n, zeta, 2.0)), rel=1e-9)
    assert used == (written_out(g, 25.0, 2.0, n, zeta, 2.0) > 7.0)
    if g == 0.0:
        assert mu == 7.0 and viscoplastic_viscosity(g, 25.0, 2.0, n, zeta, 2.0, math.inf)[0] \
            == pytest.approx(25.0 * 2.0 + 2.0 * 2.0 ** (1.0 - n), rel=1e-12)


def test_viscosity_at_rest_is_the_largest_of_a_yield_stress_fluid():
    law = HerschelBulkley(**LAW)
    rest = law.viscosity_at(0.0)
    assert rest == pytest.approx((25.0 * 2.0 + 2.0) / 1000.0)
    assert law.max_kinematic_viscosity() == rest  # the first step's viscous limit
    rates = np.geomspace(1e-6, 1e4, 200)
    assert max(law.viscosity_at(g) for g in rates) <= rest


def test_viscosity_pass_against_oracle(disordered):
    # A random velocity field next to both wall kinds: gamma_dot = sqrt(2 D:D) of the oracle's
    # velocity gradient (the no-slip walls, normal +z, with the extrapolated velocity), the
    # viscosity mu(gamma_dot)/rho, the largest reduced; 1e-10 relative (sums of the same
    # terms in another order).
    from test_operators import kinds_and_normals, neighbourhood, velocity_next_to_walls
    position, domain, kernel, nl = disordered
    kind, normal = kinds_and_normals(position, nl)
    normal[kind == Kind.WALL_NOSLIP] = [0.0, 0.0, 1.0]
    velocity = velocity_next_to_walls(kind, 3, scale=0.05)
    law = HerschelBulkley(**{**LAW, "flow_index": 0.5})
    fluid = np.flatnonzero(kind == Kind.FLUID)
    viscosity = np.full(len(position), NOT_THE_LAWS)  # as the stepper allocates the field
    capped, largest = run_pass(law.viscosity_pass, {
        "neighbourhood": neighbourhood(position, domain, kernel, nl, kind, normal),
        "velocity": velocity, "viscosity": viscosity,
        **law.constants(kernel, domain, 0.0)}, fluid)
    listed = [set(nl.neighbours[nl.start[i]:nl.start[i + 1]].tolist())
              for i in range(len(position))]
    rate = oracle.strain_rate(position, velocity, kind, normal, domain.period, kernel.re,
                              kernel.n0, listed)
    expected = np.array([law.viscosity_at(g) for g in rate[fluid]])
    assert np.abs(viscosity[fluid] / expected - 1.0).max() < 1e-10
    assert np.all(viscosity[kind != Kind.FLUID] == NOT_THE_LAWS)
    assert capped == 0 and largest == pytest.approx(expected.max(), rel=1e-12)
    assert np.ptp(rate[fluid]) > 0.5 * rate[fluid].mean()  # the rates differ: a real test


@pytest.mark.parametrize("mean", ["harmonic", "arithmetic"])
def test_variable_viscous_pass_against_oracle(disordered, mean):
    # Viscosities over two decades (a yield surface): the pair mean the law chooses (harmonic
    # for the viscoplastic laws, arithmetic for mu(I)), walls with the fluid particle's own
    # (their rows hold NOT_THE_LAWS, as the stepper fills them; the oracle asks the kind);
    # 1e-10 relative.
    from test_operators import kinds_and_normals, neighbourhood, velocity_next_to_walls
    position, domain, kernel, nl = disordered
    kind, normal = kinds_and_normals(position, nl)
    velocity = velocity_next_to_walls(kind, 5)
    viscosity = 10.0 ** np.random.default_rng(6).uniform(-3, -1, size=len(position))
    fluid = np.flatnonzero(kind == Kind.FLUID)
    field = np.full(len(position), NOT_THE_LAWS)
    field[fluid] = viscosity[fluid]
    out = np.zeros_like(velocity)
    scale = 2.0 * 3 / (kernel.lam * kernel.n0)
    run_pass(VARIABLE_VISCOUS, {
        "neighbourhood": neighbourhood(position, domain, kernel, nl, kind, normal),
        "velocity": velocity, "viscosity": field, "laplacian_scale": scale,
        "arithmetic_pair_mean": int(mean == "arithmetic"),
        "acceleration": out}, fluid)
    expected = oracle.variable_viscous_acceleration(position, velocity, kind, normal,
                                                    domain.period, kernel.re, kernel.n0,
                                                    kernel.lam, viscosity, mean=mean)
    assert np.abs(out[fluid] - expected[fluid]).max() < 1e-10 * np.abs(expected[fluid]).max()
    assert np.all(out[kind != Kind.FLUID] == 0.0)


@pytest.mark.parametrize("n", [0.5, 1.0, 2.0])
def test_uniform_profile_is_the_integral_of_the_ideal_law(n):
    # du/dz = ((rho g sin(theta) (h - z) - tau_y) / K)^(1/n) where positive, integrated by
    # quadrature; the closed form to 1e-9 relative; Bingham's written out as well.
    depth, along, rho, tau_y, k = 0.0325, 2.539, 1000.0, 25.0, 2.0
    z = np.linspace(0.0, depth, 14)
    u = uniform_flow_velocity(z, depth, along, rho, tau_y, k, n)

    def rate(s):
        excess = rho * along * (depth - s) - tau_y
        return (excess / k) ** (1.0 / n) if excess > 0 else 0.0

    z_p = depth - tau_y / (rho * along)  # where the integrand's kink is, for quad
    expected = np.array([quad(rate, 0.0, zi, points=[z_p] if zi > z_p else None,
                              limit=200)[0] for zi in z])
    assert np.allclose(u, expected, rtol=1e-9, atol=1e-12 * expected.max())
    if n == 1.0:
        zc = np.minimum(z, z_p)
        assert np.allclose(u, rho * along / k * (z_p * zc - zc**2 / 2), rtol=1e-12)


def test_quadratic_profile_is_the_root_integrated():
    # Without zeta the quadratic law is Bingham's: the closed form, to quad's 1e-9; with it, the
    # rate the profile integrates solves tau_y + eta g + zeta g^2 = tau (finite differences of
    # u, 1e-4: second order on a 1e-5 m step), and zeta slows the flow.
    from debrismps.validation.viscoplastic import quadratic_profile
    depth, along, rho, tau_y, eta = 0.0325, 2.539, 1000.0, 25.0, 1.0
    z = np.linspace(0.0, depth, 14)
    bingham = uniform_flow_velocity(z, depth, along, rho, tau_y, eta, 1.0)
    assert np.allclose(quadratic_profile(z, depth, along, rho, tau_y, eta, 0.0), bingham,
                       rtol=1e-9, atol=1e-12)
    zeta, step = 0.03, 1e-5
    inner = z[1:8]
    rate = (quadratic_profile(inner + step, depth, along, rho, tau_y, eta, zeta)
            - quadratic_profile(inner - step, depth, along, rho, tau_y, eta, zeta)) / (2 * step)
    stress = rho * along * (depth - inner)
    assert np.allclose(tau_y + eta * rate + zeta * rate**2, stress, rtol=1e-4)
    assert np.all(quadratic_profile(z[1:], depth, along, rho, tau_y, eta, zeta) < bingham[1:])


CHANNEL = {"geometry": {"type": "slope_layer", "length": 0.03, "width": 0.03, "depth": 0.01},
           "particles": {"d0": 0.005}, "time": {"end_time": 0.1}}


@pytest.mark.parametrize("key, value", [("yield_stress", -1.0), ("flow_index", 0.0),
                                        ("consistency", 0.0), ("regularisation", -2.0),
                                        ("max_viscosity", 0.0)])
def test_bad_parameters_are_refused_with_their_key(key, value):
    with pytest.raises(CaseError, match=f"rheology.{key}"):
        parse_case({**CHANNEL, "rheology": {"law": "herschel_bulkley", key: value}})


@pytest.mark.parametrize("key, value", [("yield_stress", -1.0), ("viscosity", 0.0),
                                        ("turbulent_dispersive", -0.1)])
def test_bad_quadratic_parameters_are_refused_with_their_key(key, value):
    with pytest.raises(CaseError, match=f"rheology.{key}"):
        parse_case({**CHANNEL, "rheology": {"law": "quadratic", key: value}})


def quadratic_law(**values):
    from debrismps.rheology.quadratic import Quadratic
    return Quadratic.from_case(parse_case({**CHANNEL, "rheology": {"law": "quadratic",
                                                                    **values}}))


@pytest.mark.parametrize("matrix", ["aspen_pit_1", "glenwood_2", "kang_zhang_1980"])
def test_quadratic_law_from_a_matrix_concentration(matrix):
    # tau_y = alpha_1 e^(beta_1 C_v), eta = alpha_2 e^(beta_2 C_v) with the sample's
    # coefficients of O'Brien & Julien (1988), Table 2, in cgs units there (x 0.1 to SI).
    from debrismps.rheology.quadratic import MATRICES
    a1, b1, a2, b2 = MATRICES[matrix]
    law = quadratic_law(matrix=matrix, matrix_concentration=0.35)
    tau_y, eta, n, zeta = law.parameters[:4]
    assert tau_y == pytest.approx(a1 * math.exp(0.35 * b1), rel=1e-12)
    assert eta == pytest.approx(a2 * math.exp(0.35 * b2), rel=1e-12)
    assert (n, zeta) == (1.0, 0.01)
    own = quadratic_law(yield_fit=[a1, b1], viscosity=0.5, matrix_concentration=0.35)
    assert own.parameters[:2] == pytest.approx((tau_y, 0.5), rel=1e-12)


def test_the_samples_rise_by_orders_of_magnitude_over_the_measured_range():
    # O'Brien & Julien (1988): "both the yield stress and the viscosity increase by three
    # orders of magnitude" from C_v = 0.10 to 0.40 (the Colorado samples; Glenwood 2's
    # viscosity and Aspen pit 4's yield stress rise least, by 6 and 23 times): a sample
    # entered with a wrong exponent, or orders of magnitude off, would leave this range.
    from debrismps.rheology.quadratic import MATRICES, exponential
    for name, (a1, b1, a2, b2) in MATRICES.items():
        for fit in ((a1, b1), (a2, b2)):
            assert 5 < exponential(fit, 0.4) / exponential(fit, 0.1) < 3e4, name
        # and at C_v = 0.4 a mudflow's yield stress of 1-10^4 Pa and viscosity 0.01-100 Pa s
        assert 1.0 < exponential((a1, b1), 0.4) < 1e4, name
        assert 0.01 < exponential((a2, b2), 0.4) < 100.0, name


def test_zeta_from_its_turbulent_and_dispersive_terms():
    # zeta = rho_m l^2 + a_i sigma lambda^2 d_s^2, lambda = 1/((C*/C)^(1/3) - 1)
    law = quadratic_law(mixing_length=0.004, d_m=0.002, C=0.3, C_star=0.6,
                        dispersive_coefficient=0.01, sigma=2650.0)
    linear = 1.0 / (2.0 ** (1.0 / 3.0) - 1.0)
    rho = parse_case({**CHANNEL, "rheology": {"law": "quadratic"}}).bulk_density()
    expected = rho * 0.004**2 + 0.01 * 2650.0 * (linear * 0.002) ** 2
    assert law.parameters[3] == pytest.approx(expected, rel=1e-12)
    assert quadratic_law(mixing_length=0.004).parameters[3] == pytest.approx(rho * 0.004**2)
    # docs/rheology.md: Bagnold's a_i = 0.042, 1 mm sand at C = 0.4 (C* = 0.55): 0.0089 Pa s^2
    assert quadratic_law(d_m=0.001).parameters[3] == pytest.approx(0.0089, abs=5e-5)


@pytest.mark.parametrize("values, named", [
    ({"matrix": "glenwood_1"}, "matrix_concentration"),
    ({"matrix_concentration": 0.3}, "matrix_concentration"),
    ({"matrix": "glenwood_1", "matrix_concentration": 0.3, "yield_stress": 5.0}, "yield_stress"),
    ({"matrix": "glenwood_1", "matrix_concentration": 0.3, "viscosity_fit": [0.1, 3.0]},
     "viscosity_fit"),
    ({"yield_fit": [-0.1, 3.0], "matrix_concentration": 0.3}, "yield_fit"),
    ({"matrix": "glenwood_9", "matrix_concentration": 0.3}, "glenwood_1"),
    ({"matrix": "glenwood_1", "matrix_concentration": 1.2}, "matrix_concentration"),
    ({"mixing_length": 0.01, "turbulent_dispersive": 0.02}, "turbulent_dispersive"),
    ({"d_m": 0.002, "C": 0.6}, "C_star"),
])
def test_bad_quadratic_sources_are_refused_naming_the_key(values, named):
    with pytest.raises(CaseError, match=named):
        parse_case({**CHANNEL, "rheology": {"law": "quadratic", **values}})


def test_pashias_slump_and_the_axis_height():
    # Pashias et al.'s s/H = 1 - 2 tau' (1 - ln 2 tau'): 0.478 at tau' = 0.1 (their worked
    # value), 0.234 at 0.2, 0 as 2 tau' -> 1; outside 0 < tau' < 0.5 the model does not hold.
    # The slump's column at t = 0 stands H high on its axis.
    from debrismps.geometry import build
    from debrismps.validation.common import example_case
    from debrismps.validation.slump import axis_height, pashias_slump
    assert pashias_slump(0.1) == pytest.approx(0.4781, abs=1e-4)
    assert pashias_slump(0.2) == pytest.approx(1 - 0.4 * (1 - math.log(0.4)), rel=1e-12)
    assert pashias_slump(0.4999) == pytest.approx(0.0, abs=1e-6)
    for bad in (0.0, 0.5, -0.1):
        with pytest.raises(ValueError, match="0 < tau' < 0.5"):
            pashias_slump(bad)
    case = example_case("slump_bingham")
    state = build(case)[0]
    height = case.geometry.fluid_upper[2]
    assert axis_height(state.position, state.kind, (0.0, 0.0), case.particles.d0) == \
        pytest.approx(height, abs=1e-12)
    assert case.rheology.yield_stress == pytest.approx(0.1 * 1000.0 * 9.81 * height)
