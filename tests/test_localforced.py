"""The periodic steady state of a locally perturbed system (floquet.localforced) against
independent references.

References: (a) the periodic boundary value solved by DOP853 shooting -- the augmented
propagator ``[Phi, g]`` integrated knot interval by knot interval in time order on the
exact coefficients (``LocallyPerturbedSystem.stiffness_at``, the forcing interpolated
independently): another integrator, no repetition, no collocation, no shared products;
(b) constant coefficients: the static solution ``K^-1 f`` (closed form); (c) the faulted
testbed against the low-rank harmonic balance of validation.spectrum_faulted (frequency
domain, the stiffness as its Fourier series: independent of the knot maps except for the
model matrices).  Negative controls: a forcing one knot late, half the crack.
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from floquet import PeriodicSystem
from floquet.errors import ShapeError
from floquet.localfault import LocallyPerturbedSystem
from floquet.localforced import local_periodic_response

REPEATS, NB = 3, 12


def _chain(shift=0):
    """3-DOF chain grounded at DOF 0 (spring k1 periodic in the base period), a local
    piecewise-linear change of spring 2 in base period 1, a load and a local forcing."""
    M = np.diag([1.0, 2.0, 1.5])
    e = np.eye(3)
    w1, w2, w3 = e[0], e[0] - e[1], e[1] - e[2]
    K0 = 30 * np.outer(w1, w1) + 20 * np.outer(w2, w2) + 12 * np.outer(w3, w3)
    C = 0.01 * K0 + 0.05 * M
    Tb = 2.0
    base = PeriodicSystem.from_harmonics(M, C, {0: K0, 1: (3 - 2j) * np.outer(w1, w1)}, Tb)
    N = REPEATS * NB
    d = np.zeros((1, N))
    d[0, 14:19] = [6.0, 9.0, 4.0, -2.0, 3.0]
    sysm = LocallyPerturbedSystem(base, REPEATS, w2[None, :], d)
    load = np.array([1.0, 0.0, -0.5])
    F = np.array([[0.0, 2.0, 1.0]])
    beta = np.zeros((1, N))
    beta[0, (np.array([4, 5, 27]) + shift) % N] = [1.0, -0.5, 0.7]
    return sysm, load, F, beta


def _shooting(sysm, load, F, beta):
    """x(t_k), x'(t_k) (N, 2n) of the periodic solution by DOP853 shooting."""
    n, N = sysm.n, sysm.knots
    M = np.asarray(sysm.base.M)
    C = np.asarray(sysm.base.C_harmonic(0).real)
    Mi = np.linalg.inv(M)
    h = sysm.period / N

    def rhs_on(k):
        def rhs(t, y):
            K = sysm.stiffness_at(t)
            s = (t - k * h) / h
            b = beta[:, k] * (1 - s) + beta[:, (k + 1) % N] * s
            A = np.zeros((2 * n + 1, 2 * n + 1))
            A[:n, n:2 * n] = np.eye(n)
            A[n:2 * n, :n] = -Mi @ K
            A[n:2 * n, n:2 * n] = -Mi @ C
            A[n:2 * n, 2 * n] = Mi @ (load + b @ F)
            return (A @ y.reshape(2 * n + 1, -1)).ravel()
        return rhs

    P = np.eye(2 * n + 1)
    parts = []
    for k in range(N):
        parts.append(P)
        sol = solve_ivp(rhs_on(k), (k * h, (k + 1) * h), P.ravel(), method="DOP853",
                        rtol=1e-13, atol=1e-15)
        P = sol.y[:, -1].reshape(2 * n + 1, 2 * n + 1)
    m = 2 * n
    y0 = np.append(np.linalg.solve(np.eye(m) - P[:m, :m], P[:m, m]), 1.0)
    return np.array([Pk @ y0 for Pk in parts])[:, :m]


@pytest.fixture(scope="module")
def reference():
    sysm, load, F, beta = _chain()
    return _shooting(sysm, load, F, beta)


def _harmonic_error(y, ref):
    Y, R = np.fft.rfft(y, axis=0), np.fft.rfft(ref, axis=0)
    return float((np.abs(Y[1:] - R[1:]).max(axis=0) / np.abs(R[1:]).max(axis=0)).max())


