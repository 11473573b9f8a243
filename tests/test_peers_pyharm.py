"""The pyHarm side-by-side element (validation/bench/peers_pyharm.py) solves the same equation
as gearbox-floquet's HBM, with a consistent Jacobian, and pyHarm traces the whole branch with
both folds.  Skipped where pyHarm (the optional extra ``peers``) is not importable."""

import contextlib
import tempfile

import numpy as np
import pytest

with tempfile.TemporaryDirectory() as _tmp, contextlib.chdir(_tmp):  # it writes .pyHarm/
    pytest.importorskip("pyHarm", reason="pyHarm (optional extra 'peers') is not installed")

from floquet.nonlinear import continuation  # noqa: E402
from validation.bench import peers_pyharm as pp  # noqa: E402
from validation.bench.nonlinear import GEAR_PAIR, gear_pair_case  # noqa: E402


@pytest.fixture(scope="module")
def ours():
    sysm, opts = gear_pair_case()
    return continuation(sysm, GEAR_PAIR["start"], GEAR_PAIR["stop"], stability=False, **opts)


@pytest.fixture(scope="module")
def pyharm():
    M = pp.pyharm_maestro(max_solutions=3)
    S = M.system
    e = next(x for x in S.LE if type(x).__name__ == "GearPairMesh")
    return S, e


def _as_pyharm(sol, e):
    """Our HBM orbit in pyHarm's unknowns: u on pyHarm's samples, to its coefficients."""
    nti = e.D["ft"].shape[1]
    t = 2 * np.pi * np.arange(nti) / nti / sol.omega
    return np.append(sol.u(t)[:, 0] @ e.D["tf"], sol.omega)


def _orbits(br):
    """A smooth orbit (in contact throughout) and the one of largest RMS (contact loss)."""
    rms = np.array([float(np.max(s.rms)) for s in br.solutions])
    return [br.solutions[0], br.solutions[int(np.argmax(rms))]]


def _fd(e, x, h=1e-7):
    n = x.size - 1
    J = np.empty((n, n))
    for j in range(n):
        xp, xm = x.copy(), x.copy()
        xp[j] += h
        xm[j] -= h
        J[:, j] = (e.evalResidual(xp[:-1], x[-1]) - e.evalResidual(xm[:-1], x[-1])) / (2 * h)
    Jw = (e.evalResidual(x[:-1], x[-1] + h) - e.evalResidual(x[:-1], x[-1] - h)) / (2 * h)
    return J, Jw


def _jac_error(e, x):
    J, Jw = e.evalJacobian(x[:-1], x[-1])
    J, Jw = np.array(J), np.ravel(Jw).copy()
    Jfd, Jwfd = _fd(e, x)
    return np.abs(J - Jfd).max() / np.abs(Jfd).max(), np.abs(Jw - Jwfd).max() / np.abs(Jwfd).max()


def test_element_jacobian_is_finite_differences(ours, pyharm, monkeypatch):
    # central differences, h = 1e-7: truncation ~ h^2 |R'''|, round-off ~ 1e-16 / h: ~1e-9
    # relative; the limit 1e-6.  The orbit of largest RMS loses contact (cell-averaged
    # damping switches); the first one does not.
    _, e = pyharm
    smooth, loss = (_as_pyharm(s, e) for s in _orbits(ours))
    assert np.any(np.abs(loss[:-1] @ e.D["ft"]) < e.uc)  # it does lose contact
    for x in (smooth, loss):
        ex, ew = _jac_error(e, x)
        assert ex < 1e-6 and ew < 1e-6, (ex, ew)
    # control: without the derivative of the cell-averaged switch fraction the Jacobian
    # of the contact-loss orbit is no longer the residual's derivative
    real = pp._cell_fraction

    def no_switch_derivative(d):
        avg, j, lo, di, up = real(d)
        return avg, j, 0 * lo, 0 * di, 0 * up

    monkeypatch.setattr(pp, "_cell_fraction", no_switch_derivative)
    assert _jac_error(e, loss)[0] > 1e-4


def test_residual_vanishes_at_our_hbm_orbits(ours, pyharm):
    # pyHarm's residual is in force units, ours in displacement: ours (Newton to 1e-10)
    # times the largest dynamic stiffness |1 - (H Omega)^2| <= 200 on the checked orbits
    # bounds it by 2e-8.  Every orbit of the branch, with and without contact loss.
    S, e = pyharm
    worst = max(np.abs(S.Residual(_as_pyharm(s, e))).max() for s in ours.solutions)
    assert worst < 2e-8, worst
    # control: the parametric stiffness with its sign flipped is another equation
    x = _as_pyharm(_orbits(ours)[1], e)
    kt = e.kt.copy()
    try:
        e.kt = 2 * e.k - kt  # k (1 - eps cos tau)
        assert np.abs(S.Residual(x)).max() > 1e-2
    finally:
        e.kt = kt


@pytest.mark.slow
def test_pyharm_traces_the_whole_branch_with_our_folds(ours, monkeypatch):
    # pyHarm's folds from the parabola through its three points around each turn, arc-length
    # steps <= 0.02: their error is a fraction of the step, so within 2e-3 of ours (located
    # on a cubic interpolant of steps <= 0.01); V7 accepts the sweep jumps within 1.5 %.
    om, _, _, n_all = pp.pyharm_branch(ds_max=2e-2, max_solutions=200)
    assert om.min() <= GEAR_PAIR["start"] + 1e-12 and om.max() >= GEAR_PAIR["stop"], n_all
    turns = sorted(pp._turns(om))
    folds = sorted(f.parameter for f in ours.folds)
    assert len(turns) == len(folds) == 2, (turns, folds)
    assert np.max(np.abs(np.subtract(turns, folds))) < 2e-3, (turns, folds)

    # control: the damping switch point-sampled (no cell average): the residual jumps as a
    # switch passes a sample, Newton cycles and the branch stalls on its unstable part
    def pointwise(d):
        j = np.zeros(0, int)
        return (d > 0) * 1.0, j, j * 0.0, j * 0.0, j * 0.0

    monkeypatch.setattr(pp, "_cell_fraction", pointwise)
    om, _, _, _ = pp.pyharm_branch(ds_max=2e-2, max_solutions=200)
    assert om.max() < GEAR_PAIR["stop"] and len(pp._turns(om)) > 2
