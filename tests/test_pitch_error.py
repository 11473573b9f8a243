"""Pitch errors (``type = "pitch_error"``) against independent computations.

A pitch error ``a`` on one tooth puts the unloaded gap ``a`` into that tooth's pairs while
they are in contact; the mesh's transmission error is the stiffness-weighted mean over the
pairs (:func:`models.gears.faults.transmission_error`), a pulse of ~1.6 mesh cycles once per
revolution of the faulty gear, with jumps where the faulty pair enters and leaves contact.
Every model evaluates it as the periodic linear interpolant of 256 samples per mesh cycle
(:class:`models.gears.transmission_error.MeshTransmissionError`; the harmonic balance by the
exact Fourier coefficients of that interpolant).

1. Frequency domain vs time domain (testbed, 23 DOF, 10 um on gear 3 tooth 5, f0 = 11.4 Hz):
   the spectrum command's lines up to 3 kHz (low-rank harmonic balance) against the DFT of
   the steady period of a long fourth-order Magnus integration
   (:mod:`validation.faults.integration`, every kink of the interpolants on its grid).
   Tolerance: the prediction's truncation estimate (H vs H/2) + the integration's error
   estimated by a coarser run, as H vs H/2: 4096 instead of 8192 samples per period (the
   point samples alias the interpolant's images onto the lines) on 12288 instead of 16384
   Magnus steps; the difference bounds the coarser run's error, so it over-estimates the
   finer one's (measured: the step error alone, by halving every step, is < 1e-7).
   Measured: 4.8e-7 / 1.7e-7 of the strongest line (deflection / housing; integration
   estimate ~2.2e-6, truncation 2e-9); with the exact profile instead of the interpolant in
   the integration (as it was) 2.6e-3 for the housing, first order in the step.  Negative
   controls: the prediction for tooth 6 and for the opposite sign fail (1.0e-2 to 0.15).
2. Closed form (a stiff single pair, constant mesh stiffness k, 300 rpm): the load rotor
   (1e7 kg m^2) stands still at the fault's lines and the pinion speed is held, so
   quasi-statically the mesh force is ``F = k_s e`` with the series stiffness ``k_s`` of
   the mesh and the structure (:func:`test_exudyn_faults._series_stiffness`, 0.28 k), and
   the loaded transmission error (the bodies' deflection ``u``, ``F = k (u + e)``) is
   ``u = -(1 - k_s / k) e``: the prescribed profile scaled by the structure's share of the
   compliance (``u = -e`` for a mesh much stiffer than the structure).  Line by line
   (harmonics 2..12 of the 2.5 Hz revolution, 5-30 Hz) within the dynamic corrections
   ``2 (f / f_1)^2`` (first elastic mode f_1 = 1.30 kHz) and ``2 (f_r / f)^2`` (the load
   rotor's 0.04 Hz rigid-body mode).  The profile's coefficients are integrated directly
   from the model's function (not the harmonic balance's formula).  Against the exact
   (not interpolated) profile within that plus the interpolation floor ``mean |e_exact -
   e_interp|``, which bounds the difference of every coefficient (1.8e-3 of the strongest
   line; the coefficients differ by 5.5e-4 of it: the model's 256 samples per mesh cycle
   smear each jump over one sample interval).  Negative controls: the closed form of
   tooth 6, of the opposite sign and of half the amplitude fail (>= 4300x the bound).
3. Exudyn modal vs AMM (the testbed, 5 um on gear 1 tooth 5, 10 ms from the static start,
   as :func:`test_exudyn_faults.test_faulted_testbed_exudyn_modal_converges_to_amm`; on the
   stiff pair the pulse's jumps ring its 94 kHz top mode, which generalized-alpha at any
   affordable step damps: no convergence regime): the same equations (same Ritz basis,
   same stiffness and transmission-error functions), so the difference of the stage-1
   deflection and force histories is the integrators' error: Exudyn's generalized-alpha,
   second order in the step (LSODA at rtol 1e-7 is far below it); within 1.5x its
   Richardson estimate ``4/3 |x(h) - x(h/2)|`` (measured 0.06 / 0.14 of the fault's
   effect at h = 5 us), and h/2 closer by more than 2.5x (measured 3.2x).  Negative
   control: the pitch error on tooth 6 is off by more than 3x the step error (1.3 / 1.8).
"""

