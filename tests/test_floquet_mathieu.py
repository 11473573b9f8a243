"""Mathieu equation x'' + (a - 2q cos 2t) x = 0 against scipy.special characteristic values.

For q > 0 the characteristic values order as a_0 < b_1 < a_1 < b_2 < a_2 < ...; the motion is
unstable inside the tongues (b_r, a_r), r >= 1, and stable between them.  Period pi, w = 2.
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.special import mathieu_a, mathieu_b

from floquet import PeriodicSystem, hill, monodromy


def mathieu(a, q, zeta=0.0):
    """x'' + 2 zeta x' + (a - 2 q cos 2t) x = 0 as K_0 = a, K_{+-1} = -q (w = 2)."""
    return PeriodicSystem.from_harmonics([[1.0]], [[2 * zeta]], {0: [[a]], 1: [[-q]]}, np.pi)


def reference_multipliers(a, q, zeta=0.0):
    """Independent monodromy: solve_ivp of the 2x2 fundamental matrix at tight tolerance."""

    def rhs(t, y):
        Y = y.reshape(2, 2)
        A = np.array([[0.0, 1.0], [-(a - 2 * q * np.cos(2 * t)), -2 * zeta]])
        return (A @ Y).ravel()

    sol = solve_ivp(rhs, (0, np.pi), np.eye(2).ravel(), method="DOP853", rtol=1e-13,
                    atol=1e-14)
    return np.linalg.eigvals(sol.y[:, -1].reshape(2, 2))


CASES = [(r, q) for r in (1, 2, 3) for q in (0.5, 1.0, 2.0)]


@pytest.mark.parametrize("r,q", CASES)
def test_tongue_boundaries_hill(r, q):
    lo, hi = mathieu_b(r, q), mathieu_a(r, q)
    width = hi - lo
    d = 1e-2 * width
    inside = [lo + d, 0.5 * (lo + hi), hi - d]
    outside = [lo - d, hi + d]
    for a in inside:
        res = hill(mathieu(a, q), harmonics=30)
        assert res.success, res.message
        assert not res.stable, (r, q, a)
        assert res.max_growth_rate > 0
    for a in outside:
        res = hill(mathieu(a, q), harmonics=30)
        assert res.success, res.message
        assert res.stable, (r, q, a, res.exponents)
        np.testing.assert_allclose(np.abs(res.multipliers), 1.0, atol=1e-9)


@pytest.mark.parametrize("r,q", CASES[::2])
def test_tongue_boundaries_monodromy(r, q):
    lo, hi = mathieu_b(r, q), mathieu_a(r, q)
    d = 1e-2 * (hi - lo)
    assert not monodromy(mathieu(0.5 * (lo + hi), q)).stable
    assert not monodromy(mathieu(lo + d, q)).stable
    assert monodromy(mathieu(lo - d, q)).stable
    assert monodromy(mathieu(hi + d, q)).stable


@pytest.mark.parametrize("r,q", [(1, 1.0), (2, 2.0), (3, 2.0)])
def test_growth_inside_tongue_vs_independent_monodromy(r, q):
    a = 0.5 * (mathieu_b(r, q) + mathieu_a(r, q))
    mu = reference_multipliers(a, q)
    growth = np.log(np.abs(mu).max()) / np.pi
    res = hill(mathieu(a, q), harmonics=30)
    assert res.success
    assert res.max_growth_rate == pytest.approx(growth, rel=1e-9)
    # the unstable exponents sit on the tongue's frequency r w / 2 = r (mod w): real multipliers
    assert np.allclose(np.abs(np.sin(np.pi * res.exponents.imag)), 0, atol=1e-9)
    # a DOP853 monodromy of the package agrees as well
    mo = monodromy(mathieu(a, q))
    assert mo.max_growth_rate == pytest.approx(growth, rel=1e-8)


@pytest.mark.parametrize("a,q", [(3.0, 1.0), (0.2, 0.3), (6.0, 2.0)])
def test_stable_exponents_match_independent_monodromy(a, q):
    mu = reference_multipliers(a, q)
    res = hill(mathieu(a, q), harmonics=30)
    # compare multipliers as sets
    d = np.abs(np.sort_complex(res.multipliers)[:, None] - mu[None, :]).min(axis=1)
    assert d.max() < 1e-10
    # the basis exponent is the one centred on harmonic 0; at q -> 0 it is sqrt(a)
    small = hill(mathieu(a, 1e-6), harmonics=10)
    np.testing.assert_allclose(small.frequencies_hz * 2 * np.pi, np.sqrt(a), rtol=1e-9)


@pytest.mark.parametrize("a,q,zeta", [(1.0, 0.8, 0.05), (1.0, 0.8, 0.4), (4.2, 1.5, 0.02)])
def test_damped_mathieu(a, q, zeta):
    """x = exp(-zeta t) y turns the damped equation into Mathieu with a - zeta^2.

    So the damped exponents are the undamped ones at a - zeta^2 shifted by -zeta, and the
    damped system is unstable iff the undamped growth there exceeds zeta.
    """
    mu0 = reference_multipliers(a - zeta**2, q)
    growth0 = np.log(np.abs(mu0)) / np.pi
    res = hill(mathieu(a, q, zeta), harmonics=30)
    assert res.success, res.message
    np.testing.assert_allclose(np.sort(res.exponents.real), np.sort(growth0 - zeta), atol=1e-9)
    assert res.stable == bool(growth0.max() <= zeta)
    ref = reference_multipliers(a, q, zeta)
    d = np.abs(res.multipliers[:, None] - ref[None, :]).min(axis=1)
    assert d.max() < 1e-10
    mo = monodromy(mathieu(a, q, zeta))
    assert np.abs(mo.multipliers[:, None] - ref[None, :]).min(axis=1).max() < 1e-9


def test_damped_mathieu_stability_boundary():
    """Inside the first tongue, damping zeta stabilizes exactly when zeta > growth."""
    q = 1.0
    a0 = 0.5 * (mathieu_b(1, q) + mathieu_a(1, q))
    g = np.log(np.abs(reference_multipliers(a0, q)).max()) / np.pi
    # pick a so that a - zeta^2 = a0 for two damping values around g
    for zeta, expect in [(0.98 * g, False), (1.02 * g, True)]:
        res = hill(mathieu(a0 + zeta**2, q, zeta), harmonics=30)
        assert res.stable is expect
