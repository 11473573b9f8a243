"""PeriodicSystem constructors: harmonics, FFT of samples, analytic piece coefficients, errors."""

import dataclasses

import numpy as np
import pytest
from scipy.integrate import quad

from floquet import PeriodError, PeriodicSystem, ShapeError, hill, monodromy

M2 = np.diag([1.0, 2.0])
K0 = np.array([[3.0, -1.0], [-1.0, 2.0]])
K1 = np.array([[0.3, -0.1], [-0.1, 0.2]]) * (1 - 0.5j)


def K_of_t(t, T=0.8):
    w = 2 * np.pi / T
    return K0 + 2 * (K1 * np.exp(1j * w * t)).real + 2 * (0.1 * K0 * np.exp(2j * w * t)).real


def test_from_function_samples_harmonics_agree():
    T = 0.8
    a = PeriodicSystem.from_function(M2, np.zeros((2, 2)), K_of_t, T, n_samples=16)
    t = np.arange(16) * T / 16
    b = PeriodicSystem.from_samples(M2, np.zeros((2, 2)), [K_of_t(tk) for tk in t], T)
    c = PeriodicSystem.from_harmonics(M2, np.zeros((2, 2)), {0: K0, 1: K1, 2: 0.1 * K0}, T)
    for j in range(-3, 4):
        np.testing.assert_allclose(a.K_harmonic(j), c.K_harmonic(j), atol=1e-13)
        np.testing.assert_allclose(b.K_harmonic(j), c.K_harmonic(j), atol=1e-13)
    # conjugate symmetry was completed from j >= 0
    np.testing.assert_allclose(c.K_harmonic(-1), K1.conj())
    for tt in (0.0, 0.13, 0.77):
        np.testing.assert_allclose(c.K_at(tt), K_of_t(tt), atol=1e-13)
        np.testing.assert_allclose(a.K_at(tt), K_of_t(tt), atol=1e-13)
    assert a.source == "function" and a.K_function is not None
    assert c.max_harmonic == 2


def test_piecewise_analytic_fourier_coefficients():
    Ka, Kb, Kc = np.eye(2) * 2, np.eye(2) * 5, np.array([[3.0, 1.0], [1.0, 4.0]])
    d = [0.2, 0.5, 0.3]
    s = PeriodicSystem.piecewise(M2, [np.eye(2) * 0.1, np.eye(2) * 0.2, np.eye(2) * 0.3],
                                 [Ka, Kb, Kc], d)
    assert s.period == pytest.approx(1.0)
    w = s.omega
    for j in (0, 1, -2, 7):
        for r, c in ((0, 0), (0, 1)):
            def re(t, j=j, r=r, c=c):
                return (s.K_at(t)[r, c] * np.exp(-1j * j * w * t)).real

            def im(t, j=j, r=r, c=c):
                return (s.K_at(t)[r, c] * np.exp(-1j * j * w * t)).imag

            pts = [0.2, 0.7]
            ref = (quad(re, 0, 1, points=pts)[0] + 1j * quad(im, 0, 1, points=pts)[0])
            assert s.K_harmonic(j)[r, c] == pytest.approx(ref, abs=1e-10)
    np.testing.assert_allclose(s.C_harmonic(0), np.eye(2) * (0.02 + 0.1 + 0.09))
    assert s.max_harmonic is None
    np.testing.assert_allclose(s.breakpoints, [0, 0.2, 0.7, 1.0])


def test_periodic_damping_constructors():
    """C may be periodic too: harmonics dict, samples, callable, per piece."""
    T = 1.0
    Ch = {0: 0.1 * np.eye(2), 1: 0.02 * np.eye(2)}
    a = PeriodicSystem.from_harmonics(M2, Ch, {0: K0, 1: K1}, T)
    np.testing.assert_allclose(a.C_at(0.0), 0.14 * np.eye(2), atol=1e-14)
    b = PeriodicSystem.from_function(M2, lambda t: (0.1 + 0.04 * np.cos(2 * np.pi * t)) * np.eye(2),
                                     lambda t: K0 + 2 * (K1 * np.exp(2j * np.pi * t)).real, T)
    np.testing.assert_allclose(b.C_harmonic(1), 0.02 * np.eye(2), atol=1e-14)
    ts = np.arange(8) / 8
    c = PeriodicSystem.from_samples(M2, [(0.1 + 0.04 * np.cos(2 * np.pi * t)) * np.eye(2)
                                         for t in ts],
                                    [K0 + 2 * (K1 * np.exp(2j * np.pi * t)).real for t in ts], T)
    np.testing.assert_allclose(c.C_harmonic(1), 0.02 * np.eye(2), atol=1e-14)
    # Hill and monodromy see the periodic damping the same way (Liouville: sum = -mean tr)
    for s in (a, b, c):
        r = hill(s, 20)
        mean_trace = -np.trace(np.linalg.solve(M2, 0.1 * np.eye(2)))
        assert r.exponents.sum().real == pytest.approx(mean_trace, rel=1e-9)
        mo = monodromy(s, unfold=r)
        d = np.abs(mo.exponents[:, None] - r.exponents[None, :]).min(axis=1)
        assert d.max() < 1e-8


