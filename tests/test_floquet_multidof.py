"""Multi-DOF systems: Hill vs exact expm monodromy, stiff damping, rigid-body modes, strategies."""

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.optimize import linear_sum_assignment

from floquet import STRATEGIES, PeriodicSystem, hill, monodromy, register_strategy


def matched_error(a, b):
    """Largest distance between two sets of complex numbers after optimal matching."""
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape
    r, c = linear_sum_assignment(np.abs(a[:, None] - b[None, :]))
    return np.abs(a[r] - b[c]).max()


def random_spd(rng, n, scale):
    X = rng.standard_normal((n, n))
    return scale * (X @ X.T / n + np.eye(n))


def exact_multipliers(M, C, pieces, durations):
    """Independent monodromy: product of expm of the state matrices (built here)."""
    n = M.shape[0]
    Mi = np.linalg.inv(M)
    Phi = np.eye(2 * n)
    for K, d in zip(pieces, durations, strict=True):
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ K, -Mi @ C]])
        Phi = expm(A * d) @ Phi
    return np.linalg.eigvals(Phi)


@pytest.mark.parametrize("seed,n,m", [(0, 2, 2), (1, 3, 3), (2, 3, 2)])
def test_piecewise_hill_vs_expm(seed, n, m):
    rng = np.random.default_rng(seed)
    M = random_spd(rng, n, 1.0)
    K0 = random_spd(rng, n, 20.0)
    pieces = [K0 + random_spd(rng, n, 2.0) * rng.uniform(0.2, 1.0) for _ in range(m)]
    C = 0.01 * K0 / 20
    durations = rng.uniform(0.3, 1.0, m)
    sysm = PeriodicSystem.piecewise(M, C, pieces, durations)
    mu = exact_multipliers(M, C, pieces, durations)
    res = hill(sysm, harmonics=60)
    assert res.success, res.message
    assert res.exponents.shape == (2 * n,)
    assert matched_error(res.multipliers, mu) < 2e-5
    mo = monodromy(sysm)
    assert matched_error(mo.multipliers, mu) < 1e-12
    # the unfolded monodromy exponents (by matching to Hill) are Hill's basis exponents
    mo2 = monodromy(sysm, unfold=res)
    assert matched_error(mo2.exponents, res.exponents) < 1e-3


def test_strip_and_eigenvector_strategies_agree():
    rng = np.random.default_rng(5)
    n = 3
    M = random_spd(rng, n, 1.0)
    K0 = random_spd(rng, n, 30.0)
    K1 = 0.1 * random_spd(rng, n, 30.0)
    sysm = PeriodicSystem.from_harmonics(M, 0.02 * M, {0: K0, 1: K1 * (0.3 + 0.4j)}, 1.3)
    e = hill(sysm, harmonics=20)
    s = hill(sysm, harmonics=20, strategy="strip")
    p = hill(sysm, harmonics=20, strategy="strip", strategy_options={"strip": "positive"})
    assert e.success and s.success and p.success
    w = sysm.omega
    assert np.all(np.abs(s.exponents.imag) <= w / 2 + 1e-9)
    assert np.all((p.exponents.imag >= -1e-9) & (p.exponents.imag < w))
    assert matched_error(e.multipliers, s.multipliers) < 1e-10
    assert matched_error(e.multipliers, p.multipliers) < 1e-10
    # unfolded frequencies are the same physical ones
    np.testing.assert_allclose(np.sort(s.frequencies_hz), np.sort(e.frequencies_hz), atol=1e-9)
    # eigenvector basis at small modulation: the mean-system frequencies (physical, unfolded)
    small = PeriodicSystem.from_harmonics(M, 0 * M, {0: K0, 1: 1e-8 * K1}, 1.3)
    f0 = np.sqrt(np.linalg.eigvals(np.linalg.solve(M, K0)).real) / (2 * np.pi)
    np.testing.assert_allclose(hill(small, 4).positive_frequencies_hz, np.sort(f0), rtol=1e-9)


def test_unknown_strategy_lists_options():
    sysm = PeriodicSystem.from_harmonics([[1.0]], [[0.0]], {0: [[1.0]]}, 1.0)
    with pytest.raises(ValueError, match="eigenvector.*strip"):
        hill(sysm, 2, strategy="nearest")
    register_strategy("strip_again", STRATEGIES["strip"])
    assert hill(sysm, 2, strategy="strip_again").success
    del STRATEGIES["strip_again"]


