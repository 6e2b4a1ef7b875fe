import pytest

from debrismps.operators import KernelConstants, weight
from debrismps.validation.operators import check_operators


def test_lattice_constants_match_method():
    # METHOD §1 prints n0 = 22.8093 and lambda = 2.1036 d0^2 for re = 2.4 d0 (56 neighbours).
    k = KernelConstants.for_lattice(0.005)
    assert k.lattice_neighbours == 56
    assert k.n0 == pytest.approx(22.8093, abs=5e-5)
    assert k.lam / 0.005**2 == pytest.approx(2.1036, abs=5e-5)


def test_constants_scale_with_d0_and_re():
    a = KernelConstants.for_lattice(0.01, 2.4)
    b = KernelConstants.for_lattice(0.02, 2.4)
    assert a.n0 == pytest.approx(b.n0, rel=1e-12)
    assert b.lam == pytest.approx(4 * a.lam, rel=1e-12)
    assert KernelConstants.for_lattice(0.01, 3.1).lattice_neighbours > 56


def test_weight_function():
    assert weight(0.5, 2.0) == pytest.approx(3.0)
    assert weight(2.0, 2.0) == 0.0
    assert weight(2.5, 2.0) == 0.0
    assert weight(0.0, 2.0) == 0.0


def test_exact_operators_on_full_lattice():
    # Linear gradient, Laplacian of x^2, linear velocity gradient and tensor divergence are
    # exact on a full lattice: only round-off remains.
    errors = check_operators()
    for name in ("gradient_linear", "laplacian_x2", "velocity_gradient_linear", "divergence_linear"):
        assert errors[name] < 1e-9, name
