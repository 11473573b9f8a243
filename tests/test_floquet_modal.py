"""floquet.modal: right/left periodic Floquet shapes (monodromy vs Hill), transient lines
against direct integration and against the FFT of a simulated record."""

import numpy as np
import pytest
from gearbox_cases import two_dof_periodic_system
from scipy.integrate import solve_ivp

from floquet import PeriodicSystem
from floquet.forced import periodic_response
from floquet.modal import Outputs, floquet_modes
from validation.spectrum.check import state_blocks

_system = two_dof_periodic_system


def _outputs(sysm):
    """x1, v2, a2 (derivative of v2) and a periodic output k1(t) (x1 - x2)."""
    rows0 = np.array([[1, 0, 0, 0], [0, 0, 0, 1], [0, 0, 0, 1], [2e3, -2e3, 0, 0]], float)
    rows1 = np.zeros((4, 4), complex)
    rows1[3, :2] = 300.0 * np.array([1, -1]) * (0.5 - 0.2j)
    return Outputs.from_rows(["x1", "v2", "a2", "f12"], {0: rows0, 1: rows1}, [0, 0, 1, 0])


def _integrate(sysm, y0, t, force=None, rtol=1e-12):
    """DOP853 on y' = A(t) y + [0, M^-1 f] (A(t) from its harmonics, precomputed)."""
    n = sysm.n
    jj, blocks, Minv = state_blocks(sysm)
    b = np.zeros(2 * n)
    if force is not None:
        b[n:] = Minv @ force

    def rhs(tt, y):
        return np.tensordot(np.exp(1j * jj * sysm.omega * tt), blocks, 1).real @ y + b

    sol = solve_ivp(rhs, (t[0], t[-1]), y0, method="DOP853", rtol=rtol, atol=1e-16,
                    dense_output=True)
    return sol.sol(t)


def _signals(sysm, out, Y, t):
    """Outputs of sampled states Y (2n, nt) evaluated directly in the time domain."""
    res = []
    for i in range(out.p):
        vals = []
        for k, tk in enumerate(t):
            row = sum(np.asarray(C)[i] * np.exp(1j * j * sysm.omega * tk)
                      for j, C in out.rows.items()).real
            if out.derivative[i]:
                vals.append(row @ (sysm.state_matrix(tk) @ Y[:, k]))
            else:
                vals.append(row @ Y[:, k])
        res.append(vals)
    return np.array(res).T


def test_monodromy_and_hill_shapes_agree():
    sysm = _system()
    a = floquet_modes(sysm)
    b = floquet_modes(sysm, "hill", harmonics=20)
    assert a.success and b.success
    assert np.abs(a.exponents - b.exponents).max() < 1e-9 * np.abs(a.exponents).max()
    for t in (0.0, 0.37 * sysm.period):
        Pa, Qa, Pb, Qb = a.right_at(t), a.left_at(t), b.right_at(t), b.left_at(t)
        # biorthogonality q_k(t)^H p_l(t) = delta_kl at every t (both routes)
        assert np.abs(Qa @ Pa - np.eye(4)).max() < 1e-10
        assert np.abs(Qb @ Pb - np.eye(4)).max() < 1e-10
        # the scaling-free modal projectors p_k q_k^H agree between the routes
        for k in range(4):
            A, B = np.outer(Pa[:, k], Qa[k]), np.outer(Pb[:, k], Qb[k])
            assert np.abs(A - B).max() < 1e-9 * np.abs(A).max()
    # Floquet property: the shapes solve y' = A(t) y as exp(lambda t) p(t)
    t, h = 0.21 * sysm.period, 1e-6
    for k in range(4):
        dp = (a.right_at(t + h)[:, k] - a.right_at(t - h)[:, k]) / (2 * h)
        lhs = a.exponents[k] * a.right_at(t)[:, k] + dp
        rhs = sysm.state_matrix(t) @ a.right_at(t)[:, k]
        assert np.abs(lhs - rhs).max() < 1e-6 * np.abs(rhs).max()


