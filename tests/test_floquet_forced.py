"""floquet.forced: periodic steady state (BVP vs HBM vs long integration), harmonic transfer
functions (closed-form FRF, Mathieu HTF vs time integration, HBM vs modal), output PSD vs
Monte Carlo."""

import numpy as np
import pytest
from gearbox_cases import two_dof_periodic_system
from scipy.integrate import solve_ivp

from floquet import PeriodicSystem
from floquet.forced import harmonic_transfer, output_psd, periodic_response
from floquet.modal import Outputs, floquet_modes
from validation.spectrum.check import (
    interpolated_white_psd,
    montecarlo_psd,
    steady_state_by_integration,
    welch_relative_std,
)

_system = two_dof_periodic_system


FORCE = {0: np.array([1.0, -0.5]), 1: np.array([0.2j, 0.1]), 3: np.array([0.0, 0.05])}


def test_bvp_and_harmonic_balance_agree():
    sysm = _system()
    a = periodic_response(sysm, FORCE)
    b = periodic_response(sysm, FORCE, "hbm")
    assert a.success and b.success
    big = np.abs(b.state).max()
    for j in range(0, 12):
        assert np.abs(a.coefficient(j) - b.coefficient(j)).max() < 1e-10 * big


@pytest.mark.slow
def test_steady_state_matches_long_integration():
    """1e-6 relative per harmonic (harmonics above 1e-4 of the largest) against DOP853
    from rest until every transient decayed below 1e-9 of its start."""
    sysm = _system(c_scale=4.0)
    a = periodic_response(sysm, FORCE, tol=1e-10)
    h, c, _, _ = steady_state_by_integration(sysm, FORCE, decay_tol=1e-9)
    big = np.abs(c).max()
    n_checked = 0
    for j in range(0, 16):
        ref = c[h == j][0]
        if np.abs(ref).max() < 1e-4 * big:
            continue
        err = np.abs(a.coefficient(j) - ref).max() / np.abs(ref).max()
        assert err < 1e-6, (j, err)
        n_checked += 1
    assert n_checked >= 5


def test_rigid_body_force_rules():
    w = np.array([1.0, -1.0])
    K0 = 1e4 * np.outer(w, w)
    sysm = PeriodicSystem.from_harmonics(np.eye(2), 0.01 * K0, {0: K0, 1: 0.1 * K0}, 0.05)
    with pytest.raises(ValueError, match="rigid-body"):
        periodic_response(sysm, np.array([1.0, 0.0]))
    r = periodic_response(sysm, {0: np.array([1.0, -1.0]), 1: np.array([0.5, 0.5])}, "hbm")
    # the oscillating net force drives the rigid mode: x_r = R R^T F_1 / (-(w)^2)
    rigid = 0.5 * (r.coefficient(1)[0] + r.coefficient(1)[1])
    assert abs(rigid - 0.5 / (-(sysm.omega ** 2))) < 1e-12 * abs(rigid)


def test_constant_coefficients_htf_is_the_frf():
    M = np.diag([1.0, 2.0])
    K = np.array([[3e4, -1e4], [-1e4, 2e4]])
    C = np.array([[4.0, -1.0], [-1.0, 3.0]])
    sysm = PeriodicSystem.from_harmonics(M, C, {0: K}, 0.05)
    out = Outputs.from_rows(["x1", "x2", "a2"], np.array([[1, 0, 0, 0], [0, 1, 0, 0],
                                                          [0, 0, 0, 1.0]]), [0, 0, 1])
    B = np.array([[1.0], [0.3]])
    f = np.array([3.0, 17.9, 30.0, -12.0])
    orders = (-2, -1, 0, 1, 2)
    G = harmonic_transfer(sysm, B, out, f, orders)
    Gm = harmonic_transfer(floquet_modes(sysm), B, out, f, orders, method="modal")
    for i, fi in enumerate(f):
        Om = 2 * np.pi * fi
        X = np.linalg.solve(K - Om ** 2 * M + 1j * Om * C, B)[:, 0]
        ref = np.array([X[0], X[1], -(Om ** 2) * X[1]])
        for Gx in (G, Gm):
            assert np.abs(Gx[i, 2, :, 0] - ref).max() < 1e-11 * np.abs(ref).max()
            assert np.abs(Gx[i, [0, 1, 3, 4]]).max() < 1e-11 * np.abs(ref).max()


