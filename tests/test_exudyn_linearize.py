"""floquet.from_exudyn on a small Exudyn system against the analytic periodic system.

The system: two rotors A and B, each with a translation y and a rotation theta
(``NodeGenericODE2`` with 2 coordinates), rotor A on a bearing spring, rotor B held by a load
spring, a motor coordinate coupled to A and fixed by a ``CoordinateConstraint`` (dropped
automatically), and a mesh spring along y with k(t) = k0 (1 + e cos(w t)) and mesh damping
c(t) = c0 (1 + e_c cos(w t)), written as an ``ObjectGenericODE2`` with ``forceUserFunction``.
The mesh deflection is u = r_a thA - r_b thB + (yA - yB).
"""

import exudyn as exu
import exudyn.itemInterface as eii  # noqa: N813
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from floquet import hill
from floquet.exudyn import constrained_coordinates, from_exudyn, sample_exudyn
from floquet.system import PeriodicSystem

m_a, j_a, r_a = 2.0, 4e-3, 0.05
m_b, j_b, r_b = 5.0, 2e-2, 0.08
kb, kl, kc = 2e7, 1e4, 5e3
k0, ek = 1e7, 0.3
c0, ec = 50.0, 0.2
f_mesh = 300.0
w = 2 * np.pi * f_mesh
T = 1.0 / f_mesh
# coordinate order of the free system: [yA, thA, yB, thB]
W = np.array([1.0, r_a, -1.0, -r_b])
M_AN = np.diag([m_a, j_a, m_b, j_b])


def k_of_t(t):
    return k0 * (1 + ek * np.cos(w * t))


def c_of_t(t):
    return c0 * (1 + ec * np.cos(w * t))


def K_analytic(t):  # noqa: N802
    K = k_of_t(t) * np.outer(W, W)
    K[0, 0] += kb
    K[1, 1] += kc  # coupling to the motor, whose angle is held at 0
    K[3, 3] += kl
    return K


def C_analytic(t):  # noqa: N802
    return c_of_t(t) * np.outer(W, W)


def build(periodic_damping=True):
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    ground = mbs.AddNode(eii.NodePointGround())
    nodes = []
    for m, J in ((m_a, j_a), (m_b, j_b)):
        n = mbs.AddNode(eii.NodeGenericODE2(referenceCoordinates=[0.0, 0.0],
                                            initialCoordinates=[0.0, 0.0],
                                            initialCoordinates_t=[0.0, 0.0],
                                            numberOfODE2Coordinates=2))
        mbs.AddObject(eii.ObjectGenericODE2(nodeNumbers=[n], massMatrix=np.diag([m, J])))
        nodes.append(n)
    nm = mbs.AddNode(eii.NodeGenericODE2(referenceCoordinates=[0.0], initialCoordinates=[0.0],
                                         initialCoordinates_t=[0.0],
                                         numberOfODE2Coordinates=1))
    mbs.AddObject(eii.ObjectGenericODE2(nodeNumbers=[nm], massMatrix=np.diag([1e-3])))
    # bearing on yA, load spring on thB (constant, as GenericODE2 stiffness matrices)
    mbs.AddObject(eii.ObjectGenericODE2(nodeNumbers=nodes, massMatrix=np.zeros((4, 4)),
                                        stiffnessMatrix=np.diag([kb, 0, 0, kl])))
    # motor coupling thA - thM, motor angle constrained to 0
    mbs.AddObject(eii.ObjectGenericODE2(
        nodeNumbers=[nodes[0], nm], massMatrix=np.zeros((3, 3)),
        stiffnessMatrix=kc * np.array([[0, 0, 0], [0, 1, -1], [0, -1, 1.0]])))
    mg = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=ground, coordinate=0))
    mm = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=nm, coordinate=0))
    mbs.AddObject(eii.CoordinateConstraint(markerNumbers=[mg, mm]))

    def mesh_force(mbs, t, itemNumber, q, q_t):
        u = float(W @ np.asarray(q))
        ud = float(W @ np.asarray(q_t))
        c = c_of_t(t) if periodic_damping else c0
        return list(-W * (k_of_t(t) * u + c * ud))

    mbs.AddObject(eii.ObjectGenericODE2(nodeNumbers=nodes, massMatrix=np.zeros((4, 4)),
                                        forceUserFunction=mesh_force))
    mbs.Assemble()
    return SC, mbs


def test_constrained_motor_coordinate_detected():
    SC, mbs = build()
    assert constrained_coordinates(mbs) == [4]


