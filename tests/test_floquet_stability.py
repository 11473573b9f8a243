"""Campbell diagrams and stability maps (arrays) against isolated solves and Mathieu tongues."""

import numpy as np
import pytest
from scipy.special import mathieu_a, mathieu_b

from floquet import (
    PeriodicSystem,
    campbell,
    hill,
    hill_operator,
    is_stable,
    max_growth_rate,
    monodromy,
    scale_variation,
    stability_map,
)


def two_dof():
    M = np.diag([1.0, 1.5])
    K0 = np.array([[50.0, -10.0], [-10.0, 30.0]])
    K1 = np.array([[4.0, -2.0], [-2.0, 1.0]]) * (0.5 - 0.2j)
    return PeriodicSystem.from_harmonics(M, 0.01 * K0 / 10, {0: K0, 1: K1}, 1.0)


def test_campbell_equals_isolated_solves():
    sysm = two_dof()
    f = np.linspace(0.3, 3.0, 7)
    c = campbell(sysm, f, harmonics=12, keep_eigenvalues=True)
    assert c["exponents"].shape == (7, 4)
    assert c["eigenvalues"].shape == (7, 4 * 25)
    assert c["success"].all()
    for i, fi in enumerate(f):
        res = hill(sysm.with_period(1 / fi), harmonics=12)
        np.testing.assert_allclose(c["exponents"][i], res.exponents, rtol=1e-10, atol=1e-10)
        assert c["stable"][i] == res.stable
        assert c["max_growth_rate"][i] == pytest.approx(res.max_growth_rate, abs=1e-10)


def test_hill_operator_affine_in_fundamental():
    """Hill(w) = H0 + w D: the operator assembled once reproduces any fundamental."""
    sysm = two_dof()
    op = hill_operator(sysm, 5)
    other = hill_operator(sysm.with_period(0.37), 5)
    np.testing.assert_allclose(op.matrix(other.omega), other.matrix(), atol=1e-12)


def test_stability_map_mathieu_first_tongue():
    """Mathieu in fundamental/variation form: x'' + (a - 2q cos(w t)) x = 0, w = 2 pi f.

    Rescaling time by w/2 maps it to the standard form with a' = 4a/w^2, q' = 4q/w^2, so the
    first tongue is b_1(q') < a' < a_1(q').
    """
    a, q = 1.0, 0.2
    base = PeriodicSystem.from_harmonics([[1.0]], [[0.0]], {0: [[a]], 1: [[-q]]}, np.pi)
    f = np.linspace(0.2, 0.45, 26)
    variations = np.array([0.5, 1.0, 2.0])
    for method in ("hill", "monodromy"):
        sm = stability_map(base, f, variations, method=method, harmonics=16)
        assert sm["max_growth_rate"].shape == (3, 26)
        for i, v in enumerate(variations):
            w = 2 * np.pi * f
            ap, qp = 4 * a / w**2, 4 * q * v / w**2
            unstable = (ap > mathieu_b(1, qp)) & (ap < mathieu_a(1, qp))
            # points too close to a boundary are not asserted
            margin = np.minimum(np.abs(ap - mathieu_b(1, qp)), np.abs(ap - mathieu_a(1, qp)))
            clear = margin > 1e-3
            np.testing.assert_array_equal(sm["stable"][i][clear], ~unstable[clear])
            assert unstable[clear].any() and (~unstable[clear]).any()


def test_scale_variation_and_helpers():
    sysm = two_dof()
    s0 = scale_variation(sysm, 0.0)
    res0 = hill(s0, 3)
    M = sysm.M
    f0 = np.sqrt(np.linalg.eigvals(np.linalg.solve(M, sysm.K_harmonic(0).real)).real)
    np.testing.assert_allclose(np.sort(np.abs(res0.exponents.imag))[::2], np.sort(f0), rtol=1e-3)
    res = hill(sysm, 10)
    assert is_stable(res) == res.stable
    assert is_stable(res.exponents, sysm.period) == res.stable
    assert max_growth_rate(res) == pytest.approx(res.exponents.real.max())
    mo = monodromy(sysm)
    assert max_growth_rate(mo) == pytest.approx(res.max_growth_rate, rel=1e-6)
    with pytest.raises(ValueError, match="period"):
        is_stable(res.exponents)
    pw = PeriodicSystem.piecewise(np.eye(1), np.zeros((1, 1)), [[[1.0]], [[3.0]]], [0.5, 0.5])
    pw2 = scale_variation(pw, 0.5)
    np.testing.assert_allclose([p.K[0, 0] for p in pw2.pieces], [1.5, 2.5])


def test_campbell_bad_input():
    with pytest.raises(ValueError, match="fundamentals_hz"):
        campbell(two_dof(), [1.0, -2.0])
    with pytest.raises(ValueError, match="method"):
        stability_map(two_dof(), [1.0], method="magic")