@pytest.mark.parametrize("method", ["monodromy", "hill"])
def test_transient_lines_rebuild_the_free_response(method):
    sysm = _system()
    modes = floquet_modes(sysm, method, harmonics=24)
    out = _outputs(sysm)
    y0 = np.array([1e-3, -2e-4, 0.0, 0.1])
    t = np.linspace(0.0, 0.6, 301)
    ref = _signals(sysm, out, _integrate(sysm, y0, t), t)
    rec = modes.transient(y0, out).signal(t)
    err = np.abs(rec - ref).max(axis=0) / np.abs(ref).max(axis=0)
    assert err.max() < 1e-8, err


def test_rigid_body_mode_is_split_off():
    """Free drive train: K(t) r = 0; the left rows annihilate the rigid motion."""
    w = np.array([1.0, -1.0, 0.0])
    K0 = 1e4 * (np.outer(w, w) + np.outer([0, 1, -1], [0, 1, -1]))
    K1 = 2e3 * np.outer(w, w)
    sysm = PeriodicSystem.from_harmonics(np.diag([1.0, 1.5, 2.0]), 0.002 * K0,
                                         {0: K0, 1: K1}, 1 / 13.0)
    modes = floquet_modes(sysm)
    assert modes.success and modes.R.shape == (3, 1)
    y_rigid = np.concatenate([np.ones(3), np.ones(3)])
    assert np.abs(modes.initial_coordinates(y_rigid)).max() < 1e-10
    out = Outputs.from_rows(["u12"], np.array([[1.0, -1.0, 0, 0, 0, 0]]))
    y0 = np.array([1e-3, 0, 0, 0, 0.0, 0.05])
    t = np.linspace(0, 0.4, 201)
    ref = _integrate(sysm, y0, t)[:3].T @ np.array([1.0, -1.0, 0.0])
    rec = modes.transient(y0, out).signal(t)[:, 0]
    assert np.abs(rec - ref).max() < 1e-8 * np.abs(ref).max()


@pytest.mark.slow
def test_from_rest_line_amplitudes_match_the_fft_of_a_simulation():
    """From rest under a constant force: forced lines k f0 (periodic steady state) plus free
    lines |f_k + j f0| (modes, amplitude decaying at -Re lambda).  The Hann amplitude
    spectrum of the simulated record peaks at each well-separated line with the line's
    amplitude times the window-weighted decay ``sum w e^(-s t) / sum w`` (zero padding x16:
    scalloping below 0.1 %); the frequency within 1 % of a bin."""
    sysm = _system(c_scale=0.3)
    F = np.array([50.0, -20.0])
    ss = periodic_response(sysm, F)
    modes = floquet_modes(sysm)
    out = Outputs.from_rows(["x1"], np.array([[1.0, 0, 0, 0]]))
    tl = modes.transient(-ss.at(0.0)[0], out)
    fs, Tr = 2000.0, 8.0
    t = np.arange(int(Tr * fs)) / fs
    x = _integrate(sysm, np.zeros(4), t, force=F, rtol=1e-10)[0]
    # predicted lines: (f, complex amplitude at t=0, decay)
    lines = []
    one = tl.one_sided(0)
    for f, a, s in zip(one["frequency_hz"], one["amplitude"], one["decay_rate"], strict=True):
        lines.append((f, a, s))
    h, Yo = ss.outputs(out)
    for j, c in zip(h, Yo[:, 0], strict=True):
        if j > 0:
            lines.append((j * sysm.fundamental_hz, 2 * abs(c), 0.0))
    lines.sort(key=lambda ln: -ln[1])
    w = np.hanning(t.size)
    pad = 16
    X = 2 * np.abs(np.fft.rfft((x - x.mean()) * w, pad * t.size)) / w.sum()
    fr = np.fft.rfftfreq(pad * t.size, 1 / fs)
    df = fs / t.size
    fl = np.array([ln[0] for ln in lines])
    checked = 0
    for f, amp, s in lines[:12]:
        others = np.abs(fl - f)
        others = others[others > 0]
        if others.min() < 12 * df or f < 5 * df:
            continue  # leakage of a neighbour would bias the peak
        sel = np.abs(fr - f) <= 2 * df
        i = np.flatnonzero(sel)[np.argmax(X[sel])]
        expected = amp * np.sum(w * np.exp(-s * t)) / w.sum()
        assert abs(X[i] - expected) < 1e-2 * expected, (f, X[i], expected)
        assert abs(fr[i] - f) < 0.5 * fs / (pad * t.size) + 1e-2 * df
        checked += 1
    assert checked >= 4