@pytest.mark.parametrize("n_samples", [8, 16])
def test_sampled_matrices_match_analytic(n_samples):
    SC, mbs = build()
    s = sample_exudyn(mbs, T, n_samples=n_samples)
    assert list(s.coordinates) == [0, 1, 2, 3]
    assert list(s.dropped) == [4]
    np.testing.assert_allclose(s.times, np.arange(n_samples) * T / n_samples)
    np.testing.assert_allclose(s.M, M_AN, rtol=1e-12)
    for t, K, C in zip(s.times, s.K_samples, s.C_samples, strict=True):
        Ka = K_analytic(t)
        np.testing.assert_allclose(K, Ka, rtol=0, atol=1e-6 * np.abs(Ka).max())
        Ca = C_analytic(t)
        np.testing.assert_allclose(C, Ca, rtol=0, atol=1e-6 * np.abs(Ca).max())
    assert s.damping_is_periodic


def test_keep_and_exclude_coordinates():
    SC, mbs = build(periodic_damping=False)
    s = sample_exudyn(mbs, T, n_samples=4, coordinates=[3, 1], drop_constrained=True)
    assert list(s.coordinates) == [3, 1]
    np.testing.assert_allclose(s.K_samples[1], K_analytic(T / 4)[np.ix_([3, 1], [3, 1])],
                               rtol=1e-6)
    s2 = sample_exudyn(mbs, T, n_samples=4, exclude=[0, 2])
    assert list(s2.coordinates) == [1, 3]
    assert not s2.damping_is_periodic
    # keeping the constrained coordinate returns it as a free coordinate
    s3 = sample_exudyn(mbs, T, n_samples=2, drop_constrained=False)
    assert s3.M.shape == (5, 5)
    with pytest.raises(ValueError):
        sample_exudyn(mbs, -1.0)
    with pytest.raises(ValueError):
        sample_exudyn(mbs, T, coordinates=[7])


def test_start_time_and_settings_restored():
    SC, mbs = build()
    sim = exu.SimulationSettings()
    sim.staticSolver.loadStepStart = 0.123
    s = sample_exudyn(mbs, T, n_samples=3, simulation_settings=sim, start_time=T / 7)
    assert sim.staticSolver.loadStepStart == 0.123
    np.testing.assert_allclose(s.K_samples[0], K_analytic(T / 7), rtol=1e-6)


def _monodromy_multipliers(M, C_of_t, K_of_t, period):
    """Independent reference: fundamental matrix by RK45 over one period."""
    n = M.shape[0]
    Minv = np.linalg.inv(M)

    def rhs(t, y):
        Y = y.reshape(2 * n, 2 * n)
        A = np.block([[np.zeros((n, n)), np.eye(n)],
                      [-Minv @ K_of_t(t), -Minv @ C_of_t(t)]])
        return (A @ Y).ravel()

    sol = solve_ivp(rhs, (0.0, period), np.eye(2 * n).ravel(), method="DOP853",
                    rtol=1e-11, atol=1e-12)
    return np.linalg.eigvals(sol.y[:, -1].reshape(2 * n, 2 * n))


def test_from_exudyn_exponents_match_analytic_system():
    SC, mbs = build()
    system, s = from_exudyn(mbs, T, n_samples=32, return_samples=True)
    assert isinstance(system, PeriodicSystem)
    res = hill(system, harmonics=8)
    ref = _monodromy_multipliers(M_AN, C_analytic, K_analytic, T)
    mult = np.exp(np.asarray(res.exponents) * T)
    # every Hill multiplier has a partner among the integrated ones
    for mu in mult:
        assert np.min(np.abs(ref - mu)) < 1e-6 * max(1.0, abs(mu))


def test_from_exudyn_constant_damping_equals_from_function():
    SC, mbs = build(periodic_damping=False)
    system = from_exudyn(mbs, T, n_samples=32)
    analytic = PeriodicSystem.from_function(M_AN, c0 * np.outer(W, W), K_analytic, T,
                                            n_samples=32)
    res, res_a = hill(system, harmonics=8), hill(analytic, harmonics=8)
    np.testing.assert_allclose(np.sort(res.frequencies_hz), np.sort(res_a.frequencies_hz),
                               rtol=1e-7)
    ref = _monodromy_multipliers(M_AN, lambda t: c0 * np.outer(W, W), K_analytic, T)
    for mu in np.exp(np.asarray(res.exponents) * T):
        assert np.min(np.abs(ref - mu)) < 1e-6 * max(1.0, abs(mu))
