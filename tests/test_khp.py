"""Koopman-Hill projection (floquet.khp) against closed forms and the exact monodromy.

* damped Mathieu: an independent solve_ivp monodromy, and the exponent shift by -zeta
  (x = exp(-zeta t) y turns it into the undamped equation with a - zeta^2);
* Meissner: the closed-form monodromy (product of the two pieces' transfer matrices);
* an 8-DOF chain with a rectangular mesh stiffness: floquet.monodromy's exact piecewise
  exponentials;
* the truncation error estimate bounds the true error, the error falls with H at the
  expected rates, and a too small H is reported as not converged.
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.special import mathieu_a, mathieu_b

from floquet import PeriodicSystem, analyze, hill, hill_operator, khp, monodromy
from floquet._propagate import ScaledState
from floquet.hill import match_exponents
from floquet.khp import hill_real_form, koopman_hill, scaled_harmonics
from validation.suite.cases.v5_classical import meissner_trace


def mathieu(a, q, zeta=0.0):
    """x'' + 2 zeta x' + (a - 2 q cos 2t) x = 0 (period pi)."""
    return PeriodicSystem.from_harmonics([[1.0]], [[2 * zeta]], {0: [[a]], 1: [[-q]]}, np.pi)


def mathieu_reference(a, q, zeta):
    """Monodromy of the damped Mathieu equation by a tight DOP853 run."""

    def rhs(t, y):
        Y = y.reshape(2, 2)
        A = np.array([[0.0, 1.0], [-(a - 2 * q * np.cos(2 * t)), -2 * zeta]])
        return (A @ Y).ravel()

    sol = solve_ivp(rhs, (0, np.pi), np.eye(2).ravel(), method="DOP853", rtol=1e-13,
                    atol=1e-14)
    return sol.y[:, -1].reshape(2, 2)


def transfer(k, d):
    s = np.sqrt(k)
    th = s * d
    return np.array([[np.cos(th), np.sin(th) / s], [-s * np.sin(th), np.cos(th)]])


def meissner(k1, k2, d1, d2):
    return PeriodicSystem.piecewise([[1.0]], [[0.0]], [[[k1]], [[k2]]], [d1, d2])


def chain(n=8, dk=0.8):
    """n masses in a fixed-fixed chain, light Rayleigh damping, and a rectangular wave of
    the first spring's stiffness (1 + dk for 1 s, 1 for 1.5 s)."""
    K = 2 * np.eye(n) - np.eye(n, k=1) - np.eye(n, k=-1)
    C = 0.02 * K + 0.01 * np.eye(n)
    K2 = K.copy()
    K2[:2, :2] += dk * np.array([[1.0, -1.0], [-1.0, 1.0]])
    return PeriodicSystem.piecewise(np.eye(n), C, [K2, K], [1.0, 1.5])


def mult_error(a, b):
    ia, ib = match_exponents(np.asarray(a), np.asarray(b))
    return float(np.abs(np.asarray(a)[ia] - np.asarray(b)[ib]).max())


@pytest.mark.parametrize("a,q,zeta", [(1.0, 0.8, 0.05), (1.0, 0.8, 0.4), (4.2, 1.5, 0.02)])
def test_damped_mathieu_against_independent_monodromy(a, q, zeta):
    P = mathieu_reference(a, q, zeta)
    res = koopman_hill(mathieu(a, q, zeta), harmonics=20)
    assert res.method == "khp"
    assert res.success, res.message
    np.testing.assert_allclose(res.monodromy, P, atol=1e-10)
    assert mult_error(res.multipliers, np.linalg.eigvals(P)) < 1e-10
    # the error estimate bounds the true error
    assert mult_error(res.multipliers, np.linalg.eigvals(P)) <= res.error_estimate + 1e-12


def test_damped_mathieu_shift():
    a, q, z = 1.0, 0.8, 0.1
    und = koopman_hill(mathieu(a - z * z, q), harmonics=20)
    dmp = koopman_hill(mathieu(a, q, z), harmonics=20)
    assert und.success and dmp.success
    # inside the first tongue: real multipliers, the growth rates shift by -zeta
    np.testing.assert_allclose(np.sort(dmp.exponents.real), np.sort(und.exponents.real) - z,
                               atol=1e-10)
    assert mult_error(dmp.multipliers, und.multipliers * np.exp(-z * np.pi)) < 1e-10


