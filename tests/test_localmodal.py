"""Free (transient) lines over the long period from the knot-interval propagators
(floquet.longperiod.localmodal, validation.spectrum.faulted_transient route "knots"): a toy locally
perturbed system against DOP853 integrated knot interval by knot interval (no Fourier
series, no Floquet mode), the faulted gearbox against the independent from-rest record
(Magnus on the exact interpolated stiffness, validation.faults.record) and against the
series route where both are accurate; wrong systems as negative controls."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from test_spectrum_faulted_transient import (
    FMAX,
    MODES,
    RPM,
    SENSORS,
    _crack,
    check_free_lines_against_record,
)

from floquet import PeriodicSystem
from floquet.longperiod.localfault import LocallyPerturbedSystem
from floquet.longperiod.localmodal import local_fault_transient
from floquet.modal import Outputs
from validation.faults.record import from_rest_record

TB, REPS, NB = 0.05, 5, 40


def _toy(sign=1.0):
    """3 DOF, a base stiffness varying with two harmonics of T_b = 0.05 s, and a local
    piecewise-linear softening of the spring between DOFs 1 and 2 in the second of 5 base
    periods (T = 0.25 s, 200 knots)."""
    M = np.diag([1.0, 2.0, 1.5])
    K0 = np.array([[3e4, -1e4, 0.0], [-1e4, 2e4, -5e3], [0.0, -5e3, 1e4]])
    C = 1e-3 * K0 + 0.5 * M
    w = np.array([1.0, -1.0, 0.3])
    Kh = {0: K0.astype(complex)}
    for j, c in [(1, 800.0), (2, 500j)]:
        Kh[j] = c * np.outer(w, w)
        Kh[-j] = np.conj(Kh[j])
    base = PeriodicSystem.from_harmonics(M, C, Kh, TB)
    d = np.zeros(REPS * NB)
    d[57:66] = -1500.0 * sign * np.array([1, 3, 4, 4, 4, 4, 3, 2, 1])
    return LocallyPerturbedSystem(base, REPS, np.array([[0.0, 1.0, -1.0]]), d[None])


def _outputs():
    rows = np.zeros((2, 6))
    rows[0, 0] = 1.0  # displacement of DOF 0
    rows[1, 5] = 1.0  # velocity of DOF 2
    return Outputs.from_rows(["x0", "v2"], rows, [0, 0], ["m", "m/s"])


def _integrate(sysm, y0, t_end, t_eval):
    """DOP853 (rtol 1e-12) knot interval by knot interval (the stiffness smooth on each):
    the states (len(t_eval), 2n)."""
    n = sysm.n
    M, C = np.asarray(sysm.base.M), np.real(sysm.base.C_harmonic(0))
    Mi = np.linalg.inv(M)

    Kh = {j: np.asarray(v) for j, v in sysm.base.K_harmonics.items()}
    wb = 2 * np.pi / sysm.base.period
    N = sysm.knots
    h = sysm.period / N
    grid = np.arange(N + 1) * h
    vals = np.append(sysm.values[0], sysm.values[0, 0])
    ww = np.outer(sysm.vectors[0], sysm.vectors[0])

    def stiffness(tt):  # the same as sysm.stiffness_at, faster
        K = sum(v * np.exp(1j * j * wb * tt) for j, v in Kh.items()).real
        return K + np.interp(tt % sysm.period, grid, vals) * ww

    assert np.allclose(stiffness(0.0123), sysm.stiffness_at(0.0123), rtol=1e-14)

    def rhs(tt, y):
        return np.concatenate([y[n:], -Mi @ (stiffness(tt) @ y[:n] + C @ y[n:])])

    y = y0
    out = []
    for k in range(int(round(t_end / h))):
        a, b = k * h, (k + 1) * h
        sol = solve_ivp(rhs, (a, b), y, rtol=1e-12, atol=1e-16, method="DOP853",
                        dense_output=True)
        for tt in t_eval[(t_eval >= a) & (t_eval < b)]:
            out.append(sol.sol(tt))
        y = sol.y[:, -1]
    return np.array(out)


def _signal(tl, t):
    s = tl.exponents[:, None] + 1j * tl.omega * tl.harmonics[None, :]
    good = np.isfinite(s)
    amp = np.where(good[None], tl.amplitude, 0.0)
    E = np.exp(np.where(good, s, 0.0)[None] * t[:, None, None])
    return np.einsum("pqh,tqh->tp", amp, E).real


def test_toy_lines_rebuild_a_knot_by_knot_integration_and_a_flipped_fault_fails():
    """The lines (all harmonics of the 3200-sample transform; 200 distinct of 3200 knot
    intervals after the cut for the sampling) rebuild the integration over two long periods,
    off the sample times, within 1e-9 (displacement) and 1e-6 (velocity) of each output's
    peak: measured 5e-12 and 2.6e-7, the velocity's being the truncation of its Fourier
    series (its derivative has kinks: 1.1e-5, 3.3e-6, 2.6e-7 at 800, 1600, 3200 samples);
    the estimate (3 vs 5 nodes and every other sample, 100 Hz band) meets tol 1e-6.  The
    lines of the local stiffening instead of the softening miss the same record by more
    than 1e-3."""
    sysm = _toy()
    y0 = np.array([1e-3, 0.0, 2e-3, 0.0, 0.1, 0.0])
    r = local_fault_transient(sysm, y0, _outputs(), samples=3200, fmax_hz=100.0)
    assert r.success and r.determined.all(), r.message
    assert r.info["distinct_intervals"] < r.info["knots"] / 3
    t = (np.arange(601) + 0.37) * (2 * sysm.period / 601)
    ref = _integrate(sysm, y0, 2 * sysm.period, t)[:, [0, 5]]
    err = np.abs(_signal(r.lines, t) - ref).max(axis=0) / np.abs(ref).max(axis=0)
    assert np.all(err < [1e-9, 1e-6]), err
    bad = local_fault_transient(_toy(sign=-1.0), y0, _outputs(), samples=3200,
                                fmax_hz=100.0)
    err_bad = np.abs(_signal(bad.lines, t) - ref).max(axis=0) / np.abs(ref).max(axis=0)
    assert np.all(err_bad > 1e-3), err_bad
    # a modulated output g(t) x0 + v2 with g = 1 + 0.3 cos(3 w t) - 0.2 sin(5 w t) over T
    # (lines by the convolution of g's coefficients): the same rebuild, 1e-6
    w = 2 * np.pi / sysm.period
    g = 1 + 0.3 * np.cos(3 * w * t) - 0.2 * np.sin(5 * w * t)

    def coef(ll):
        c = np.where(ll == 0, 1.0, 0.0) + 0.15 * (np.abs(ll) == 3) \
            + 0.1j * ((ll == 5).astype(float) - (ll == -5))
        return np.stack([c, 0 * c])

    D = np.zeros((2, 6))
    D[0, 0] = 1.0
    rows = np.zeros((2, 6))
    rows[0, 5] = rows[1, 5] = 1.0
    out = Outputs.from_rows(["gx0+v2", "v2"], rows)
    r = local_fault_transient(sysm, y0, out, samples=3200, fmax_hz=100.0, modulated_rows=D,
                              modulation=coef)
    want = np.column_stack([g * ref[:, 0] + ref[:, 1], ref[:, 1]])
    err = np.abs(_signal(r.lines, t) - want).max(axis=0) / np.abs(want).max(axis=0)
    assert np.all(err < 1e-6), err


def test_toy_free_chain_rigid_motion_is_split_off():
    """A free-free 3-mass chain (a rigid translation: the free drive train's case) with the
    local change on the first spring: the rigid motion is split off (its drift returned, no
    line) and the relative displacements rebuild the knot-by-knot integration within 1e-9
    of their peak (measured 2.0e-10; 2.7e-8, 1.0e-9 at 800, 1600 samples: the truncation
    of their Fourier series, the third derivative has kinks)."""
    M = np.diag([1.0, 2.0, 1.5])
    k1, k2 = 3e4, 1e4
    K0 = np.array([[k1, -k1, 0.0], [-k1, k1 + k2, -k2], [0.0, -k2, k2]])
    w2 = np.array([0.0, 1.0, -1.0])
    Kh = {0: K0.astype(complex), 1: 2000j * np.outer(w2, w2), -1: -2000j * np.outer(w2, w2)}
    base = PeriodicSystem.from_harmonics(M, 1e-3 * K0, Kh, TB)
    d = np.zeros(REPS * NB)
    d[100:106] = -4000.0 * np.array([1, 2, 2, 2, 2, 1])
    sysm = LocallyPerturbedSystem(base, REPS, np.array([[1.0, -1.0, 0.0]]), d[None])
    rows = np.zeros((2, 6))
    rows[0, :3] = [1.0, -1.0, 0.0]
    rows[1, :3] = [0.0, 1.0, -1.0]
    out = Outputs.from_rows(["u1", "u2"], rows)
    y0 = np.array([1e-3, 0.0, 0.0, 0.2, 0.0, 0.05])
    r = local_fault_transient(sysm, y0, out, samples=3200, fmax_hz=100.0)
    assert r.success, r.message
    assert r.info["rigid_body"] == 1 and r.lines.rigid_drift.shape == (2, 1)
    assert r.determined.sum() == 4
    t = (np.arange(401) + 0.37) * (2 * sysm.period / 401)
    ref = _integrate(sysm, y0, 2 * sysm.period, t)[:, :3] @ rows[:, :3].T
    err = np.abs(_signal(r.lines, t) - ref).max(axis=0) / np.abs(ref).max(axis=0)
    assert np.all(err < 1e-9), err


def test_toy_too_few_samples_are_flagged_not_reported():
    """With the default sampling (200 samples, one per knot) and no band limit, the
    every-other-sample comparison of the velocity's lines exceeds tol 1e-6: those modes are
    left out as inaccurate and named in the message, not reported."""
    r = local_fault_transient(_toy(), np.array([1e-3, 0.0, 2e-3, 0.0, 0.1, 0.0]),
                              _outputs())
    assert r.status.count("inaccurate") > 0 and "differ by more than" in r.message
    assert np.all(np.isnan(r.lines.exponents[np.array(r.status) == "inaccurate"]))
    assert not r.success  # the tolerance was not met for those modes


def test_toy_odd_sample_count_is_not_a_success_on_an_unestimated_aliasing():
    """25 samples (5 per base period, odd): no every-other subset to estimate the aliasing,
    so the tail indicator stands in for it (here 0.2 of the lines' norm near the sampling
    limit: not a success, and the message says the comparison was not made)."""
    r = local_fault_transient(_toy(), np.array([1e-3, 0.0, 2e-3, 0.0, 0.1, 0.0]),
                              _outputs(), samples=25)
    assert r.samples == 25 and r.tail > 1e-2
    assert not r.success and "aliasing not estimated" in r.message
    assert "every other of the" not in r.message


# ----------------------------------------------------------------------------- gearbox
def _knot_prediction(gb):
    from models.sensors import resolve
    from validation.spectrum.faulted_knots import knot_spectrum
    from validation.spectrum.faulted_transient import _knot_free

    sel = resolve(gb, SENSORS)
    load = knot_spectrum(gb, sel, RPM, FMAX, modes_per_plane=MODES, basis="modes",
                         housing_mass_kg=10.0, min_relative=0.0)
    top = [max(ln.amplitude for ln in load.sensors[s].lines) for s in SENSORS]
    tr, _ = _knot_free(gb, sel, RPM, FMAX, MODES, "modes", 10.0, -1.0, "rest", 1e-5, 3, top)
    return tr, load.fundamental_hz


@pytest.fixture(scope="module")
def knot_case():
    """The 1 mm crack's knot-route prediction, a from-rest record of three long periods
    (Magnus, exact interpolated stiffness) and the record minus the knot route's steady
    state (the same model, its outputs at the knots)."""
    from floquet.longperiod.localforced import local_periodic_response
    from models.sensors import amm_outputs
    from validation.spectrum.faulted_knots import knot_load_system

    gb = _crack(1e-3)
    tr, f0 = _knot_prediction(gb)
    system, load, B, amm, _ = knot_load_system(gb, RPM, MODES, "modes")
    out = amm_outputs(amm, SENSORS, 1, 10.0)
    R = np.asarray(out.rows[0]).real
    P = 8192
    rec = from_rest_record(amm, R, out.derivative, periods=3, samples=P, fundamental_hz=f0)
    n = amm.n
    ss = local_periodic_response(system, load, rows=np.hstack([R[:, :n] @ B, R[:, n:] @ B]),
                                 tol=np.inf)
    Y = np.fft.fft(ss.y, axis=0) / ss.y.shape[0]
    k = np.rint(np.fft.fftfreq(ss.y.shape[0]) * ss.y.shape[0])
    Y = Y * (2j * np.pi * f0 * k[:, None]) ** np.asarray(out.derivative)[None, :]
    grid = np.zeros((P, len(SENSORS)), complex)
    keep = np.abs(k) < P // 2
    np.add.at(grid, k[keep].astype(int) % P, Y[keep])
    steady = np.real(np.fft.ifft(grid, axis=0) * P)
    return {"tr": tr, "rec": rec, "free": rec.y - np.tile(steady, (3, 1)), "gb": gb}


@pytest.mark.slow
def test_knot_route_free_lines_match_a_from_rest_record_and_half_the_crack_fails(knot_case):
    """As the series route's test (tests/test_spectrum_faulted_transient.py): 17-DOF model,
    1 mm crack on gear 1 at 1710 rpm; the record from rest minus the knot route's steady
    state, fitted from t1 = 0.06 s by the predicted lines (amplitudes free): the strongest
    six free lines at healthy harmonics and the six strongest fault sidebands of each sensor
    agree within 5 standard errors of the fit plus 1e-5 of the sensor's strongest line (the
    prediction's tolerance).  The knot route's lines for half the crack miss the fault
    sidebands of the same record by more than 10 standard errors and 30 % of the line.
    Measured: healthy-harmonic lines within 0.9 / 1.8 standard errors (1.5e-4 / 3.6e-4 of
    the strongest line: the fit's uncertainty), fault sidebands within 0.4 (1.3e-6 /
    8.7e-7); half the crack misses them by at least 50 standard errors and 148 %."""
    tr, rec, free = knot_case["tr"], knot_case["rec"], knot_case["free"]
    assert tr.success, tr.message
    assert tr.status.count("underflow") > 0
    half, _ = _knot_prediction(_crack(0.5e-3))
    check_free_lines_against_record(tr, half, rec, free, 0.06)


@pytest.mark.slow
def test_knot_route_agrees_with_the_series_route():
    """faulted_transient_spectrum on both routes (17-DOF model, 1 mm crack, 2 kHz, the two
    sensors and the stage 1 mesh force, whose knot-route lines convolve the interpolated
    stiffness's exact coefficients with the deflection's; the series route's integration
    at rtol 1e-7): the same modes left out, and every line above
    1e-5 of the sensor's strongest found on the other route under the same origin (mode
    number and harmonic), at the same frequency within 1e-4 Hz and the same amplitude within
    2e-5 of the strongest (the two routes' tolerances, 1e-5 each; the series' 4 kHz
    stiffness span moves the fault sidebands by ~1e-6): measured 1.5e-6 (deflection),
    6.5e-6 (housing), 8.2e-7 (mesh force), frequencies within 7e-6 Hz.  The steady
    state's lines (knot route vs harmonic balance) within the sum of the two estimates
    (measured 4.5e-8, estimates 1.4e-7 + 8.9e-7)."""
    from models.sensors import resolve
    from validation.spectrum.faulted_transient import faulted_transient_spectrum

    gb = _crack(1e-3)
    names = [*SENSORS, "stage1.force"]
    sel = resolve(gb, names)
    kw = dict(modes_per_plane=MODES, basis="modes", housing_mass_kg=10.0)
    kn = faulted_transient_spectrum(gb, sel, RPM, FMAX, **kw)
    se = faulted_transient_spectrum(gb, sel, RPM, FMAX, route="series", rtol=1e-7, **kw)
    assert kn.success and se.success, (kn.message, se.message)
    assert kn.details["free_route"] == "knots" and se.details["free_route"] == "series"
    assert kn.details["left_out_modes"] == se.details["left_out_modes"]
    for r in (kn, se):  # the estimate of the reported modes meets tol (a success)
        assert all(v <= 1e-5 for v in r.details["free_error_estimate"].values()), (
            r.details["free_error_estimate"])
    for nm in names:
        a = {ln.origin: ln for ln in kn.sensors[nm].lines}
        b = {ln.origin: ln for ln in se.sensors[nm].lines}
        top = max(ln.amplitude for ln in b.values())
        for x, y in ((a, b), (b, a)):
            for o, ln in x.items():
                if ln.amplitude < 1e-5 * top:
                    continue
                assert o in y, (nm, o, ln.amplitude / top)
                assert abs(ln.frequency_hz - y[o].frequency_hz) < 1e-4, (nm, o)
                lim = (kn.details["truncation_estimate"][nm]
                       + se.details["truncation_estimate"][nm]
                       if ln.kind in ("mesh", "forced") else 2e-5)
                assert abs(ln.amplitude - y[o].amplitude) <= lim * top, (
                    nm, o, abs(ln.amplitude - y[o].amplitude) / top)


def test_route_choice():
    """Knots by default with stiffness faults, and with a transmission-error fault on the
    cracked (tabulated) mesh; a runout on a mesh whose stiffness is a series keeps the
    series route (the knot route refuses it, one clear line); an unknown route is one
    clear ValueError."""
    from models import testbed
    from models.description.gearbox import gearbox_from_dict, gearbox_to_dict
    from models.sensors import resolve
    from validation.spectrum.faulted_transient import _route, faulted_transient_spectrum

    crack = dict(gear="gear1", type="crack", tooth=0, depth=1e-3)
    assert _route(_crack(1e-3), None) == "knots"
    d = gearbox_to_dict(testbed())
    d["faults"] = [crack, dict(gear="gear1", type="runout", tooth=0, amplitude=1e-6)]
    assert _route(gearbox_from_dict(d), None) == "knots"
    d["faults"] = [crack, dict(gear="gear3", type="runout", tooth=0, amplitude=1e-6)]
    gb = gearbox_from_dict(d)
    assert _route(gb, None) == "series"
    with pytest.raises(ValueError, match="stage2.*series"):
        faulted_transient_spectrum(gb, resolve(gb, SENSORS), RPM, FMAX, housing_mass_kg=10.0,
                                   modes_per_plane=MODES, basis="modes", route="knots")
    with pytest.raises(ValueError, match="route = 'hill'"):
        _route(_crack(1e-3), "hill")