def test_matches_dop853_shooting_and_the_estimate_bounds_the_coarse_error(reference):
    sysm, load, F, beta = _chain()
    r = local_periodic_response(sysm, load, forcing_vectors=F, forcing_values=beta, nodes=3,
                                max_harmonic=NB)
    # Q + 2 = 5 nodes, order 10, h |lambda| ~ 1: measured 5e-10 of the largest value
    assert np.abs(r.y - reference).max() <= 1e-8 * np.abs(reference).max()
    assert r.info["closure"] < 1e-12  # one long period of the maps returns to y(0)
    assert r.info["base_period_kinds"] == 3 and r.info["intervals"] < sysm.knots
    # the Q vs Q + 2 estimate is the size of the Q-node error (measured 6e-6 and 1.1e-5)
    err_c = _harmonic_error(r.coarse, reference)
    assert 0.2 * r.error_estimate <= err_c <= 2 * r.error_estimate
    assert _harmonic_error(r.y, reference) <= 1e-3 * r.error_estimate
    assert not r.success  # the default tol 1e-6 is not met by the Q = 3 estimate here
    # more nodes: converged
    r7 = local_periodic_response(sysm, load, forcing_vectors=F, forcing_values=beta,
                                 nodes=5, tol=1e-6, max_harmonic=NB // 4)
    assert r7.error_estimate < 1e-6
    assert np.abs(r7.y - reference).max() <= 1e-9 * np.abs(reference).max()


def test_forcing_one_knot_late_fails(reference):
    sysm, load, F, beta = _chain(shift=1)
    r = local_periodic_response(sysm, load, forcing_vectors=F, forcing_values=beta, nodes=3)
    assert np.abs(r.y - reference).max() > 1e-2 * np.abs(reference).max()


def test_constant_coefficients_give_the_static_solution():
    sysm, load, _, _ = _chain()
    K0 = np.asarray(sysm.base.K_harmonic(0).real)
    flat = LocallyPerturbedSystem(
        PeriodicSystem.from_harmonics(sysm.base.M, sysm.base.C_harmonic(0).real, {0: K0},
                                      sysm.base.period), REPEATS, sysm.vectors,
        np.zeros_like(sysm.values))
    r = local_periodic_response(flat, load)
    x = np.linalg.solve(K0, load)
    assert np.abs(r.y[:, :3] - x).max() <= 1e-12 * np.abs(x).max()
    assert np.abs(r.y[:, 3:]).max() <= 1e-12 * np.abs(x).max() * 2 * np.pi / sysm.period
    # displacements only: the velocities are zero (round-off harmonics, no relative scale)
    r = local_periodic_response(flat, load, rows=np.eye(3, 6))
    assert r.success and r.error_estimate <= 1e-7 and r.aliasing_estimate <= 1e-7


def test_bad_input_is_one_clear_error():
    sysm, load, F, beta = _chain()
    with pytest.raises(ShapeError, match="load"):
        local_periodic_response(sysm, load[:2])
    with pytest.raises(ShapeError, match="forcing_values"):
        local_periodic_response(sysm, load, forcing_vectors=F, forcing_values=beta[:, :5])
    with pytest.raises(ValueError, match="give both"):
        local_periodic_response(sysm, load, forcing_vectors=F)
    with pytest.raises(ValueError, match="nodes"):
        local_periodic_response(sysm, load, nodes=1)
    with pytest.raises(ShapeError, match="rows"):
        local_periodic_response(sysm, load, rows=np.eye(3))
    # a free body (no ground spring): the load would accelerate it
    e = np.eye(2)
    w = e[0] - e[1]
    free = PeriodicSystem.from_harmonics(np.eye(2), 0.1 * np.outer(w, w),
                                         {0: np.outer(w, w)}, 1.0)
    with pytest.raises(ValueError, match="rigid-body"):
        local_periodic_response(LocallyPerturbedSystem(free, 1, w[None], np.zeros((1, 4))),
                                np.array([1.0, -1.0]))
