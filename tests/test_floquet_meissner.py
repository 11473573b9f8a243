"""Meissner equation (rectangular stiffness) against its closed-form monodromy, and the
convergence rates of Hill's method in the number of harmonics H.

x'' + k(t) x = 0 with k = k1 for a time d1 and k = k2 for d2.  Each piece transfers
(x, x') by [[cos th, sin th / s], [-s sin th, cos th]] (s = sqrt k, th = s d), so the
monodromy is P2 P1 with trace 2 cos th1 cos th2 - (s1/s2 + s2/s1) sin th1 sin th2 and the
multipliers solve mu^2 - tr mu + 1 = 0.
"""

import numpy as np
import pytest

from floquet import PeriodicSystem, hill, monodromy


def transfer(k, d):
    s = np.sqrt(k)
    th = s * d
    return np.array([[np.cos(th), np.sin(th) / s], [-s * np.sin(th), np.cos(th)]])


def closed_form(k1, k2, d1, d2):
    P = transfer(k2, d2) @ transfer(k1, d1)
    s1, s2 = np.sqrt(k1), np.sqrt(k2)
    tr = 2 * np.cos(s1 * d1) * np.cos(s2 * d2) - (s1 / s2 + s2 / s1) * np.sin(s1 * d1) * np.sin(
        s2 * d2
    )
    return P, tr, np.roots([1.0, -tr, 1.0])


def meissner(k1, k2, d1, d2):
    return PeriodicSystem.piecewise([[1.0]], [[0.0]], [[[k1]], [[k2]]], [d1, d2])


def set_distance(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return max(np.abs(a[:, None] - b[None, :]).min(axis=1).max(),
               np.abs(b[:, None] - a[None, :]).min(axis=1).max())


@pytest.mark.parametrize(
    "k1,k2,d1,d2",
    [(1.0, 2.5, 1.2, 0.9), (0.3, 1.7, 2.0, 1.0), (4.0, 0.5, 0.7, 1.9), (1.0, 1.4, 1.5, 1.5)],
)
def test_monodromy_matches_closed_form(k1, k2, d1, d2):
    P, tr, mu = closed_form(k1, k2, d1, d2)
    res = monodromy(meissner(k1, k2, d1, d2))
    assert res.integration["method"] == "expm"
    np.testing.assert_allclose(res.monodromy, P, atol=1e-12)
    assert set_distance(res.multipliers, mu) < 1e-12
    assert res.stable == bool(abs(tr) <= 2)


@pytest.mark.parametrize(
    "k1,k2,d1,d2",
    [(1.0, 2.5, 1.2, 0.9), (0.3, 1.7, 2.0, 1.0), (4.0, 0.5, 0.7, 1.9)],
)
def test_hill_matches_closed_form(k1, k2, d1, d2):
    _, tr, mu = closed_form(k1, k2, d1, d2)
    res = hill(meissner(k1, k2, d1, d2), harmonics=80)
    assert res.success, res.message
    assert res.stable == bool(abs(tr) <= 2)
    # algebraic convergence: H = 80 is good to ~1e-6 here
    assert set_distance(res.multipliers, mu) < 1e-5
    # the trace of the monodromy is the sum of the multipliers (invariant of the basis choice)
    assert np.sum(res.multipliers).real == pytest.approx(tr, abs=1e-5)


def test_rate_algebraic_for_rectangular_wave():
    """Exponent error of Hill for a jump in k(t) decays like H^-3.

    Theory: the Hill truncation is a Galerkin method on Fourier modes, so the eigenvalue error
    is the product of the best-approximation errors of the right and left Floquet modes.  With a
    jump in k, x'' jumps: x' has a kink, its Fourier coefficients fall like j^-2 and the L2 tail
    beyond H like H^-3/2; the same holds for the adjoint mode, giving H^-3.
    """
    k1, k2, d1, d2 = 1.0, 2.5, 1.2, 0.9
    _, _, mu = closed_form(k1, k2, d1, d2)
    exact = np.abs(np.angle(mu)).max() / (d1 + d2)  # |Im| of the folded exponent
    Hs = np.array([8, 12, 16, 24, 32, 48, 64])
    err = []
    for H in Hs:
        res = hill(meissner(k1, k2, d1, d2), harmonics=int(H), strategy="strip")
        assert res.success, res.message
        err.append(abs(np.abs(res.exponents.imag).max() - exact))
    slope, _ = np.polyfit(np.log(Hs), np.log(err), 1)
    assert -3.3 < slope < -2.7, slope
    # exponential would be a straight line in (H, log err): it is not (log err is convex in H)
    lin = np.polyfit(Hs, np.log(err), 1, full=True)
    loglog = np.polyfit(np.log(Hs), np.log(err), 1, full=True)
    assert loglog[1][0] < 0.1 * lin[1][0]


@pytest.mark.parametrize("rho", [0.5, 0.7])
def test_rate_exponential_for_smooth_coefficients(rho):
    """k(t) = a + q (1 - rho^2) / (1 - 2 rho cos t + rho^2) has harmonics q rho^|j|.

    The right and left Floquet modes then have geometric Fourier tails ~ rho^H, and the Galerkin
    eigenvalue error is their product, ~ rho^(2H): log err is linear in H with slope 2 ln rho.
    Fitted as log err vs H (np.polyfit), with a log H term for the algebraic prefactor.
    """
    a, q = 3.0, 0.8

    def k(t):
        return np.array([[a + q * (1 - rho**2) / (1 - 2 * rho * np.cos(t) + rho**2)]])

    sysm = PeriodicSystem.from_function([[1.0]], [[0.0]], k, 2 * np.pi, n_samples=256)
    exact = hill(sysm, harmonics=90).frequencies_hz.max()
    Hs = np.arange(3, 30)
    err = np.array([abs(hill(sysm, harmonics=int(H)).frequencies_hz.max() - exact) for H in Hs])
    keep = err > 1e-11
    Hs, err = Hs[keep], err[keep]
    assert Hs.size >= 5
    slope, _ = np.polyfit(Hs, np.log(err), 1)
    theory = 2 * np.log(rho)
    assert slope == pytest.approx(theory, rel=0.25)
    # with the prefactor H^-p the fitted exponential rate matches the theory closely
    X = np.column_stack([np.ones_like(Hs, dtype=float), Hs, np.log(Hs)])
    coef = np.linalg.lstsq(X, np.log(err), rcond=None)[0]
    assert coef[1] == pytest.approx(theory, rel=0.1)
    # a pure power law fits much worse than the exponential
    lin = np.polyfit(Hs, np.log(err), 1, full=True)[1][0]
    loglog = np.polyfit(np.log(Hs), np.log(err), 1, full=True)[1][0]
    assert lin < 0.2 * loglog


def test_rectangular_tongue_boundary_meissner():
    """Stability flips where |trace| crosses 2; check both sides for Hill and expm."""
    k2, d1, d2 = 1.0, 1.0, 1.0
    # scan k1 and take the first crossing of |tr| = 2
    ks = np.linspace(1.0, 6.0, 1000)
    trs = np.array([closed_form(k, k2, d1, d2)[1] for k in ks])
    i = int(np.argmax(np.abs(trs) > 2))
    assert i > 0
    for k1, expect in [(ks[i - 1], True), (ks[i], False)]:
        assert monodromy(meissner(k1, k2, d1, d2)).stable is expect
        assert hill(meissner(k1, k2, d1, d2), harmonics=60).stable is expect