from __future__ import annotations

import numpy as np
import pytest
from test_exudyn_faults import TEETH_G, _series_stiffness, _stiff_pair
from test_spectrum_faulted import BASIS, SENSORS, _check_against_integration, _faulted

from models.description.gearbox import gearbox_from_dict, gearbox_to_dict
from models.gears.faults import transmission_error
from models.gears.transmission_error import mesh_transmission_error
from models.sensors import amm_outputs
from validation.amm.model import build_amm
from validation.faults.integration import integrate_to_steady_state
from validation.spectrum.healthy import predict_spectrum

A_PITCH = 1e-5  # m


def _pitch(tooth=5, amplitude=A_PITCH, gear="gear3"):
    return _faulted([dict(gear=gear, type="pitch_error", tooth=tooth, amplitude=amplitude)])


def _line_amplitudes(ip, amm, kmax):
    out = amm_outputs(amm, SENSORS, 1)
    R = np.asarray(out.rows[0]).real
    return 2 * np.abs(ip.harmonics(R[:, :amm.n].T, R[:, amm.n:].T)[1:kmax + 1])


@pytest.mark.slow  # ~8 s: Magnus integrations of 12288 and 16384 steps per period
def test_pitch_error_lines_match_a_long_integration_and_wrong_tooth_or_sign_fail():
    gb = _pitch()
    amm = build_amm(gb, 3, BASIS, fix_motor=True)
    pred = predict_spectrum(gb, SENSORS, basis=BASIS, fmax_hz=3000.0)
    assert pred.success, pred.message
    assert pred.fundamental_hz == pytest.approx(11.4, rel=1e-12)
    # 4096 samples: 12288 steps (the 256 kinks per stage-2 mesh cycle); 8192: 16384
    coarse = integrate_to_steady_state(amm, samples=4096)
    fine = integrate_to_steady_state(amm, samples=8192)
    assert fine.transient < 1e-10 and coarse.steps_per_period < fine.steps_per_period
    kmax = max(ln.harmonic for s in pred.sensors.values() for ln in s.lines)
    Af, Ac = (_line_amplitudes(ip, amm, kmax) for ip in (fine, coarse))
    errs = _check_against_integration(gb, pred, fine, amm)
    est = pred.details["truncation_estimate"]
    limits = {}
    for i, nm in enumerate(SENSORS):
        top = max(ln.amplitude for ln in pred.sensors[nm].lines)
        # the coarser run's aliasing + step error, over-estimating the finer run's
        integ = float(np.max(np.abs(Af[:, i] - Ac[:, i]))) / top
        assert integ < 1e-4, (nm, integ)
        limits[nm] = est[nm] + integ
        assert errs[nm] <= limits[nm], (nm, errs[nm], est[nm], integ)
    # the pulse is seen: a gear-3 shaft-order sideband at >= 10 % of the strongest housing
    # line (measured: it is the strongest, 3x the stage-1 mesh line)
    side = [ln for ln in pred.sensors[SENSORS[1]].lines if ln.kind == "sideband"]
    assert side and side[0].amplitude > 0.1 * pred.sensors[SENSORS[1]].lines[0].amplitude
    # negative controls: the wrong tooth (each sideband turned by j 2 pi / 48 against the
    # healthy lines it adds to), the wrong sign (measured 1.0e-2..0.15; half the error:
    # 5e-3..1.0, checked in the closed form below)
    for wrong in (_pitch(tooth=6), _pitch(amplitude=-A_PITCH)):
        bad = _check_against_integration(gb, predict_spectrum(wrong, SENSORS, basis=BASIS,
                                                              fmax_hz=3000.0), fine, amm)
        assert all(bad[nm] > 10 * limits[nm] for nm in SENSORS), (bad, limits)


