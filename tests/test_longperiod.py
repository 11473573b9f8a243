"""floquet.longperiod.harmonic: low-rank harmonic balance vs the dense Hill harmonic balance (same
equations, another assembly: 1e-9) and vs time integration (independent: DOP853 from the
predicted state, error of the integrator); the long-period monodromy's error estimate; the
sub-interval repetition route vs the plain full-period DOP853 monodromy (same integrator,
no decomposition) and vs Hill (independent), with its negative controls."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import linear_sum_assignment

from floquet import PeriodicSystem, hill, monodromy
from floquet.longperiod.harmonic import (
    long_period_monodromy,
    lowrank_periodic_response,
    repeated_product,
    sub_interval_labels,
)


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


# ------------------------------------------------------------------ sub-interval repetition
# A 2-DOF "gearbox" over a long period of P healthy periods Th: one mesh-like rank-one
# stiffness, periodic in Th, plus a local "fault" (a narrow Gaussian dip, 1e-22 of its depth
# at the sub-interval ends) once inside sub-interval 1 and once straddling sub-intervals 3|4.
P, TH = 6, 0.01
SIG = 0.05 * TH
CENTRES = (1.5 * TH, 4.0 * TH)
MASS = np.diag([1.0, 1.5])
K0 = 4e4 * np.array([[2.0, -1.0], [-1.0, 1.5]])
DAMP = 2e-4 * K0 + 1.0 * MASS
WW = np.outer([1.0, -1.0], [1.0, -1.0])
LABELS = [0, 1, 0, 3, 4, 0]


def _mesh(t, depth=4e3):
    T = P * TH
    t = t % T
    g = sum(np.exp(-0.5 * (((t - c + T / 2) % T - T / 2) / SIG) ** 2) for c in CENTRES)
    return 1e4 * (1 + 0.3 * np.cos(2 * np.pi * t / TH) + 0.1 * np.sin(4 * np.pi * t / TH)) \
        - depth * g


def _faulted(depth=4e3):
    return PeriodicSystem.from_function(MASS, DAMP, lambda t: K0 + _mesh(t, depth) * WW,
                                        P * TH, n_samples=1024)


def _matched(a, b):
    a, b = np.asarray(a), np.asarray(b)
    c = np.abs(a[:, None] - b[None, :])
    r, k = linear_sum_assignment(c)
    return float(c[r, k].max())


@pytest.fixture(scope="module")
def faulted():
    s = _faulted()
    return s, monodromy(s, method="DOP853", rtol=1e-12, atol=1e-14)


def test_repetition_detected_and_equal_to_the_full_period_monodromy(faulted):
    s, ref = faulted
    rep = sub_interval_labels(s, P)
    assert rep.labels.tolist() == LABELS
    assert rep.difference < 1e-14 and rep.separation > 1e-3
    r = long_period_monodromy(s, intervals=P, rtol=1e-9)
    assert r.success, r.message
    assert r.error_estimate <= 1e-8
    assert "4 distinct of 6" in r.message
    # the same equations integrated over the whole period in one DOP853 run at 1e-12:
    # agreement to the integration tolerance of the repetition route's reference (1e-11)
    assert _matched(r.result.multipliers, ref.multipliers) < 1e-9
    # a declared (correct) repetition gives the same
    d = long_period_monodromy(s, intervals=P, labels=LABELS, rtol=1e-9)
    assert _matched(d.result.multipliers, r.result.multipliers) < 1e-12


@pytest.mark.slow
def test_repetition_route_against_hill(faulted):
    # independent method: Hill on the Fourier series of the same stiffness (FFT of 1024
    # samples; the Gaussian's harmonics are below 1e-12 of the mean beyond j = 140)
    s, _ = faulted
    sh = PeriodicSystem.from_harmonics(MASS, DAMP, {j: v for j, v in s.K_harmonics.items()
                                                   if 0 <= j <= 140}, s.period)
    h = hill(sh, harmonics=140, method="dense")
    assert h.success, h.message
    r = long_period_monodromy(s, intervals=P, rtol=1e-9)
    assert _matched(r.result.multipliers, h.multipliers) < 1e-8


def test_wrong_repetition_is_refused_or_changes_the_answer(faulted):
    s, ref = faulted
    # declared: the faulty sub-interval 1 "like" the healthy 0 -> refused, naming it
    with pytest.raises(ValueError, match=r"labels\[1\] = 0"):
        long_period_monodromy(s, intervals=P, labels=[0, 0, 0, 3, 4, 0])
    with pytest.raises(ValueError, match="labels"):
        sub_interval_labels(s, P, labels=[0, 1, 2])
    # the product with that wrong repetition (bypassing the check) is not the monodromy
    from floquet._propagate import ScaledState, sub_interval_propagators

    st = ScaledState(s)
    E, _ = sub_interval_propagators(st, np.arange(P) * TH, TH, 1e-11, 1e-13)
    good = st.to_physical(repeated_product(dict(enumerate(E)), LABELS))
    bad = st.to_physical(repeated_product(dict(enumerate(E)), [0, 0, 0, 3, 4, 0]))
    assert _matched(np.linalg.eigvals(good), ref.multipliers) < 1e-9
    assert _matched(np.linalg.eigvals(bad), ref.multipliers) > 1e-4
    # a wrong sub-interval count (5 for a period of 6 healthy ones): nothing repeats, so
    # every sub-interval is integrated and the answer stays the monodromy's
    assert sub_interval_labels(s, 5).distinct.size == 5
    r = long_period_monodromy(s, intervals=5, rtol=1e-9)
    assert "no two of the 5" in r.message
    assert _matched(r.result.multipliers, ref.multipliers) < 1e-9


def test_truncated_series_of_a_local_fault_does_not_repeat():
    # a Fourier series is analytic: truncated at 20 harmonics of the long period the fault's
    # Gibbs tails reach every sub-interval, and the detection sees it
    s = _faulted()
    sh = PeriodicSystem.from_harmonics(MASS, DAMP, {j: v for j, v in s.K_harmonics.items()
                                                   if 0 <= j <= 20}, s.period)
    rep = sub_interval_labels(sh, P)
    assert rep.distinct.size == P and rep.separation > 1e-6
    # without the fault the same truncation repeats in every sub-interval (period Th)
    healthy = _faulted(depth=0.0)
    hh = PeriodicSystem.from_harmonics(MASS, DAMP, {j: v for j, v in healthy.K_harmonics.items()
                                                   if 0 <= j <= 20}, s.period)
    assert sub_interval_labels(hh, P).distinct.tolist() == [0]


def test_repeated_product_equals_the_ordered_product():
    rng = np.random.default_rng(1)
    E = {k: np.eye(4) + 0.3 * rng.standard_normal((4, 4)) for k in (0, 2, 5)}
    labels = [0, 0, 0, 2, 5, 5, 0, 0, 0, 0, 0]
    ref = np.eye(4)
    for k in labels:
        ref = E[k] @ ref
    assert np.allclose(repeated_product(E, labels), ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())


# ------------------------------------------------------------------ the faulted testbed
F_LONG = 5.7  # Hz: the common period of a fault on gear 1 of the testbed at 1710 rpm


def _testbed_system(faults, fundamental_hz, n_harmonics, cutoff_hz=1000.0):
    """The testbed (potential-energy stiffness, default AMM model) as a periodic system in
    ``n_harmonics`` harmonics of ``fundamental_hz``, reduced at ``cutoff_hz``."""
    from floquet.reduction import reduce_modal
    from models import testbed
    from validation.amm.model import build_amm
    from validation.faults.steady import diagnosis_gearbox, stiffness_series

    model = build_amm(diagnosis_gearbox(testbed(), faults))
    mean, c = stiffness_series(model, n_harmonics, fundamental_hz=fundamental_hz)
    K = {0: (model.K0 + (model.W.T * mean) @ model.W).astype(complex)}
    for i in range(len(mean)):
        for j in np.flatnonzero(c[i]):
            jj = int(j) - n_harmonics
            K[jj] = K.get(jj, 0) + c[i, j] * np.outer(model.W[i], model.W[i])
    s = PeriodicSystem.from_harmonics(model.M, model.C, K, 1.0 / fundamental_hz)
    return reduce_modal(s, cutoff_hz).system, model


def test_testbed_long_period_repetition():
    # healthy gearbox over the 5.7 Hz period: its series has only harmonics of 182.4 Hz, so
    # the 32 sub-intervals repeat and the long-period multipliers are the 32nd powers of
    # those of the healthy period (a separate batched monodromy over 1 / 182.4 s)
    healthy, model = _testbed_system([], F_LONG, 160)  # stiffness harmonics to 912 Hz
    P = int(np.gcd.reduce(np.rint(model.mesh_frequencies_hz / F_LONG).astype(int)))
    assert P == 32
    rep = sub_interval_labels(healthy, P)
    assert rep.distinct.tolist() == [0] and rep.difference < 1e-12
    r = long_period_monodromy(healthy, intervals=P, rtol=1e-9)
    assert r.success and r.error_estimate <= 1e-8, r.message
    short, _ = _testbed_system([], P * F_LONG, 5)  # the same harmonics, short period
    mu_s = np.asarray(monodromy(short, method="batched", rtol=1e-11, atol=1e-13).multipliers)
    mu = np.asarray(r.result.multipliers)
    ok = np.isfinite(mu)
    big = np.argsort(-np.abs(mu_s))[:ok.sum()]  # the long period's determined ones
    assert _matched(mu[ok], mu_s[big] ** P) < 1e-8
    assert _matched(mu[ok], mu_s[big] ** (P - 1)) > 1e-3  # a period count off by one
    # the faulted gearbox's truncated series does not repeat (the crack's Gibbs tails)
    faulted, _ = _testbed_system([dict(gear="gear1", type="crack", tooth=0, depth=1e-3)],
                                 F_LONG, 160)
    rep = sub_interval_labels(faulted, P)
    assert rep.distinct.size == P and rep.separation > 1e-6
