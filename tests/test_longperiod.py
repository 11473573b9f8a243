"""floquet.longperiod: low-rank harmonic balance vs the dense Hill harmonic balance (same
equations, another assembly: 1e-9) and vs time integration (independent: DOP853 from the
predicted state, error of the integrator); the long-period monodromy's error estimate."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from floquet import PeriodicSystem
from floquet.longperiod import long_period_monodromy, lowrank_periodic_response


def _system():
    M = np.diag([1.0, 2.0, 1.5])
    K = np.array([[300.0, -100.0, 0.0], [-100.0, 250.0, -80.0], [0.0, -80.0, 180.0]])
    C = 0.01 * K + 0.2 * M
    W = np.array([[1.0, -1.0, 0.0], [0.0, 0.5, -1.0]])
    omega = 1.7
    return M, C, K, W, omega


def _dk(H, amps):
    """dk_i(t) = sum_j a_ij cos(j w t + phi_ij): coefficients j = -2H..2H."""
    m = len(amps)
    c = np.zeros((m, 4 * H + 1), complex)
    for i, terms in enumerate(amps):
        for j, (a, ph) in terms.items():
            c[i, 2 * H + j] += 0.5 * a * np.exp(1j * ph)
            c[i, 2 * H - j] += 0.5 * a * np.exp(-1j * ph)
    return c


AMPS = [{1: (40.0, 0.3), 3: (10.0, -1.0)}, {2: (25.0, 0.7)}]


def _dense_hb(M, C, K, W, omega, c, load, H):
    n = M.shape[0]
    ks = np.arange(-H, H + 1)
    N = 2 * H + 1
    A = np.zeros((N * n, N * n), complex)
    b = np.zeros(N * n, complex)
    for a, k in enumerate(ks):
        w = k * omega
        A[a * n:(a + 1) * n, a * n:(a + 1) * n] += K - w**2 * M + 1j * w * C
        for bb, kk in enumerate(ks):
            j = k - kk
            for i in range(W.shape[0]):
                A[a * n:(a + 1) * n, bb * n:(bb + 1) * n] += c[i, 2 * H + j] * np.outer(W[i], W[i])
    for k, f in load.items():
        b[(k + H) * n:(k + H + 1) * n] += f
        if k:
            b[(-k + H) * n:(-k + H + 1) * n] += np.conj(f)
    return np.linalg.solve(A, b).reshape(N, n)


def test_lowrank_equals_dense_harmonic_balance():
    M, C, K, W, omega = _system()
    H = 12
    c = _dk(H, AMPS)
    load = {0: np.array([1.0, 0.0, -0.5]), 2: np.array([0.0, 0.3j, 0.1])}
    r = lowrank_periodic_response(M, C, K, W, c, omega, load, rtol=1e-13)
    assert r.success, r.message
    X = _dense_hb(M, C, K, W, omega, c, load, H)
    assert np.abs(r.X - X).max() < 1e-9 * np.abs(X).max()
    assert np.allclose(r.U, r.X @ W.T, atol=1e-12 * np.abs(r.U).max())


def test_lowrank_matches_time_integration():
    M, C, K, W, omega = _system()
    H = 40  # dk has 3 harmonics: the response's harmonics decay geometrically
    c = _dk(H, AMPS)
    f0 = np.array([1.0, 0.0, -0.5])
    r = lowrank_periodic_response(M, C, K, W, c, omega, {0: f0}, rtol=1e-13)
    T = 2 * np.pi / omega
    Minv = np.linalg.inv(M)

    def dk_t(t):
        return np.array([sum(a * np.cos(j * omega * t + ph) for j, (a, ph) in terms.items())
                         for terms in AMPS])

    def rhs(t, y):
        x, v = y[:3], y[3:]
        Kt = K + (W.T * dk_t(t)) @ W
        return np.concatenate([v, Minv @ (f0 - C @ v - Kt @ x)])

    y0 = np.concatenate([r.at(0.0)[0], r.at(0.0, derivative=1)[0]])
    t = np.linspace(0, 2 * T, 41)
    sol = solve_ivp(rhs, (0, 2 * T), y0, method="DOP853", rtol=1e-12, atol=1e-14, t_eval=t)
    x_hb = r.at(t)
    scale = np.abs(x_hb).max()
    assert np.abs(sol.y[:3].T - x_hb).max() < 1e-8 * scale
    f, amp = r.line_amplitudes(np.eye(3)[:1])
    assert f[1] == pytest.approx(omega / (2 * np.pi)) and amp.shape == (H + 1, 1)


def test_bad_coefficient_shape():
    M, C, K, W, omega = _system()
    with pytest.raises(ValueError, match="4H\\+1"):
        lowrank_periodic_response(M, C, K, W, np.zeros((2, 10)), omega, {0: np.ones(3)})


def test_long_period_monodromy_error_estimate():
    # damped Mathieu x'' + 2 z x' + (a - 2 q cos 2t) x = 0: Re(exponents) = -z exactly in
    # the stable region (x = exp(-z t) y with y an undamped Mathieu solution)
    z, a, q = 0.05, 2.5, 0.4
    K = {0: np.array([[a]]), 1: np.array([[-q + 0j]]), -1: np.array([[-q + 0j]])}
    s = PeriodicSystem.from_harmonics(np.eye(1), np.array([[2 * z]]), K, np.pi)
    r = long_period_monodromy(s, tol=1e-8, n_steps=16)
    assert r.success, r.message
    assert r.error_estimate <= 1e-8
    assert np.allclose(np.asarray(r.result.exponents).real, -z, atol=1e-8)


def test_evaluation_on_a_uniform_grid_equals_the_direct_sum():
    M, C, K, W, omega = _system()
    H = 12
    r = lowrank_periodic_response(M, C, K, W, _dk(H, AMPS), omega, {0: np.ones(3)})
    T = 2 * np.pi / omega
    t = 0.3 + np.arange(70) * T / 32  # 32 per period, over two periods
    fast = r.at(t, derivative=1)
    E = np.exp(1j * np.outer(t, r.harmonics * omega))
    direct = np.real(E @ ((1j * r.harmonics * omega)[:, None] * r.X))
    assert np.allclose(fast, direct, atol=1e-12 * np.abs(direct).max())
