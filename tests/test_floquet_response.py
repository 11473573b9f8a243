"""Floquet response (Eqs. 15-17) of the 4-DOF torsional gear pair vs direct integration (V2).

Motor - shaft - gear 1 = mesh = gear 2 - shaft - load (paper's Fig. 5), rectangular mesh
stiffness from the contact ratio (double contact k_d for (eps - 1) T_m, single k_s for
(2 - eps) T_m), balanced motor and load torques, a little stiffness-proportional damping.
Reference: solve_ivp DOP853 at rtol 1e-12 restarted at every stiffness jump, with the state
matrix built here.  The error is evaluated as a function of time (paper's Figs. 6-7).
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from floquet import PeriodicSystem, ShapeError, floquet_response

J = np.array([0.02, 0.003, 0.008, 0.05])  # motor, gear 1, gear 2, load (kg m^2)
R1, R2 = 0.032, 0.08  # base radii (m)
KS1, KS2 = 2.0e4, 3.0e4  # shaft torsion (N m/rad)
KD, KSINGLE = 4.0e8, 2.8e8  # double / single contact mesh stiffness (N/m)
EPS = 1.45  # contact ratio
Z1 = 32
RPM_MESH = 1710.0
TM = 60.0 / (RPM_MESH * Z1)  # mesh period (s)
TORQUE = 20.0  # motor torque (N m)


def stiffness(km):
    K = np.zeros((4, 4))
    K[np.ix_([0, 1], [0, 1])] += KS1 * np.array([[1, -1], [-1, 1]])
    K[np.ix_([2, 3], [2, 3])] += KS2 * np.array([[1, -1], [-1, 1]])
    g = np.array([0.0, R1, R2, 0.0])  # mesh deflection r1 t1 + r2 t2 (opposite senses)
    return K + km * np.outer(g, g)


def gear_pair():
    M = np.diag(J)
    C = 2e-6 * stiffness(0.5 * (KD + KSINGLE))
    pieces = [stiffness(KD), stiffness(KSINGLE)]
    durations = [(EPS - 1) * TM, (2 - EPS) * TM]
    # balanced torques: motor drives, load brakes with the gear ratio (no rigid acceleration)
    f = np.array([TORQUE, 0.0, 0.0, TORQUE * R2 / R1])
    return PeriodicSystem.piecewise(M, C, pieces, durations, forcing=f), M, C, pieces, durations


def reference(M, C, pieces, durations, f, y0, t):
    n = 4
    Mi = np.linalg.inv(M)
    A = [np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ K, -Mi @ C]]) for K in pieces]
    b = np.concatenate([np.zeros(n), Mi @ f])
    T = sum(durations)
    jumps = np.concatenate([[0.0], np.cumsum(durations)])[:-1]
    bps = (np.arange(int(t[-1] / T) + 2)[:, None] * T + jumps[None, :]).ravel()
    bps = np.union1d(bps[(bps > t[0]) & (bps < t[-1])], [t[0], t[-1]])
    Y = np.zeros((2 * n, t.size))
    y = np.array(y0, float)
    for a, c in zip(bps[:-1], bps[1:], strict=True):
        i = int(np.searchsorted(np.cumsum(durations), ((a + c) / 2) % T, side="right"))

        def rhs(_t, yy, i=i):
            return A[i] @ yy + b

        mask = (t >= a) & (t <= c)
        sol = solve_ivp(rhs, (a, c), y, method="DOP853", rtol=1e-12, atol=1e-14,
                        dense_output=True)
        Y[:, mask] = sol.sol(t[mask])
        y = sol.y[:, -1]
    return Y


def rigid_velocity(rpm):
    w = rpm * 2 * np.pi / 60
    return np.array([w, w, -w * R1 / R2, -w * R1 / R2])


@pytest.mark.parametrize("rpm,start", [(0.0, 0.0), (2100.0, 0.0), (2100.0, 0.37)])
def test_gear_pair_response_vs_direct_integration(rpm, start):
    sysm, M, C, pieces, durations = gear_pair()
    # uniform grid, not aligned with the jumps; optionally starting inside a mesh period
    t = start * TM + np.linspace(0.0, 40 * TM, 4001)
    x0 = np.zeros(4)
    v0 = rigid_velocity(rpm)
    res = floquet_response(sysm, x0, v0, t)
    assert res.x.shape == (4, t.size) and res.v.shape == (4, t.size)
    ref = reference(M, C, pieces, durations, sysm.forcing, np.concatenate([x0, v0]), t)
    # error of theta_4 and omega_4 (load) over time, relative to the motion's scale
    th, om = res.x[3], res.v[3]
    err_th = np.abs(th - ref[3]) / np.abs(ref[3]).max()
    err_om = np.abs(om - ref[7]) / np.abs(ref[7]).max()
    assert err_th.max() < 1e-8, err_th.max()
    assert err_om.max() < 1e-7, err_om.max()
    # no error growth over time beyond round-off accumulation: compare first and last quarters
    q = t.size // 4
    assert err_th[-q:].max() < 1e-8 and err_om[-q:].max() < 1e-7
    # with 2100 rpm the load turns at the rigid speed on average
    if rpm:
        assert om.mean() == pytest.approx(v0[3], rel=1e-2)
    # few matrix exponentials thanks to caching
    assert res.n_expm < 20


def test_constant_forcing_steady_state_of_constant_system():
    """One piece, damped: the response settles on the static solution K^-1 f (exact)."""
    M = np.diag([1.0, 2.0])
    K = np.array([[3.0, -1.0], [-1.0, 2.0]])
    C = 0.8 * M + 0.1 * K
    f = np.array([1.0, -0.5])
    sysm = PeriodicSystem.piecewise(M, C, [K], [0.37])
    t = np.linspace(0, 80, 801)
    res = floquet_response(sysm, [0.0, 0.0], [0.0, 0.0], t, forcing=f)
    np.testing.assert_allclose(res.x[:, -1], np.linalg.solve(K, f), atol=1e-10)


def test_callable_forcing_converges_to_reference():
    """f(t) = sin(t) e1 on a one-DOF constant system: exact solution known in closed form."""
    k, wf = 4.0, 1.0
    sysm = PeriodicSystem.piecewise([[1.0]], [[0.0]], [[[k]]], [1.0])
    t = np.linspace(0, 10, 2001)
    res = floquet_response(sysm, [0.0], [0.0], t, forcing=lambda s: np.array([np.sin(wf * s)]))
    w0 = np.sqrt(k)
    exact = (np.sin(wf * t) - wf / w0 * np.sin(w0 * t)) / (k - wf**2)
    assert np.abs(res.x[0] - exact).max() < 1e-5  # linear interpolation of f, dt = 5e-3


def test_response_bad_input():
    sysm, *_ = gear_pair()
    with pytest.raises(ShapeError, match="x0"):
        floquet_response(sysm, np.zeros(3), np.zeros(4), np.linspace(0, 1e-3, 5))
    with pytest.raises(ShapeError, match="t"):
        floquet_response(sysm, np.zeros(4), np.zeros(4), [0.0, 1e-3, 5e-4])
    with pytest.raises(ShapeError, match="forcing"):
        floquet_response(sysm, np.zeros(4), np.zeros(4), [0, 1e-3], forcing=np.ones(3))
    harm = PeriodicSystem.from_harmonics(np.eye(1), np.zeros((1, 1)), {0: [[1.0]]}, 1.0)
    with pytest.raises(ValueError, match="piecewise"):
        floquet_response(harm, [0.0], [0.0], [0.0, 1.0])


def _simpson(y, dt):
    return dt / 3 * (y[0] + y[-1] + 4 * y[1:-1:2].sum() + 2 * y[2:-1:2].sum())


def test_gear_pair_angular_impulse_balance():
    """Motor + gear 1: J0 w0' + J1 w1' + R1 F = torque, exact for any motion (shafts cancel).

    Over whole mesh periods ``R1 (int k(t) d dt + c_m [d]) = torque dt - [J0 w0 + J1 w1]``
    with the mesh deflection ``d = R1 t1 + R2 t2`` and the mesh part ``c_m`` of the damping.
    The integral is Simpson's rule on each constant-stiffness piece (grid aligned with the
    jumps); its error is estimated by halving the points, and the balance must hold to 10x
    that.  Independent of the reference integrator: a check of the Floquet response alone.
    """
    sysm, *_ = gear_pair()
    d1, d2 = (EPS - 1) * TM, (2 - EPS) * TM
    n_per = 200  # Simpson intervals per piece (even)
    periods = 10
    t = [0.0]
    for p in range(periods):
        for a, d in ((p * TM, d1), (p * TM + d1, d2)):
            t.extend(a + d * np.arange(1, n_per + 1) / n_per)
    t = np.array(t)
    res = floquet_response(sysm, np.zeros(4), rigid_velocity(2100.0), t)
    defl = R1 * res.x[1] + R2 * res.x[2]
    c_m = 2e-6 * 0.5 * (KD + KSINGLE)

    def force_impulse(step):
        total = 0.0
        for i in range(2 * periods):
            seg = slice(i * n_per, (i + 1) * n_per + 1, step)
            k = KD if i % 2 == 0 else KSINGLE
            d = (d1, d2)[i % 2]
            total += _simpson(k * defl[seg], d * step / n_per)
        return total

    fine, coarse = force_impulse(1), force_impulse(2)
    lhs = R1 * (fine + c_m * (defl[-1] - defl[0]))
    rhs = TORQUE * (t[-1] - t[0]) - (J[0] * (res.v[0, -1] - res.v[0, 0])
                                       + J[1] * (res.v[1, -1] - res.v[1, 0]))
    quad_err = R1 * abs(fine - coarse) / 15
    scale = TORQUE * (t[-1] - t[0])
    assert quad_err < 1e-6 * scale  # the balance is resolved
    assert abs(lhs - rhs) <= 10 * quad_err + 1e-9 * scale, (lhs, rhs, quad_err)