def test_mathieu_tongue_is_unstable():
    q = 1.0
    inside = 0.5 * (mathieu_b(1, q) + mathieu_a(1, q))
    assert not koopman_hill(mathieu(inside, q), harmonics=20).stable
    assert koopman_hill(mathieu(mathieu_b(1, q) - 0.05, q), harmonics=20).stable


def test_mathieu_exponential_convergence():
    P = mathieu_reference(3.0, 3.0, 0.1)
    errs = [mult_error(koopman_hill(mathieu(3.0, 3.0, 0.1), harmonics=H).multipliers,
                       np.linalg.eigvals(P)) for H in (2, 3, 4, 6)]
    assert errs[0] > 10 * errs[1] > 100 * errs[2]
    assert errs[3] < 1e-11


@pytest.mark.parametrize("k1,k2,d1,d2", [(1.0, 2.5, 1.0, 1.0), (3.2, 1.4, np.pi, np.pi),
                                         (1.0, 2.5, 1.2, 0.9)])
def test_meissner_closed_form_and_rates(k1, k2, d1, d2):
    P = transfer(k2, d2) @ transfer(k1, d1)
    mu = np.linalg.eigvals(P)
    Hs = np.array([16, 32, 64])
    res = [koopman_hill(meissner(k1, k2, d1, d2), harmonics=int(H)) for H in Hs]
    e_phi = np.array([np.abs(r.monodromy - P).max() for r in res])
    e_mu = np.array([mult_error(r.multipliers, mu) for r in res])
    assert np.all(np.diff(e_phi) < 0) and np.all(np.diff(e_mu) < 0)
    # a jump in k: the projected monodromy converges like 1/H, the multipliers of the
    # stepped projection like 1/H^3 (as Hill's eigenvalues)
    p_phi = -np.polyfit(np.log(Hs), np.log(e_phi), 1)[0]
    p_mu = -np.polyfit(np.log(Hs), np.log(e_mu), 1)[0]
    assert 0.8 < p_phi < 1.3, p_phi
    assert 2.5 < p_mu < 3.5, p_mu
    # the estimates bound the errors, and not by orders of magnitude (algebraic regime)
    for r, e, ep in zip(res, e_mu, e_phi, strict=True):
        assert e <= r.error_estimate <= 30 * e
        assert ep <= r.monodromy_error_estimate <= 3 * ep
        assert not r.success  # 1e-7 .. 1e-5 is above the default tol 1e-8


def test_single_interval_formula():
    """steps="single": C expm(Hill T) W, the published one-interval projection; multipliers
    ~1/H^2 for a jump (slower than the stepped projection), the estimate still bounds them
    where the convergence is regular."""
    P = transfer(1.4, np.pi) @ transfer(3.2, np.pi)
    mu = np.linalg.eigvals(P)
    errs = []
    for H in (16, 32, 64):
        r = koopman_hill(meissner(3.2, 1.4, np.pi, np.pi), harmonics=H, steps="single")
        errs.append(mult_error(r.multipliers, mu))
        assert errs[-1] <= r.error_estimate
        stepped = koopman_hill(meissner(3.2, 1.4, np.pi, np.pi), harmonics=H)
        assert mult_error(stepped.multipliers, mu) < errs[-1]
    p = -np.polyfit(np.log([16, 32, 64]), np.log(errs), 1)[0]
    assert 1.6 < p < 2.6, p
    with pytest.raises(ValueError):
        koopman_hill(meissner(3.2, 1.4, np.pi, np.pi), harmonics=4, steps="many")


def test_chain_against_exact_piecewise_monodromy():
    s = chain()
    ref = monodromy(s)
    assert ref.integration["method"] == "expm"
    errs, ests = [], []
    for H in (4, 8, 16):
        r = koopman_hill(s, harmonics=H, tol=1e-2)
        assert r.monodromy.shape == (16, 16)
        errs.append(mult_error(r.multipliers, ref.multipliers))
        ests.append(r.error_estimate)
        assert r.success, r.message
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 1e-4
    assert all(e <= est for e, est in zip(errs, ests, strict=True))
    # the exponents unfold on the mean system as the monodromy's do
    ia, ib = match_exponents(r.exponents, ref.exponents)
    np.testing.assert_allclose(r.exponents[ia], ref.exponents[ib], atol=1e-3)