# --------------------------------------------------------------- closed form, stiff pair
CF_RPM = 300.0  # gear revolution 2.5 Hz, mesh 100 Hz: the low lines are quasi-static
CF_AMPLITUDE = 5e-6  # m
CF_LINES = np.arange(2, 13)  # harmonics of the revolution, 5-30 Hz


def _pair(tooth=5, amplitude=CF_AMPLITUDE):
    d = gearbox_to_dict(_stiff_pair([{"gear": "g", "type": "pitch_error", "tooth": tooth,
                                      "amplitude": amplitude}]))
    d["operating"]["speed_rpm"] = CF_RPM
    return gearbox_from_dict(d)


def _profile_coefficients(gb, lines):
    """Fourier coefficients of the mesh's transmission error as the model evaluates it
    (:class:`models.gears.transmission_error.MeshTransmissionError`) at harmonics ``lines`` of the
    gear's revolution (TEETH_G mesh cycles), integrated directly by the trapezoidal rule on
    a grid holding the interpolant's nodes (8 points per sample interval)."""
    per = 256 * 8
    n = TEETH_G * per
    e = mesh_transmission_error(gb, 0).value(np.arange(n) / per)
    return np.fft.fft(e)[np.asarray(lines)] / n


def _exact_profile(gb, lines, window, per=256 * 32):
    """The exact profile (:func:`models.gears.faults.transmission_error`, jumps included) and the
    interpolant by the midpoint rule on ``per`` points per mesh cycle over ``window`` (mesh
    cycles; both are zero outside it): their coefficients at ``lines`` and ``mean |e_exact
    - e_interp|`` over the revolution."""
    p = window[0] + (np.arange(int((window[1] - window[0]) * per)) + 0.5) / per
    ex = transmission_error(gb, 0, p)
    ei = mesh_transmission_error(gb, 0).value(p)
    assert ex[0] == ex[-1] == ei[0] == ei[-1] == 0.0
    ph = np.exp(-2j * np.pi * np.outer(np.asarray(lines), p) / TEETH_G)
    n = TEETH_G * per
    return ph @ ex / n, np.sum(np.abs(ex - ei)) / n


@pytest.fixture(scope="module")
def pitch_pair():
    from validation.faults.steady import long_fundamental_hz, steady_state, transmission_error_force

    gb = _pair()
    amm = build_amm(gb, 3, fix_motor=True)
    f0 = long_fundamental_hz(amm)
    assert f0 == pytest.approx(CF_RPM / 60 / 2, rel=1e-12)  # the gear's revolution
    r = steady_state(amm, max_frequency_hz=20000.0)
    H = (r.harmonics.size - 1) // 2
    j = CF_LINES
    w = 2 * np.pi * f0 * j
    u = r.U[H + j, 0]  # bodies' deflection along the line of action
    k, c = amm.mesh_models[0].mean, amm.mesh_damping[0]
    ke = transmission_error_force(amm, 0, int(j.max()))
    F = (k + 1j * w * c) * u + np.array([ke[int(m)] for m in j])  # F = k (u + e) + c u'
    fr = amm.natural_frequencies().frequencies_hz
    return gb, amm, f0 * j, u, F, fr[0], np.min(fr[1:])