def test_stiff_damping_hill_recovers_what_monodromy_loses():
    """One lightly and one strongly damped mode coupled by periodic stiffness.

    Liouville: the exponents sum to the mean trace of A(t), -tr(M^-1 C) (exact).  The strong
    exponent (~ -400 1/s, multiplier e^-250) underflows in the monodromy, which is flagged;
    Hill recovers it and the sum.
    """
    M = np.eye(2)
    C = np.diag([0.02, 400.0])
    K0 = np.array([[4.0, -1.0], [-1.0, 3.0]])
    K1 = np.array([[0.4, -0.3], [-0.3, 0.2]])
    sysm = PeriodicSystem.from_harmonics(M, C, {0: K0, 1: K1}, 0.2 * np.pi)
    res = hill(sysm, harmonics="auto", tol=1e-12)
    assert res.success and res.converged, res.message
    assert res.exponents.sum().real == pytest.approx(-np.trace(C), rel=1e-12)
    assert abs(res.exponents.sum().imag) < 1e-9
    mo = monodromy(sysm, unfold=res)
    # the multiplier e^-250 is below round-off of the largest: flagged, its exponent not
    # returned as a number, the result not a success; stability still determined
    assert mo.unreliable.sum() == 1
    assert "underflow" in mo.message and not mo.success
    for key in ("exponents", "folded_exponents", "multipliers", "frequencies_hz"):
        assert np.isnan(np.asarray(mo[key])[mo.unreliable]).all(), key
        assert np.isfinite(np.asarray(mo[key])[~mo.unreliable]).all(), key
    assert mo.stable and mo.stability_determined
    assert mo.max_growth_rate == pytest.approx(res.exponents.real.max(), abs=1e-9)
    # the well-conditioned exponents agree
    good = mo.exponents[~mo.unreliable]
    d = np.abs(good[:, None] - res.exponents[None, :]).min(axis=1)
    assert d.max() < 1e-8


def gear_train(km):
    """Motor - shaft - gear 1 = mesh = gear 2 - shaft - load; mesh deflection r1 t1 + r2 t2."""
    ks1, ks2, r1, r2 = 2e4, 3e4, 0.03, 0.05
    K = np.zeros((4, 4))
    K[np.ix_([0, 1], [0, 1])] += ks1 * np.array([[1, -1], [-1, 1]])
    K[np.ix_([2, 3], [2, 3])] += ks2 * np.array([[1, -1], [-1, 1]])
    g = np.array([0.0, r1, r2, 0.0])
    return K + km * np.outer(g, g)


def test_rigid_body_mode_deflated():
    """A free drive train: K(t) r = 0 for the rigid rotation (Jordan pair of zero exponents)."""
    M = np.diag([0.02, 0.003, 0.008, 0.05])
    pieces = [gear_train(4e8), gear_train(3e8)]
    Tm = 1 / 912.0
    C = 1e-6 * gear_train(3.5e8)
    sysm = PeriodicSystem.piecewise(M, C, pieces, [0.4 * Tm, 0.6 * Tm])
    res = hill(sysm, harmonics=30)
    assert res.rigid_body == 1
    assert res.exponents.shape == (6,)
    assert res.success, res.message
    assert np.all(np.abs(res.exponents) > 100)  # no zero exponent in the basis
    mo = monodromy(sysm)
    assert mo.rigid_body == 1
    # exact multipliers of the full (undeflated) system contain the double 1 of the rigid mode
    mu = exact_multipliers(M, C, pieces, [0.4 * Tm, 0.6 * Tm])
    near_one = np.abs(mu - 1) < 1e-5
    assert near_one.sum() == 2
    assert matched_error(mo.multipliers, mu[~near_one]) < 1e-10
    assert matched_error(res.multipliers, mu[~near_one]) < 1e-4
    # without deflation the Jordan block does not crash anything
    keep = hill(sysm, harmonics=10, rigid_body="keep")
    assert keep.rigid_body == 0
    assert np.isfinite(keep.eigenvalues).all()