def test_mathieu_htf_against_time_integration():
    """x'' + c x' + k0 (1 + e cos w t) x = exp(i Omega t), Omega = (3/4) w: the response
    is periodic in 4 T; after the transient, the FFT of one such period gives the
    coefficients at Omega + n w, i.e. G_n(Omega)."""
    k0, c, e, T = 4e3, 2.0, 0.4, 1 / 7.0
    w = 2 * np.pi / T
    sysm = PeriodicSystem.from_harmonics(np.eye(1), [[c]], {0: [[k0]], 1: [[k0 * e / 2]]}, T)
    Om = 0.75 * w
    out = Outputs.from_rows(["x"], np.array([[1.0, 0.0]]))
    orders = (-2, -1, 0, 1, 2)
    G = harmonic_transfer(sysm, np.ones((1, 1)), out, [Om / (2 * np.pi)], orders)[0, :, 0, 0]
    Gm = harmonic_transfer(floquet_modes(sysm), np.ones((1, 1)), out, [Om / (2 * np.pi)],
                           orders, method="modal")[0, :, 0, 0]

    def rhs(t, y):
        x, v = y[:2], y[2:]
        f = np.array([np.cos(Om * t), np.sin(Om * t)])
        return np.concatenate([v, f - c * v - k0 * (1 + e * np.cos(w * t)) * x])

    t_settle = np.ceil(np.log(1e10) / (c / 2) / (4 * T)) * 4 * T
    N = 512
    tt = t_settle + np.arange(N) * 4 * T / N
    sol = solve_ivp(rhs, (0, tt[-1]), np.zeros(4), method="DOP853", rtol=1e-12, atol=1e-16,
                    t_eval=tt)
    z = sol.y[0] + 1j * sol.y[1]
    Z = np.fft.fft(z * np.exp(-1j * Om * (tt - t_settle))) / N  # harmonics of w / 4
    ref = np.array([Z[(4 * o) % N] for o in orders]) * np.exp(-1j * Om * t_settle)
    # the time origin of the harmonics: exp(i (Omega + n w) t) at t = t_settle (n w t_settle
    # is a multiple of 2 pi)
    assert np.abs(G - ref).max() < 1e-8 * np.abs(ref).max()
    assert np.abs(Gm - G).max() < 1e-10 * np.abs(G).max()
    assert np.abs(ref[[0, 1, 3, 4]]).max() > 1e-2 * abs(ref[2])  # genuinely periodic


def test_output_psd_matches_montecarlo():
    """Band-averaged (1 Hz bands, 2-60 Hz) predicted PSD within 4 standard deviations of a
    Welch estimate (Hann, 50 % overlap) from random forcing; the input PSD is that of the
    linearly interpolated white samples, 2 sigma^2 dt sinc^4(f dt)."""
    sysm = _system(c_scale=3.0)
    rows = np.array([[1.0, 0, 0, 0], [1.0, -1.0, 0, 0]])
    B = np.array([[1.0], [0.0]])
    sigma, P = 50.0, 64
    mc = montecarlo_psd(sysm, B, rows, sigma, P, segment_s=10.0,
                        realizations=64, segments=3, settle_s=3.0)
    out = Outputs.from_rows(["x1", "u12"], np.hstack([rows]))
    f = mc.frequency_hz
    sel = (f >= 2.0) & (f < 60.0)
    pred = output_psd(floquet_modes(sysm), B, out,
                      lambda x: interpolated_white_psd(x, sigma, mc.dt), f[sel],
                      orders=range(-10, 11))
    pred_h = output_psd(sysm, B, out, lambda x: interpolated_white_psd(x, sigma, mc.dt),
                        f[sel][::40], orders=range(-10, 11), method="hbm")
    assert np.abs(pred_h.value - pred.value[::40]).max() < 1e-9 * pred.value.max()
    df = f[1] - f[0]
    edges = np.arange(2.0, 60.0 + 1e-9, 1.0)
    bins = int(round(1.0 / df))
    tol = 4 * welch_relative_std(mc.averages, bins)
    fs = f[sel]
    for i in range(edges.size - 1):
        b = (fs >= edges[i]) & (fs < edges[i + 1])
        p = pred.value[b].mean(axis=0)
        m = mc.value[sel][b].mean(axis=0)
        assert np.all(np.abs(m / p - 1) < tol), (edges[i], m / p, tol)