def test_pitch_error_quasi_static_force_and_transmission_error_closed_form(pitch_pair):
    gb, amm, f, u, F, f_rigid, f1 = pitch_pair
    k = amm.mesh_models[0].mean
    ks = _series_stiffness(gb)
    assert 0.2 < ks / k < 0.4 and f_rigid < 0.1 and f1 > 1000
    bound = 2 * (f / f1) ** 2 + 2 * (f_rigid / f) ** 2  # per line, relative

    def worst(e, F=F, u=u):  # the larger of the force and deflection misfits / bound
        return max(np.max(np.abs(F / (ks * e) - 1) / bound),
                   np.max(np.abs(u / (-(1 - ks / k) * e) - 1) / bound))

    e = _profile_coefficients(gb, CF_LINES)
    assert np.min(np.abs(e)) > 0.1 * np.max(np.abs(e))  # no line near a zero
    assert worst(e) < 1, worst(e)  # measured 0.45 (force), 0.17 (deflection)
    # the exact profile (jumps where the pair enters and leaves contact): the interpolation
    # floor mean|e_exact - e_interp| bounds each coefficient's difference.  Tooth 5's pairs
    # are in contact within mesh cycles 4..8 of the revolution only
    samples = np.asarray(mesh_transmission_error(gb, 0).pitch_samples)
    on = np.flatnonzero(samples) / 256
    assert on.min() > 4 and on.max() < 8
    ex, floor = _exact_profile(gb, CF_LINES, (4, 8))
    assert np.max(np.abs(ex - e)) <= floor
    assert floor < 3e-3 * np.max(np.abs(e))  # measured 1.8e-3 (difference 5.5e-4)
    top = np.max(np.abs(ks * ex))
    assert np.max(np.abs(F - ks * ex)) <= top * np.max(bound) + ks * floor
    # negative controls: the closed form of the wrong tooth, the wrong sign, half the error
    for wrong in (_pair(tooth=6), _pair(amplitude=-CF_AMPLITUDE),
                  _pair(amplitude=CF_AMPLITUDE / 2)):
        assert worst(_profile_coefficients(wrong, CF_LINES)) > 100, wrong.faults  # >= 4300


# --------------------------------------------------------------- Exudyn modal vs AMM
EX_FAULTS = [{"gear": "gear1", "type": "pitch_error", "tooth": 5, "amplitude": 5e-6}]


def test_pitch_error_exudyn_modal_converges_to_amm_and_wrong_tooth_fails():
    pytest.importorskip("exudyn")
    from test_exudyn_faults import DURATION, STEP, _testbed

    from models.exudyn.build import simulate_exudyn
    from validation.amm.simulate import simulate

    ra = simulate(build_amm(_testbed(EX_FAULTS), 3, fix_motor=True), DURATION, dt_out=5e-5,
                  rtol=1e-7)
    rh = simulate(build_amm(_testbed([]), 3, fix_motor=True), DURATION, dt_out=5e-5)
    e1, e2 = (simulate_exudyn(_testbed(EX_FAULTS), "modal", duration=DURATION, step=h)
              for h in (STEP, STEP / 2))
    ew = simulate_exudyn(_testbed([dict(EX_FAULTS[0], tooth=6)]), "modal",
                         duration=DURATION, step=STEP)
    i, m = 0, "stage1"  # the faulty mesh
    assert ra.mesh_names[i] == m
    np.testing.assert_allclose(e1["mesh_transmission_error"][m], ra.te_mesh[:, i], rtol=0,
                               atol=1e-15)
    assert np.max(ra.te_mesh[:, i]) > 0.5 * EX_FAULTS[0]["amplitude"]  # the pulse is in
    for key, amm_key in (("mesh_deflection", "u_mesh"), ("mesh_force", "f_mesh")):
        a, healthy = getattr(ra, amm_key)[:, i], getattr(rh, amm_key)[:, i]
        effect = np.max(np.abs(a - healthy))
        assert effect > 3 * np.std(healthy)  # the pitch error dominates the vibration

        def dist(x, a=a, effect=effect):
            return np.max(np.abs(x - a)) / effect

        x1, x2 = e1[key][m], e2[key][m]
        step_err = 4 / 3 * np.max(np.abs(x1 - x2)) / effect
        assert dist(x1) < 1.5 * step_err, (key, dist(x1), step_err)  # measured 0.06, 0.14
        assert dist(x2) < dist(x1) / 2.5, (key, dist(x1), dist(x2))  # measured 3.2x
        assert dist(ew[key][m]) > 3 * step_err, (key, dist(ew[key][m]), step_err)