def test_frozen_and_read_only():
    s = PeriodicSystem.from_harmonics(M2, np.zeros((2, 2)), {0: K0}, 1.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.period = 2.0
    with pytest.raises(ValueError):
        s.M[0, 0] = 5.0
    with pytest.raises(TypeError):
        s.K_harmonics[3] = K0
    s2 = s.with_period(0.5)
    assert s2.period == 0.5 and s.period == 1.0


@pytest.mark.parametrize(
    "call,arg",
    [
        (lambda: PeriodicSystem.from_harmonics(np.ones((2, 3)), 0, {0: K0}, 1.0), "M"),
        (lambda: PeriodicSystem.from_harmonics(-M2, np.zeros((2, 2)), {0: K0}, 1.0), "M"),
        (lambda: PeriodicSystem.from_harmonics(M2, np.zeros((3, 3)), {0: K0}, 1.0), "C"),
        (lambda: PeriodicSystem.from_harmonics(M2, np.zeros((2, 2)), {0: np.eye(3)}, 1.0),
         "K_harmonics[0]"),
        (lambda: PeriodicSystem.from_harmonics(M2, np.zeros((2, 2)), {0: K0, 1: K1, -1: K1},
                                               1.0), "K_harmonics"),
        (lambda: PeriodicSystem.from_harmonics(M2, np.zeros((2, 2)), {0.5: K0}, 1.0),
         "K_harmonics"),
        (lambda: PeriodicSystem.from_harmonics(M2, np.zeros((2, 2)), {}, 1.0), "K_harmonics"),
        (lambda: PeriodicSystem.from_harmonics(M2, np.zeros((2, 2)), {0: K0 * np.nan}, 1.0),
         "K_harmonics[0]"),
        (lambda: PeriodicSystem.from_samples(M2, np.zeros((2, 2)), np.zeros((4, 3, 3)), 1.0),
         "K_samples"),
        (lambda: PeriodicSystem.from_samples(M2, np.zeros((2, 2)), np.zeros((2, 2)), 1.0),
         "K_samples"),
        (lambda: PeriodicSystem.from_function(M2, np.zeros((2, 2)), K0, 1.0), "K_of_t"),
        (lambda: PeriodicSystem.from_function(M2, np.zeros((2, 2)), K_of_t, 1.0, n_samples=0),
         "n_samples"),
        (lambda: PeriodicSystem.piecewise(M2, np.zeros((2, 2)), [K0, K0], [1.0]), "durations"),
        (lambda: PeriodicSystem.piecewise(M2, np.zeros((2, 2)), [], []), "K_pieces"),
        (lambda: PeriodicSystem.piecewise(M2, [np.eye(2)] * 3, [K0, K0], [1.0, 1.0]), "C"),
        (lambda: PeriodicSystem.piecewise(M2, np.zeros((2, 2)), [K0], [1.0], forcing=[1.0]),
         "forcing"),
    ],
)
def test_shape_errors_name_the_argument(call, arg):
    with pytest.raises(ShapeError) as exc:
        call()
    assert exc.value.argument == arg
    assert str(exc.value).startswith(arg)


@pytest.mark.parametrize("period", [0.0, -1.0, np.inf, np.nan, "x"])
def test_period_errors(period):
    with pytest.raises(PeriodError, match="period"):
        PeriodicSystem.from_harmonics(M2, np.zeros((2, 2)), {0: K0}, period)
    with pytest.raises(PeriodError, match="durations"):
        PeriodicSystem.piecewise(M2, np.zeros((2, 2)), [K0, K0], [1.0, period])


def test_bad_solver_arguments():
    s = PeriodicSystem.from_harmonics(M2, np.zeros((2, 2)), {0: K0, 1: K1}, 1.0)
    with pytest.raises(ValueError, match="harmonics"):
        hill(s, -1)
    with pytest.raises(ValueError, match="harmonics"):
        hill(s, "many")
    with pytest.raises(ValueError, match="method"):
        hill(s, 2, method="qr")
    with pytest.raises(ValueError, match="method"):
        monodromy(s, method="euler")
    with pytest.raises(ValueError, match="method"):
        monodromy(s, method="expm")  # not piecewise
    with pytest.raises(TypeError, match="system"):
        hill("not a system")


def test_auto_reports_non_convergence():
    """A rectangular wave converges algebraically: 1e-12 is not reached by H = 12."""
    s = PeriodicSystem.piecewise([[1.0]], [[0.0]], [[[1.0]], [[2.5]]], [1.2, 0.9])
    res = hill(s, "auto", tol=1e-12, max_harmonics=12)
    assert not res.success and res.converged is False
    assert "not converged" in res.message
    assert [c["harmonics"] for c in res.convergence][-1] == 12
    ok = hill(s, "auto", tol=1e-4, max_harmonics=40)
    assert ok.success and ok.converged, ok.message
    fixed = hill(s, 10)
    assert fixed.converged is None


def test_sparse_shift_invert_matches_dense():
    rng = np.random.default_rng(3)
    n = 4
    X = rng.standard_normal((n, n))
    Kb = 40 * (X @ X.T / n + np.eye(n))
    Kv = 3 * np.diag(rng.uniform(0.5, 1, n))
    s = PeriodicSystem.from_harmonics(np.eye(n), 0.02 * np.eye(n), {0: Kb, 1: Kv, 2: 0.5 * Kv},
                                      1.0)
    dense = hill(s, 15, method="dense")
    sparse = hill(s, 15, method="sparse")
    assert dense.success and sparse.success, sparse.message
    d = np.abs(sparse.exponents[:, None] - dense.exponents[None, :]).min(axis=1)
    assert sparse.exponents.shape == dense.exponents.shape and d.max() < 1e-9
    # around a chosen frequency: only the basis exponents found there
    f = dense.positive_frequencies_hz[1]
    part = hill(s, 15, method="sparse", around_hz=[f], k=8)
    assert part.partial
    assert np.min(np.abs(part.frequencies_hz - f)) < 1e-9
