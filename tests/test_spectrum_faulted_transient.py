"""Transient (from-rest) spectra over a long period: floquet.longperiod.modal on small systems
against direct integration, and the faulted gearbox's transient lines
(validation.spectrum.faulted_transient) against an independent from-rest record (Magnus
propagator on the exact interpolated stiffness, validation.faults.record), the vanishing
fault against the healthy route, a wrong crack as the negative control, and the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from floquet import PeriodicSystem
from floquet.longperiod.modal import long_period_transient
from floquet.modal import Outputs
from models import testbed
from models.description.gearbox import gearbox_from_dict, gearbox_to_dict, with_value
from models.sensors import amm_outputs, resolve
from validation.cli.main import main
from validation.faults.record import from_rest_record
from validation.spectrum.faulted import faulted_spectrum
from validation.spectrum.faulted_transient import faulted_transient_model, initial_offset
from validation.spectrum.healthy import predict_spectrum

# ----------------------------------------------------------------------------- generic
T_TOY = 0.5


def _toy(sign=1.0, damped=False):
    """3 DOF (optionally a 4th, heavily damped one) with a rank-one stiffness variation
    of several harmonics over T = 0.5 s."""
    M = np.diag([1.0, 2.0, 1.5])
    K0 = np.array([[3e4, -1e4, 0.0], [-1e4, 2e4, -5e3], [0.0, -5e3, 1e4]])
    C = 1e-3 * K0 + 0.5 * M
    w = np.array([1.0, -1.0, 0.3])
    if damped:  # a 160 rad/s mode damped at 200 1/s: multiplier e^-100 over T
        M = np.diag([1.0, 2.0, 1.5, 1.0])
        K0 = np.pad(K0, (0, 1))
        K0[3, 3] = 1e6
        K0[2, 3] = K0[3, 2] = -2e3
        K0[2, 2] += 2e3
        C = np.pad(C, (0, 1))
        C[3, 3] = 400.0
        w = np.append(w, 0.0)
    Kh = {0: K0.astype(complex)}
    for j, c in [(1, 800.0), (3, 1500 + 200j), (7, 600j), (20, 300.0)]:
        Kh[j] = sign * c * np.outer(w, w)
        Kh[-j] = np.conj(Kh[j])
    return PeriodicSystem.from_harmonics(M, C, Kh, T_TOY)


def _toy_outputs(n):
    rows = np.zeros((2, 2 * n))
    rows[0, 0] = 1.0  # displacement of DOF 0
    rows[1, n + 2] = 1.0  # acceleration of DOF 2 (velocity row, one derivative)
    return Outputs.from_rows(["x0", "a2"], rows, [0, 1], ["m", "m/s^2"])


def _integrate(system, y0, t):
    n = system.n
    M, C = np.asarray(system.M), np.real(system.C_harmonic(0))
    Mi = np.linalg.inv(M)

    def rhs(tt, y):
        return np.concatenate([y[n:], -Mi @ (system.K_at(tt).real @ y[:n] + C @ y[n:])])

    sol = solve_ivp(rhs, (0.0, t[-1]), y0, t_eval=t, rtol=1e-12, atol=1e-15,
                    method="DOP853")
    acc = np.array([rhs(tt, y)[n + 2] for tt, y in zip(t, sol.y.T, strict=True)])
    return np.stack([sol.y[0], acc], axis=1)


def _signal(tl, t):
    s = tl.exponents[:, None] + 1j * tl.omega * tl.harmonics[None, :]
    good = np.isfinite(s)
    amp = np.where(good[None], tl.amplitude, 0.0)
    E = np.exp(np.where(good, s, 0.0)[None] * t[:, None, None])
    return np.einsum("pqh,tqh->tp", amp, E).real


def test_toy_lines_reproduce_a_direct_integration_and_a_wrong_system_fails():
    """The lines of the free response from y0 rebuild the DOP853 integration (rtol 1e-12)
    of the same equations over three periods within tol = 1e-6 of the signal (the two-run
    estimate meets it; measured 3e-8 and 2e-7).  The prediction for the variation with
    the opposite sign misses the same record by far more."""
    sysm = _toy()
    out = _toy_outputs(3)
    y0 = np.array([1e-3, 0.0, 2e-3, 0.0, 0.1, 0.0])
    r = long_period_transient(sysm, y0, out, rtol=1e-9)
    assert r.success and r.determined.all(), r.message
    t = np.linspace(0.0, 3 * T_TOY, 3001)
    ref = _integrate(sysm, y0, t)
    pred = _signal(r.lines, t)
    err = np.abs(pred - ref).max(axis=0) / np.abs(ref).max(axis=0)
    assert np.all(err < 1e-6), err
    assert np.all(r.error_estimate <= 1e-6 * r.scale[:, None])
    # the exponents are the mean-system eigenvalues' matches: within w/2 in Im
    assert np.all(np.abs((r.lines.exponents - r.reference).imag) <= np.pi / T_TOY + 1e-9)
    bad = long_period_transient(_toy(sign=-1.0), y0, out, rtol=1e-9)
    err_bad = np.abs(_signal(bad.lines, t) - ref).max(axis=0) / np.abs(ref).max(axis=0)
    assert np.all(err_bad > 1e-2), err_bad


def test_toy_state_given_later_gives_the_same_lines():
    """The free response's state at t0 = 4 T / 32 (integrated) gives the lines of y0 at
    0 (to the integration tolerance)."""
    sysm = _toy()
    out = _toy_outputs(3)
    y0 = np.array([1e-3, 0.0, 2e-3, 0.0, 0.1, 0.0])
    t0 = 4 * T_TOY / 32
    n = 3
    M, C = np.asarray(sysm.M), np.real(sysm.C_harmonic(0))
    Mi = np.linalg.inv(M)
    sol = solve_ivp(lambda tt, y: np.concatenate([y[n:], -Mi @ (sysm.K_at(tt).real @ y[:n]
                                                                + C @ y[n:])]),
                    (0.0, t0), y0, rtol=1e-12, atol=1e-15, method="DOP853")
    a = long_period_transient(sysm, y0, out, rtol=1e-9, intervals=32)
    b = long_period_transient(sysm, sol.y[:, -1], out, rtol=1e-9, intervals=32, t0=t0)
    top = np.nanmax(np.abs(a.lines.amplitude))
    assert np.nanmax(np.abs(a.lines.amplitude - b.lines.amplitude)) < 1e-7 * top
    with pytest.raises(ValueError, match="t0"):
        long_period_transient(sysm, y0, out, intervals=32, t0=0.3 * T_TOY / 32)


def test_toy_strongly_damped_mode_left_out_and_named():
    """A mode damped at ~200 1/s over T = 0.5 s (multiplier ~e^-100) is below round-off:
    its two exponents are NaN, status 'underflow', named by its mean-system eigenvalue;
    the others still rebuild the integration once it has decayed (t > 0.25 s: e^-50)."""
    sysm = _toy(damped=True)
    out = _toy_outputs(4)
    y0 = np.array([1e-3, 0.0, 2e-3, 1e-4, 0.0, 0.1, 0.0, 0.0])
    r = long_period_transient(sysm, y0, out, rtol=1e-9)
    assert r.success, r.message
    assert r.status.count("underflow") == 2 and "below round-off" in r.message
    (f_hz, decay), = r.left_out()["underflow"]
    lam = np.linalg.eigvals(np.block([[np.zeros((4, 4)), np.eye(4)],
                                      [-np.linalg.solve(sysm.M, np.real(sysm.K_harmonic(0))),
                                       -np.linalg.solve(sysm.M, np.real(sysm.C_harmonic(0)))]]))
    k = np.argmin(lam.real)
    assert f_hz == pytest.approx(abs(lam[k].imag) / (2 * np.pi), rel=1e-9)
    assert decay == pytest.approx(-lam[k].real, rel=1e-9)
    assert np.all(np.isnan(r.lines.exponents[~r.determined]))
    t = np.linspace(0.25, 3 * T_TOY, 2501)
    ref = _integrate(sysm, y0, np.concatenate([[0.0], t]))[1:]
    err = np.abs(_signal(r.lines, t) - ref).max(axis=0) / np.abs(ref).max(axis=0)
    assert np.all(err < 1e-6), err


def test_toy_free_chain_rigid_motion_is_a_drift_not_a_line():
    """A free-free 3-mass chain (a rigid translation: the free drive train's case) with
    the variation on the first spring: the rigid motion is split off (drift returned, no
    line) and the relative displacement rebuilds the integration within 1e-6."""
    M = np.diag([1.0, 2.0, 1.5])
    k1, k2 = 3e4, 1e4
    K0 = np.array([[k1, -k1, 0.0], [-k1, k1 + k2, -k2], [0.0, -k2, k2]])
    C = 1e-3 * K0
    w = np.array([1.0, -1.0, 0.0])
    Kh = {0: K0.astype(complex)}
    for j, c in [(1, 3000.0), (4, 1000j)]:
        Kh[j] = c * np.outer(w, w)
        Kh[-j] = np.conj(Kh[j])
    sysm = PeriodicSystem.from_harmonics(M, C, Kh, T_TOY)
    rows = np.zeros((2, 6))
    rows[0, :3] = [1.0, -1.0, 0.0]  # relative displacements: blind to the drift
    rows[1, :3] = [0.0, 1.0, -1.0]
    out = Outputs.from_rows(["u1", "u2"], rows)
    y0 = np.array([1e-3, 0.0, 0.0, 0.2, 0.0, 0.05])
    r = long_period_transient(sysm, y0, out, rtol=1e-9)
    assert r.success, r.message
    assert r.info["rigid_body"] == 1 and r.lines.rigid_drift.shape == (2, 1)
    mom = float(np.sum(np.diag(M) * y0[3:]))  # momentum of the initial state
    assert abs(r.lines.rigid_drift[1, 0]) == pytest.approx(abs(mom) / np.sqrt(4.5))
    t = np.linspace(0.0, 2 * T_TOY, 2001)
    Mi = np.linalg.inv(M)
    sol = solve_ivp(lambda tt, y: np.concatenate([y[3:], -Mi @ (sysm.K_at(tt).real @ y[:3]
                                                               + C @ y[3:])]),
                    (0.0, t[-1]), y0, t_eval=t, rtol=1e-12, atol=1e-15, method="DOP853")
    ref = sol.y[:3].T @ rows[:, :3].T
    err = np.abs(_signal(r.lines, t) - ref).max(axis=0) / np.abs(ref).max(axis=0)
    assert np.all(err < 1e-6), err


# ----------------------------------------------------------------------------- gearbox
SENSORS = ["stage1.deflection", "intermediate-a.housing_acceleration_z"]
MODES = 2  # modes basis, 2 per plane, motor speed prescribed: 17 DOF
FMAX = 2000.0
RPM = 1710.0


def _crack(depth, gear="gear1"):
    d = gearbox_to_dict(testbed())
    d["faults"] = [dict(gear=gear, type="crack", tooth=0, depth=depth)]
    return with_value(gearbox_from_dict(d), "operating.speed_rpm", RPM)


def _free_prediction(gb):
    sel = resolve(gb, SENSORS)
    load, resp, amm = faulted_spectrum(gb, sel, RPM, FMAX, modes_per_plane=MODES,
                                       basis="modes", housing_mass_kg=10.0,
                                       min_relative=0.0, return_response=True)
    system, outputs, B, _ = faulted_transient_model(amm, sel, FMAX, 10.0)
    dy = initial_offset(amm, resp, B, "rest")
    forced_top = [max(ln.amplitude for ln in load.sensors[s].lines) for s in SENSORS]
    tr = long_period_transient(system, dy, outputs, fmax_hz=FMAX, scale=forced_top,
                               rtol=1e-7, tol=1e-5)
    return tr, resp, amm, load.fundamental_hz


@pytest.fixture(scope="module")
def crack_case():
    """The 1 mm crack's prediction and a from-rest record of three long periods."""
    gb = _crack(1e-3)
    tr, resp, amm, f0 = _free_prediction(gb)
    out = amm_outputs(amm, SENSORS, 1, 10.0)
    R = np.asarray(out.rows[0]).real
    P = 8192
    rec = from_rest_record(amm, R, out.derivative, periods=3, samples=P, fundamental_hz=f0)
    n = amm.n
    free = np.empty_like(rec.y)  # the record minus the predicted steady state
    for i in range(len(SENSORS)):
        s = 1j * resp.harmonics * resp.omega
        Y = (resp.X @ R[i, :n] + s * (resp.X @ R[i, n:])) * s ** out.derivative[i]
        grid = np.zeros(P, complex)
        np.add.at(grid, resp.harmonics % P, Y)
        free[:, i] = rec.y[:, i] - np.tile(np.real(np.fft.ifft(grid) * P), 3)
    return {"tr": tr, "rec": rec, "free": free}


def _fit(tl, i, t, y, t1):
    """Least-squares amplitudes (peak) of the predicted lines of output i in the record
    y(t), t >= t1, every second sample (every line of a determined mode down to 1e-5 of
    the largest at t1), with their standard errors from the fit's residual.  Returns
    (frequency_hz, harmonic, predicted, fitted, standard error) arrays."""
    import scipy.linalg

    lam = tl.exponents
    A = 2 * np.abs(tl.amplitude[i])
    s = lam[:, None] + 1j * tl.omega * tl.harmonics[None, :]
    ok = np.isfinite(A) & (lam.imag[:, None] >= 0) & ~(
        (lam.imag[:, None] == 0) & (tl.harmonics[None, :] < 0))
    at1 = np.where(ok, A * np.exp(lam.real[:, None] * t1), 0.0)
    kk, jj = np.nonzero(at1 >= 1e-5 * at1.max())
    m = np.flatnonzero(t >= t1)[::2]
    tt = t[m]
    cols = []
    for k, j in zip(kk, jj, strict=True):
        e = np.exp(s[k, j] * tt)
        cols += [e.real, e.imag]
    X = np.array(cols).T
    Q, R = np.linalg.qr(X)
    c = scipy.linalg.solve_triangular(R, Q.T @ y[m])
    res = X @ c - y[m]
    Ri = scipy.linalg.solve_triangular(R, np.eye(R.shape[0]))
    sd = np.sqrt(np.mean(res ** 2)) * np.sqrt(np.sum(Ri ** 2, axis=1))
    return (np.abs(tl.frequency_hz[kk, jj]), tl.harmonics[jj], A[kk, jj],
            np.hypot(c[0::2], c[1::2]), np.hypot(sd[0::2], sd[1::2]))


def _strongest(f, h, pred, per=32, count=6):
    """Indices of the strongest in-band free lines at healthy harmonics (j a multiple of
    ``per``, the healthy fundamental) and of the strongest fault sidebands."""
    band = f <= FMAX
    healthy = h % per == 0
    return (np.argsort(-np.where(band & healthy, pred, 0))[:count],
            np.argsort(-np.where(band & ~healthy, pred, 0))[:count])


@pytest.mark.slow
def check_free_lines_against_record(tr, half, rec, free, t1):
    """Per sensor: the strongest healthy-harmonic lines and fault sidebands of ``tr``
    within 5 standard errors of the record's least-squares fit (+ 1e-5 of the strongest
    line), the sidebands above 5e-4 of it (above the vanishing-crack test's 1e-4
    threshold, which therefore fails on this crack), and the prediction ``half`` (half the
    crack) missing its sidebands by > 10 standard errors and > 30 %."""
    for i in range(len(SENSORS)):
        f, h, pred, fit, se = _fit(tr.lines, i, rec.t, free[:, i], t1)
        top = pred[f <= FMAX].max()
        healthy, fault = _strongest(f, h, pred)
        assert pred[fault].max() > 5e-4 * top
        for idx in (healthy, fault):
            err = np.abs(fit[idx] - pred[idx])
            assert np.all(err <= 5 * se[idx] + 1e-5 * top), (SENSORS[i], f[idx], err / se[idx])
        fb, hb, pb, fitb, seb = _fit(half.lines, i, rec.t, free[:, i], t1)
        _, fault_b = _strongest(fb, hb, pb)
        miss = np.abs(fitb[fault_b] - pb[fault_b])
        assert np.all((miss > 10 * seb[fault_b]) & (miss > 0.3 * pb[fault_b]))


def test_crack_free_lines_match_a_from_rest_record_and_half_the_crack_fails(crack_case):
    """1 mm crack on gear 1 at 1710 rpm (f0 = 5.7 Hz), 17-DOF model: the record from rest
    (Magnus on the exact interpolated stiffness, 3 periods) minus the predicted steady
    state is fitted, from t1 = 0.06 s on (the left-out modes, >= 331 1/s, down to e^-20),
    by the predicted lines (their exponents; amplitudes free).  The strongest six free
    lines at healthy harmonics and the strongest six fault sidebands (j not a multiple of
    32) of each sensor agree within 5 standard errors of the fit (its residual: the
    stiffness content above the 4 kHz span of the prediction, spikes at the crack's
    meshing) plus 1e-5 of the sensor's strongest line (the prediction's two-run
    tolerance); measured within 0.5 standard errors, 2e-4 of the strongest line for the
    907/934 Hz modes, 1e-6 for the rest.  The prediction for half the crack misses the
    fault sidebands of the same record by more than 10 standard errors and 30 % of the line
    (measured 30 standard errors; the sidebands scale with the crack)."""
    tr, rec, free = crack_case["tr"], crack_case["rec"], crack_case["free"]
    assert tr.success, tr.message
    assert tr.status.count("underflow") > 0  # 2885 Hz and up, >= 331 1/s
    half, *_ = _free_prediction(_crack(0.5e-3))
    t1 = 0.06
    slowest = min(d for _, d in tr.left_out()["underflow"])
    assert np.exp(-slowest * t1) < 1e-8
    check_free_lines_against_record(tr, half, rec, free, t1)


def _config(tmp_path, depth):
    path = tmp_path / "faulted.toml"
    assert main(["config", "--out", str(path)]) == 0
    with open(path, "a") as fh:
        fh.write(f'\n[[faults]]\ngear = "gear1"\ntype = "crack"\ntooth = 0\n'
                 f'depth = {depth!r}\n')
    return path


@pytest.mark.slow
def test_cli_transient_on_a_vanishing_crack_gives_the_healthy_lines(tmp_path, capsys):
    """`spectrum --excitation transient --json --out` on a 0.1 um crack: the spectrum command's JSON
    keys, free lines (basis / sideband, with mode, harmonic and decay rate) beside the
    forced ones, the left-out modes named in the message, the figure written; and the
    lines are the healthy route's (182.4 Hz period, its own monodromy, modal shapes and
    steady state): every healthy line above 1e-4 of the sensor's strongest at the same
    frequency (1 mHz; the crack shifts the exponents by ~1e-7 relative), no faulted line
    above 1e-4 without a healthy one, amplitudes within 3e-5 of the strongest line, the
    free lines under the same mode number and harmonic (32 of 5.7 Hz per 182.4 Hz)
    (measured 7e-6 and 1.3e-5: the faulted stiffness is the sampled interpolant of the
    healthy sinusoid, 256 per cycle, and the two routes truncate differently).  The
    1 mm crack's fault sidebands (previous test) are 6e-4 (housing) to 2e-3 (deflection)
    of the strongest line: this check would fail on them."""
    cfg = _config(tmp_path, 1e-7)
    capsys.readouterr()
    out = tmp_path / "spec"
    rc = main(["spectrum", "--config", str(cfg), "--basis", "modes", "--modes-per-plane",
               str(MODES), "--fmax", str(FMAX), "--excitation", "transient", "--json",
               "--out", str(out), "--simulate", "0"]
              + sum((["--sensor", s] for s in SENSORS), []))
    d = json.loads(capsys.readouterr().out)
    assert rc == 0, d["message"]
    assert d["excitation"] == "transient" and d["fundamental_hz"] == pytest.approx(5.7)
    assert "left out" in d["message"] and "below round-off" in d["message"]
    assert (out / "spectrum.png").stat().st_size > 0 and (out / "spectrum.json").exists()
    h = predict_spectrum(testbed(), SENSORS, basis="modes", modes_per_plane=MODES,
                         excitation="transient", fmax_hz=FMAX)
    assert h.success, h.message
    for nm in SENSORS:
        fl = d["sensors"][nm]["lines"]
        assert {"basis", "sideband", "mesh"} <= {ln["kind"] for ln in fl}
        for ln in fl:
            assert set(ln) >= {"frequency_hz", "amplitude", "origin", "kind", "mode",
                               "harmonic"}
            if ln["kind"] in ("basis", "sideband"):
                assert ln["mode"] >= 1 and ln["decay_rate"] > 0
                assert ln["origin"].startswith(("basis mode", "mode "))
        hl = h.sensors[nm].lines
        top = hl[0].amplitude
        ff = np.array([ln["frequency_hz"] for ln in fl])
        fa = np.array([ln["amplitude"] for ln in fl])
        hf = np.array([ln.frequency_hz for ln in hl])
        for ln in hl:
            if ln.amplitude < 1e-4 * top:
                continue
            i = int(np.argmin(np.abs(ff - ln.frequency_hz)))
            assert abs(ff[i] - ln.frequency_hz) < 1e-3, (nm, ln)
            assert abs(fa[i] - ln.amplitude) < 3e-5 * top, (nm, ln, fa[i])
            if ln.kind in ("basis", "sideband"):  # the same labels: mode, j x 32 f0
                assert (fl[i]["mode"], fl[i]["harmonic"]) == (ln.mode, 32 * ln.harmonic)
        for f_, a_ in zip(ff, fa, strict=True):
            if a_ >= 1e-4 * top:
                assert np.min(np.abs(hf - f_)) < 1e-3, (nm, f_, a_)


def test_cli_noise_on_a_faulted_gearbox_is_still_one_line_exit_2(tmp_path, capsys):
    cfg = _config(tmp_path, 1e-3)
    capsys.readouterr()
    out = tmp_path / "spec"
    rc = main(["spectrum", "--config", str(cfg), "--excitation", "noise", "--noise-psd",
               "1", "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1
    assert "noise" in err and "faulted" in err
    assert not out.exists()
