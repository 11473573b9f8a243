"""The fast routes: batched monodromy, centroid unfolding, analyze, converged_hill, campbell auto.

Checked against Hill (eigenvector-centred basis) and the plain DOP853 monodromy on a small
harmonic system with a low-rank (two-"mesh") stiffness variation, like a gearbox.
"""

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from floquet import PeriodicSystem, analyze, campbell, converged_hill, hill, monodromy


def matched_error(a, b):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape
    r, c = linear_sum_assignment(np.abs(a[:, None] - b[None, :]))
    return np.abs(a[r] - b[c]).max()


@pytest.fixture(scope="module")
def system():
    rng = np.random.default_rng(3)
    n = 5
    X = rng.standard_normal((n, n))
    M = np.diag(rng.uniform(0.5, 2.0, n))
    K0 = 400.0 * (X @ X.T / n + np.eye(n))
    C = 0.02 * K0 / 20.0 + 0.05 * M
    g1, g2 = rng.standard_normal(n), rng.standard_normal(n)
    K3 = 20.0 * np.outer(g1, g1) * (0.5 - 0.3j)  # "mesh 1" on harmonic 3
    K5 = 15.0 * np.outer(g2, g2) * (0.2 + 0.4j)  # "mesh 2" on harmonic 5
    Kh = {0: K0, 3: K3, -3: K3.conj(), 5: K5, -5: K5.conj()}
    return PeriodicSystem.from_harmonics(M, C, Kh, period=2 * np.pi / 3.0)


def test_batched_monodromy_matches_dop853(system):
    ref = monodromy(system, method="DOP853", rtol=1e-12, atol=1e-14)
    fast = monodromy(system, method="batched", rtol=1e-10, atol=1e-12)
    assert fast.integration["method"] == "batched"
    assert fast.integration["rank"] == (2, 2)  # the variation is two rank-1 "meshes"
    assert matched_error(fast.multipliers, ref.multipliers) < 1e-8


def test_centroid_unfolding_gives_hill_basis(system):
    h = hill(system, harmonics=30)
    assert h.success, h.message
    mo = monodromy(system, unfold="centroid")
    assert np.abs(mo.centroids).max() < 0.5
    assert matched_error(mo.exponents, h.unfolded_exponents) < 1e-6 * np.abs(h.exponents).max()


def test_analyze_and_converged_hill(system):
    a = analyze(system)
    assert a.success and a.route == "monodromy", a.message
    assert a.error_estimate < 1e-8
    h = converged_hill(system, reference=a)
    assert h.success and h.converged, h.message
    assert matched_error(h.multipliers, a.multipliers) < 1e-8
    np.testing.assert_allclose(np.sort(h.frequencies_hz), np.sort(a.frequencies_hz),
                               rtol=1e-7)


def test_campbell_auto_matches_hill_route(system):
    f = system.fundamental_hz * np.array([0.5, 1.0, 2.0])
    c_h = campbell(system, f, harmonics=30, route="hill")
    c_a = campbell(system, f, harmonics=30, route="auto")
    c_m = campbell(system, f, harmonics=30, route="monodromy")
    assert set(c_a.routes) <= {"hill", "monodromy"} and set(c_m.routes) == {"monodromy"}
    assert c_h.success.all() and c_a.success.all() and c_m.success.all()
    for i in range(f.size):
        assert matched_error(c_m.exponents[i], c_h.exponents[i]) < 1e-6 * np.abs(
            c_h.exponents[i]).max()
        assert matched_error(c_a.exponents[i], c_h.exponents[i]) < 1e-6 * np.abs(
            c_h.exponents[i]).max()
    assert c_a.point_seconds.shape == (3,)
