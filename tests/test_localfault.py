"""The local-fault long-period monodromy (floquet.longperiod.localfault) against independent
references.

References: the monodromy integrated knot interval by knot interval in time order with
scipy's DOP853 on the exact coefficients (``LocallyPerturbedSystem.stiffness_at``): another
integrator, no repetition, no collocation; the healthy limit against
:func:`floquet.monodromy` of the base system (its own batched route) raised to the number
of base periods; the collocation's order 2Q from the convergence of the error.
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from floquet import PeriodicSystem, monodromy
from floquet.errors import ShapeError
from floquet.hill import match_exponents
from floquet.longperiod.localfault import LocallyPerturbedSystem, local_fault_monodromy

REPEATS = 4


def _chain(knots_per_period=32, window=(40, 56), amplitude=0.3, shift=0):
    """3-DOF chain grounded at DOF 0: springs k1 (ground-0, periodic), k2 (0-1, local
    piecewise-linear change in base period 1), k3 (1-2)."""
    M = np.diag([1.0, 2.0, 1.5])
    k1, k2, k3 = 3.0, 2.0, 1.2
    e = np.eye(3)
    w1, w2, w3 = e[0], e[0] - e[1], e[1] - e[2]
    K0 = k1 * np.outer(w1, w1) + k2 * np.outer(w2, w2) + k3 * np.outer(w3, w3)
    C = 0.01 * K0 + 0.005 * M
    Tb = 2 * np.pi / 1.3
    base = PeriodicSystem.from_harmonics(M, C, {0: K0, 1: 0.15 * k1 * np.outer(w1, w1)}, Tb)
    N = REPEATS * knots_per_period
    d = np.zeros(N)
    a, b = window[0] + shift, window[1] + shift
    d[a:b] = amplitude * k2 * np.sin(np.pi * (np.arange(a, b) - a + 1) / (b - a + 1))
    return LocallyPerturbedSystem(base, REPEATS, w2[None, :], d[None, :])


def _reference_monodromy(sysm: LocallyPerturbedSystem) -> np.ndarray:
    """DOP853 over each knot interval in time order on the exact coefficients."""
    n = sysm.n
    M = np.asarray(sysm.base.M)
    C = np.asarray(sysm.base.C_harmonic(0).real)
    Mi = np.linalg.inv(M)

    def rhs(t, y):
        K = sysm.stiffness_at(t)
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ K, -Mi @ C]])
        return (A @ y.reshape(2 * n, 2 * n)).ravel()

    h = sysm.period / sysm.knots
    Phi = np.eye(2 * n)
    for j in range(sysm.knots):
        # midpoint evaluation inside the interval: the coefficient is smooth there
        sol = solve_ivp(rhs, (j * h, (j + 1) * h), Phi.ravel(), method="DOP853",
                        rtol=1e-12, atol=1e-14)
        Phi = sol.y[:, -1].reshape(2 * n, 2 * n)
    return Phi


def _max_multiplier_difference(mu, Phi_ref) -> float:
    ref = np.linalg.eigvals(Phi_ref)
    mu = np.asarray(mu)
    ia, ib = match_exponents(mu, ref)
    return float(np.abs(mu[ia] - ref[ib]).max())


@pytest.fixture(scope="module")
def reference():
    return _reference_monodromy(_chain())


def test_multipliers_match_knot_by_knot_integration(reference):
    r = local_fault_monodromy(_chain(), tol=1e-8)
    assert r.success, r.message
    # the estimate is the 3-node solve's error (measured: equal to it within the 5-node
    # solve's error); the reported 5-node result is far more accurate
    err_coarse = _max_multiplier_difference(r.coarse.multipliers, reference)
    err = _max_multiplier_difference(r.result.multipliers, reference)
    assert err_coarse <= 1.01 * r.error_estimate + 1e-11, (err_coarse, r.error_estimate)
    # DOP853 at rtol 1e-12 over 128 intervals: ~1e-12
    assert err <= 1e-10, err
    # negative control: the same change three knots later is a different system, far
    # outside (one knot later it is the mirror image about the base's symmetry axis, whose
    # multipliers are the same: measured equal to 1e-12)
    moved = _max_multiplier_difference(
        local_fault_monodromy(_chain(shift=3), tol=1e-8).result.multipliers, reference)
    assert moved > 1e3 * max(err, r.error_estimate), (moved, err)


def test_repetition_found():
    r = local_fault_monodromy(_chain(), tol=1e-8)
    info = r.result.integration
    # 32 healthy phases + the 17 intervals touching the change (16 nonzero knots)
    assert info["intervals"] == 32 + 17
    assert info["base_period_kinds"] == 2


def test_collocation_order():
    """Error of the 1-node solve (order 2) falls 4x per halved knot spacing, the 2-node
    solve (order 4) 16x, the 3-node (order 6) 64x: the rates of Gauss collocation
    (measured 3.9, 15.7, 61)."""
    errs = {1: [], 2: [], 3: []}
    for kpp in (16, 32):
        s = _chain(knots_per_period=kpp, window=(kpp + kpp // 4, 2 * kpp - kpp // 4))
        ref = _reference_monodromy(s)
        for q in errs:
            mu = local_fault_monodromy(s, nodes=q, tol=1.0).coarse.multipliers
            errs[q].append(_max_multiplier_difference(mu, ref))
    r1 = errs[1][0] / errs[1][1]
    r2 = errs[2][0] / errs[2][1]
    assert 3.0 < r1 < 5.5, errs
    assert 10.0 < r2 < 24.0, errs
    r3 = errs[3][0] / errs[3][1]
    assert 40.0 < r3 < 90.0, errs


def test_healthy_limit_is_base_monodromy_power():
    s = _chain(amplitude=0.0)
    r = local_fault_monodromy(s, tol=1e-9)
    assert r.result.integration["intervals"] == 32
    mb = monodromy(s.base, rtol=1e-12)
    ref = np.asarray(mb.multipliers) ** REPEATS
    mu = np.asarray(r.result.multipliers)
    ia, ib = match_exponents(mu, ref)
    assert np.abs(mu[ia] - ref[ib]).max() <= 1e-9


def test_estimate_fails_when_tolerance_not_met():
    r = local_fault_monodromy(_chain(knots_per_period=4, window=(5, 7)), nodes=1, tol=1e-14)
    assert not r.success
    assert "required" in r.message
    assert r.error_estimate > 1e-14


def test_bad_input_names_the_field():
    s = _chain()
    with pytest.raises(ShapeError, match="values"):
        LocallyPerturbedSystem(s.base, REPEATS, s.vectors, s.values[:, :-1])
    with pytest.raises(ShapeError, match="vectors"):
        LocallyPerturbedSystem(s.base, REPEATS, np.ones((1, 2)), s.values)
    with pytest.raises(ValueError, match="repeats"):
        LocallyPerturbedSystem(s.base, 0, s.vectors, s.values)
    with pytest.raises(ValueError, match="nodes"):
        local_fault_monodromy(s, nodes=0)