def test_negative_control_too_few_harmonics():
    s = meissner(1.0, 2.5, 1.2, 0.9)
    r = koopman_hill(s, harmonics=2, tol=1e-8)
    assert not r.success
    assert not r.converged
    assert r.error_estimate > 1e-8
    assert "above tol" in r.message
    # no estimate requested: never reported as a success
    r2 = koopman_hill(mathieu(1.0, 0.8, 0.05), harmonics=20, estimate=False)
    assert not r2.success and np.isnan(r2.error_estimate)


def test_auto_reaches_tolerance():
    a, q, z = 1.0, 0.8, 0.05
    P = mathieu_reference(a, q, z)
    r = koopman_hill(mathieu(a, q, z), harmonics="auto", tol=1e-10)
    assert r.success, r.message
    assert r.error_estimate <= 1e-10
    assert mult_error(r.multipliers, np.linalg.eigvals(P)) <= 1e-10
    capped = koopman_hill(meissner(1.0, 2.5, 1.2, 0.9), harmonics="auto", tol=1e-12,
                          max_harmonics=16)
    assert not capped.success and capped.harmonics == 16


def test_real_form_has_the_hill_spectrum():
    """The real form is similar to the complex Hill matrix (same eigenvalues)."""
    s = mathieu(1.3, 0.7, 0.05)
    H = 5
    B = hill_real_form(scaled_harmonics(ScaledState(s), 2 * H), H, s.omega)
    A = hill_operator(s, H).matrix()
    assert mult_error(np.linalg.eigvals(B), np.linalg.eigvals(A)) < 1e-10


def test_rigid_body_deflated():
    n = 4
    K = 2 * np.eye(n) - np.eye(n, k=1) - np.eye(n, k=-1)
    K[0, 0] = K[-1, -1] = 1.0  # free-free: one rigid translation
    K2 = K.copy()
    K2[:2, :2] += 0.5 * np.array([[1.0, -1.0], [-1.0, 1.0]])
    s = PeriodicSystem.piecewise(np.eye(n), 0.01 * K, [K2, K], [1.0, 1.0])
    r = koopman_hill(s, harmonics=16, tol=1e-2)
    assert r.rigid_body == 1
    assert r.exponents.size == 2 * (n - 1)
    ref = monodromy(s)
    assert mult_error(r.multipliers, ref.multipliers) < r.error_estimate


def test_input_errors():
    s = mathieu(1.0, 0.5)
    with pytest.raises(TypeError):
        koopman_hill("not a system")
    with pytest.raises(ValueError):
        koopman_hill(s, harmonics=-1)
    with pytest.raises(ValueError):
        koopman_hill(s, harmonics="many")
    with pytest.raises(ValueError):
        koopman_hill(s, tol=0.0)
    with pytest.raises(ValueError):
        koopman_hill(s, rigid_body="drop")


def test_harmonic_multi_dof_against_monodromy():
    """A 3-DOF chain with a two-harmonic mesh stiffness (finitely many harmonics: the
    geometric regime of the estimate), against a tight batched monodromy."""
    n = 3
    K0 = 2 * np.eye(n) - np.eye(n, k=1) - np.eye(n, k=-1)
    v = np.zeros((n, n))
    v[:2, :2] = [[1.0, -1.0], [-1.0, 1.0]]
    s = PeriodicSystem.from_harmonics(np.diag([1.0, 2.0, 1.5]), 0.02 * K0,
                                      {0: K0, 1: 0.3 * v, 2: 0.1j * v}, 2.0)
    ref = monodromy(s, rtol=1e-13, atol=1e-15)
    for H in (2, 4, 6, 8, 12):
        r = koopman_hill(s, harmonics=H, tol=1e-9)
        err = mult_error(r.multipliers, ref.multipliers)
        assert err <= max(r.error_estimate, 1e-11), (H, err, r.error_estimate)
        assert r.success == (H >= 6)
        if H == 8:
            assert r.error_regime == "geometric"
    assert err < 1e-10
    np.testing.assert_allclose(r.monodromy, ref.monodromy, atol=1e-9)


