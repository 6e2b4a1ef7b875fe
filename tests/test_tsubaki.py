"""The Tsubaki law: its constants, its stress for a prescribed shear, and its acceleration."""

import math

import numpy as np
import oracle
import pytest

from debrismps.kinds import Kind
from debrismps.rheology.tsubaki import (add_tsubaki_acceleration, concentration_factor,
                                        stress_coefficient, stress_from_shear,
                                        tensor_coefficients)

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


@pytest.mark.parametrize("preset", ["coulomb", "collision-angle", "shear-only"])
@pytest.mark.parametrize("gamma", [-12.5, 3.0, 40.0])
@pytest.mark.parametrize("shear", [True, False])
def test_stress_for_prescribed_shear(preset, gamma, shear):
    # tau_xz = K0 A_xz |g| g keeps the sign of the shear; the normal stresses are K0 A g^2.
    k0 = stress_coefficient(1.15, 7.5, 2650, 0.005, 0.4, 0.55)
    a_xz, a_xx, a_zz = tensor_coefficients(preset, MU)
    kind = np.array([Kind.FLUID, Kind.WALL_NOSLIP, Kind.WALL_SLIP], dtype=np.int8)
    rate = np.array([gamma, -gamma, gamma])
    stress = np.zeros((3, 3, 3))
    nu = np.zeros(3)
    targets = np.array([0, 1])
    capped, largest = stress_from_shear(rate, kind, k0, a_xz, a_xx, a_zz, np.inf, shear, 1660.0,
                                        1e-6, targets, stress, nu)
    assert capped == 0 and largest == pytest.approx(abs(gamma))
    for i, g in ((0, gamma), (1, -gamma)):
        assert stress[i, 0, 0] == pytest.approx(k0 * a_xx * g * g)
        assert stress[i, 2, 2] == pytest.approx(k0 * a_zz * g * g)
        expected_xz = k0 * a_xz * abs(g) * g if shear else 0.0
        assert stress[i, 0, 2] == pytest.approx(expected_xz) and stress[i, 2, 0] == stress[i, 0, 2]
        assert np.all(stress[i, 1, :] == 0) and np.all(stress[i, :, 1] == 0)
        assert nu[i] == pytest.approx(k0 * abs(a_xz) * abs(g) / 1660.0 + 1e-6)
    assert np.all(stress[2] == 0)  # slip walls carry no stress of their own


def test_shear_rate_cap_is_counted():
    stress = np.zeros((2, 3, 3))
    nu = np.zeros(2)
    kind = np.zeros(2, dtype=np.int8)
    capped, largest = stress_from_shear(np.array([50.0, -5.0]), kind, 1.0, 1.0, -1.0, -1.0,
                                        20.0, True, 1.0, 0.0, np.array([0, 1]), stress, nu)
    assert capped == 1 and largest == 20.0
    assert stress[0, 0, 2] == pytest.approx(400.0)
    assert stress[1, 0, 2] == pytest.approx(-25.0)


@pytest.mark.parametrize("sign", [-1.0, 1.0], ids=["difference", "sum"])
def test_acceleration_against_oracle(disordered, sign):
    from test_operators import kinds_and_normals
    position, domain, kernel, nl = disordered
    kind, normal = kinds_and_normals(position)
    normal[kind == Kind.WALL_SLIP] = [0.0, 0.6, 0.8]
    rng = np.random.default_rng(11)
    n = len(position)
    stress = rng.normal(size=(n, 3, 3))
    stress[:, 1, :] = 0.0
    stress[:, :, 1] = 0.0
    stress[:, 0, 2] = stress[:, 2, 0]
    stress[kind == Kind.WALL_SLIP] = 0.0
    velocity = rng.normal(size=(n, 3))
    velocity[kind != Kind.FLUID] = 0.0
    viscosity = rng.uniform(1e-4, 1e-2, n)
    fluid = np.flatnonzero(kind == Kind.FLUID)
    out = np.zeros((n, 3))
    add_tsubaki_acceleration(position, velocity, kind, normal, nl.start, nl.neighbours, kernel.re,
                             kernel.n0, kernel.lam, domain.period, stress, sign, 1 / 1660.0,
                             viscosity, fluid, out)
    form = "difference" if sign < 0 else "sum"
    expected = (oracle.tensor_divergence(position, stress, kind, normal, domain.period, kernel.re,
                                         kernel.n0, form) / 1660.0
                + oracle.variable_viscous_acceleration(position, velocity, kind, normal,
                                                       domain.period, kernel.re, kernel.n0,
                                                       kernel.lam, viscosity))
    assert np.abs(out[fluid] - expected[fluid]).max() < 1e-10 * np.abs(expected[fluid]).max()
    assert np.all(out[kind != Kind.FLUID] == 0)