@pytest.mark.parametrize("a,b", [(1.0, 0.3), (2.3, 0.9), (4.1, 1.5), (0.8, 0.5)])
def test_v5_meissner_trace(a, b):
    """V5's closed-form Meissner trace (stiffness a + b, then a - b, pi each)."""
    s = PeriodicSystem.piecewise(np.eye(1), np.zeros((1, 1)),
                                 [np.array([[a + b]]), np.array([[a - b]])], [np.pi, np.pi])
    r = koopman_hill(s, harmonics=64, tol=1e-4)
    assert r.success, r.message
    tr = float(np.sum(r.multipliers).real)
    # the trace is the sum of two multipliers: at most twice their error
    assert abs(tr - meissner_trace(a, b)) <= 2 * r.error_estimate


@pytest.mark.parametrize("q", [0.5, 1.0, 2.0])
def test_v5_mathieu_tongues(q):
    """V5's classification: 1e-3 (1 + q) outside the first two tongues stable, their centres
    unstable (scipy's mathieu_a / mathieu_b)."""
    eps = 1e-3
    for order in (1, 2):
        lo, hi = mathieu_b(order, q), mathieu_a(order, q)
        for a, stable in ((0.5 * (lo + hi), False), (lo - eps * (1 + q), True),
                          (hi + eps * (1 + q), True)):
            r = koopman_hill(mathieu(a, q), harmonics="auto", tol=1e-10)
            assert r.success, r.message
            assert (np.abs(r.multipliers).max() <= 1 + 1e-7) == stable, (q, order, a)


def test_centroid_unfolding_gives_the_hill_basis():
    """The default unfolding (Hill's eigenvector-centred criterion on the Floquet solutions
    sampled at the stepped projection's nodes) gives Hill's basis exponents."""
    rng = np.random.default_rng(3)
    n = 5
    X = rng.standard_normal((n, n))
    M = np.diag(rng.uniform(0.5, 2.0, n))
    K0 = 400.0 * (X @ X.T / n + np.eye(n))
    g1, g2 = rng.standard_normal(n), rng.standard_normal(n)
    K3 = 20.0 * np.outer(g1, g1) * (0.5 - 0.3j)
    K5 = 15.0 * np.outer(g2, g2) * (0.2 + 0.4j)
    s = PeriodicSystem.from_harmonics(M, 0.001 * K0 + 0.05 * M,
                                      {0: K0, 3: K3, 5: K5}, 2 * np.pi / 3.0)
    h = hill(s, harmonics=30)
    assert h.success, h.message
    r = koopman_hill(s, harmonics=24, tol=1e-8)
    assert r.success, r.message
    assert np.abs(r.centroids).max() < 0.5
    assert mult_error(r.exponents, h.unfolded_exponents) < 1e-6 * np.abs(h.exponents).max()
    assert mult_error(r.multipliers, h.multipliers) < 1e-8


def test_dense_size_limit(monkeypatch):
    s = chain()
    with pytest.raises(ValueError, match="MAX_SIZE"):
        koopman_hill(s, harmonics=400)
    monkeypatch.setattr(khp, "MAX_SIZE", 200)
    r = koopman_hill(meissner(1.0, 2.5, 1.0, 1.0), harmonics="auto", tol=1e-15,
                     max_harmonics=10**6)
    assert not r.success and r.hill_size <= 200


def test_analyze_takes_khp_for_tiny_harmonic_systems():
    """floquet.analyze routes systems given by harmonics with at most KHP_MAX_DOF DOF by the
    projection (measured cheaper there); piecewise and larger systems keep the monodromy."""
    a, q, z = 1.0, 0.8, 0.05
    res = analyze(mathieu(a, q, z))
    assert res.route == "khp" and res.method == "khp" and res.success, res.message
    assert res.error_estimate <= 1e-8
    P = mathieu_reference(a, q, z)
    assert mult_error(res.multipliers, np.linalg.eigvals(P)) < 1e-10
    assert analyze(meissner(1.0, 2.5, 1.2, 0.9)).route == "monodromy"
    assert analyze(chain(3)).route == "monodromy"
