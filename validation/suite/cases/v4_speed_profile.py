"""V4: a motor speed ramp, frame by frame against the Floquet prediction at the frame's speed.

The linear variant of V3 (no backlash, no mesh damping) runs from rest under a motor speed
ramp from 60 % of the operating speed to the operating speed, then steady.  Model: the
project default, the AMM on the enriched basis (``models.shaft_basis.DEFAULT_BASIS``)
reduced to the modes of its mean system below ``validation.analyses.FLOQUET_CUTOFF_HZ``
(6 kHz) plus the static correction of the modes left out; simulation
(:func:`validation.amm.ramp.simulate_reduced`: trapezoidal rule, 8 steps per 50 us
sample, the mesh phase following the integral of the speed, the ramp's inertial load
included) and prediction (:func:`validation.spectrum.healthy.predict_spectrum`, transient from rest,
the same reduction) use that same model, which is what this case compares: the Floquet
lines at the frame's speed against the response under a changing speed.  The prediction is
computed at a few speeds over the ramp and interpolated linearly in speed to each frame's
speed; the interpolation error is bounded by the second difference over the computed speeds
(tracks whose bound exceeds a quarter bin are not checked).  Checks, every frame:

* mesh tracks: the spectrogram ridge of each mesh's deflection within +-8 % of the
  predicted mesh line (the Floquet forced line ``h_i f0`` at the frame's speed) lies on it
  within half the frame resolution plus the track's drift across the frame;
* Floquet tracks (basis lines and sidebands ``f_k + j f0``) of stage 1's mesh deflection,
  where the sidebands ``mode 1 +- (mesh harmonic) f0`` carry half the mesh line's amplitude
  (the housing acceleration beside stage 1's driven gear was tried: it sees the bending
  modes 6-8, 714-893 Hz, which ring after the mesh lines sweep through them, and their
  free response, absent from the quasi-stationary prediction, pulls the ridges of mode 1's
  sidebands there by up to 11 Hz: not a fair check of the prediction).  A sideband
  ``f_k + j f0`` moves with ``j df0/dt``; under the ramp it is smeared over more bins
  than separate it from the mesh line ``h f0`` it rides on (``f_k`` = 40 Hz for mode 1).
  So each line is checked in the signal demodulated by its own order, ``x(t) exp(-2 pi i j
  phi0(t))`` with ``phi0`` the predicted f0-phase (the
  integral of the predicted speed): there the line stands still at ``f_k``, the mesh
  harmonic ``j`` at 0 Hz, every other component ``m`` moves at ``(m - j) df0/dt``.  A line is
  checked in a frame when its predicted amplitude (weighted by its decay since the start)
  is at least 3 x what leaks onto its side bins from every other predicted component (free
  lines, forced lines, both signs, Hann sidelobe envelope at the distance less both drifts
  across the frame) plus the frame's floor (median demodulated amplitude), i.e. a
  contamination ratio ``eps <= 1/3``.  Tolerance: the interpolated estimator's error for
  that ``eps`` (parabola through the log amplitudes of three Hann bins: 0.016 bin alone,
  at most ``0.02 + 0.6 eps`` bin with a neighbour whose leakage on the side bins is ``eps``
  of the line's, measured over offsets, distances and phases) plus the line's own drift
  across the frame in the demodulated signal plus the interpolation bound plus the
  trapezoidal period error.  Frames holding a corner of the speed profile are skipped (the
  step in the inertial load starts a new free response there), and so are lines within 3
  bins of a basis frequency that a forced line (>= 1 % of the strongest) has swept through
  until that mode's ringing has decayed by a factor 100 (resonance passage: a free
  response of unknown amplitude, not part of the quasi-stationary prediction; measured:
  mode 6 at 714 Hz rings after stage 1's mesh line passes it and pulls the ridge of
  mode 1 + 5 f0 in the housing acceleration by 11 Hz).  At least 5 sideband
  checks per sensor are required (the check is about sidebands, not only basis lines);
* the Campbell diagram (Hill, matrix reused over speeds) of the same reduced model, and
  the stability map (largest growth rate over speed and mesh-stiffness variation, on a
  grid refined to 1 rpm around the resonances) of the default model's modes below 2.5
  kHz (:mod:`validation.suite.cases.v4_map`, which says why not the 6 kHz reduction);
  the testbed's operating point must be stable.

A prediction made for another speed profile fails the mesh and Floquet track checks.
"""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from floquet import hill
from floquet.reduction import reduce_modal
from floquet.stability import campbell
from models.description.gearbox import Gearbox, SpeedProfile, with_value
from models.sensors import amm_outputs
from models.shaft_basis import DEFAULT_BASIS
from validation.amm.drive import motor_held
from validation.amm.model import build_amm
from validation.amm.ramp import period_error_hz, reduced_basis, simulate_reduced
from validation.analyses import FLOQUET_CUTOFF_HZ
from validation.figures import pyplot, save
from validation.spectrum.healthy import predict_spectrum
from validation.spectrum.sampled import spectrogram
from validation.suite.cases.base import CaseResult, Check, check_max
from validation.suite.cases.v3_spectra import linear_variant
from validation.suite.cases.v4_map import condensed_system, growth_map, speed_grid, stability_figure

TITLE = "V4 Speed ramp: every frame against the Floquet prediction at its speed"

#: (ramp, steady) durations (s), quick and full.
DURATIONS = {True: (0.6, 0.3), False: (1.2, 0.4)}

#: Frame length (s) of the Floquet-track check: 10 Hz bins separate mode 1's sidebands
#: (40 Hz off the mesh line) by 4 bins.
TRACK_WINDOW_S = 0.1

#: Steps of the trapezoidal rule per output sample.
SUBSTEPS = 8

#: Largest contamination ratio of a checked line, and the estimator's error model (bins).
EPS_MAX = 1.0 / 3.0
EST_BIAS_BINS, EST_EPS_BINS = 0.02, 0.6


def ramp_profile(rpm1: float, quick: bool, start_fraction: float = 0.6) -> SpeedProfile:
    """The V4 ramp: ``start_fraction`` of ``rpm1`` to ``rpm1``, then steady."""
    t_ramp, t_steady = DURATIONS[quick]
    return SpeedProfile((0.0, t_ramp, t_ramp + t_steady),
                        (start_fraction * rpm1, rpm1, rpm1))


def track_sensors(gb: Gearbox) -> list[str]:
    """Stage 1's mesh deflection (the Floquet-track sensor, see the module docstring)."""
    return [f"{gb.meshes[0].name}.deflection"]


def _predictions(lin: Gearbox, rpms, fmax: float, sensors, cutoff):
    """Lines of each sensor at each speed: ``{sensor: (free, forced)}`` with free =
    {(mode, harmonic): (signed f_k + j f0 (ns,), amplitude (ns,), decay (ns,))} and forced =
    {harmonic: amplitude (ns,)}."""
    out = {nm: ({}, {}) for nm in sensors}
    ns = len(rpms)
    for i, r in enumerate(rpms):
        res = predict_spectrum(with_value(lin, "operating.speed_rpm", float(r)), sensors,
                               excitation="transient", initial="rest", fmax_hz=fmax,
                               min_relative=0.0, cutoff_hz=cutoff)
        fb = np.asarray(res.basis_frequencies_hz)
        for nm in sensors:
            free, forced = out[nm]
            for ln in res.sensors[nm].lines:
                if ln.kind not in ("basis", "sideband"):
                    forced.setdefault(ln.harmonic, np.zeros(ns))[i] = ln.amplitude
                    continue
                d = free.setdefault((ln.mode, ln.harmonic), np.full((3, ns), np.nan))
                d[:, i] = (fb[ln.mode - 1] + ln.harmonic * res.fundamental_hz,
                           ln.amplitude, ln.decay_rate)
    for nm in sensors:
        free, forced = out[nm]
        out[nm] = ({k: v for k, v in free.items() if np.all(np.isfinite(v))}, forced)
    return out


#: The last simulation of :func:`_simulate`, by its inputs.
_SIM_CACHE: dict = {}


def _simulate(lin: Gearbox, prof: SpeedProfile, cutoff: float, fs: float, step):
    """The reduced AMM of ``lin`` under the speed profile ``prof`` and its simulation
    (trapezoidal, :data:`SUBSTEPS` steps per sample): ``(amm, T, lowest dropped Hz,
    result)``.  The last one is kept: a run with another prediction (gearbox or profile)
    simulates the same system, and gets the same arrays back."""
    key = (lin, prof, cutoff, fs, SUBSTEPS)  # the description itself: its repr is a summary
    try:
        hit = _SIM_CACHE.get(key)
    except TypeError:  # a description holding an unhashable value: not kept
        hit, key = None, None
    if hit is not None:
        return hit
    lin_p = replace(lin, operating=replace(lin.operating, profile=prof))
    amm = build_amm(lin_p, 3, fix_motor=motor_held(lin))
    T, dropped = reduced_basis(amm, cutoff)
    t_end = prof.times_s[-1]
    step(f"V4: simulating the speed profile {prof.speeds_rpm[0]:g} -> {prof.speeds_rpm[-1]:g} "
         f"rpm ({t_end:g} s, {amm.n} DOF reduced to {T.shape[1]} at {cutoff:g} Hz)")
    res = simulate_reduced(amm, T, prof, t_end, 1.0 / fs, substeps=SUBSTEPS,
                           lowest_dropped_hz=dropped)
    _SIM_CACHE.clear()
    if key is not None:
        _SIM_CACHE[key] = (amm, T, dropped, res)
    return amm, T, dropped, res


def _frames(x, fs, window, hop):
    """Frame start indices and centre times of a record (no padding)."""
    n = int(round(window * fs))
    starts = np.arange(0, x.size - n + 1, int(round(hop * fs)))
    return starts, (starts + 0.5 * n) / fs, n


def _demodulated_spectra(x, fs, starts, n, phase):
    """Two-sided amplitude spectra (2 |X| / sum w) of each frame of
    ``detrend_linear(x) exp(-2 pi i phase)``: (f (n,), A (n, n_frames))."""
    import scipy.signal

    w = np.hanning(n)
    segs = np.stack([scipy.signal.detrend(x[s:s + n], type="linear") for s in starts], 1)
    ph = np.stack([phase[s:s + n] for s in starts], 1)
    X = np.fft.fft(segs * np.exp(-2j * np.pi * ph) * w[:, None], axis=0)
    return np.fft.fftfreq(n, 1 / fs), 2 * np.abs(X) / w.sum()


def _side_leakage(d):
    """Hann leakage onto the nearer side bin of a line ``d`` bins away, relative to that
    side bin's own level (half the line's): ``2 x envelope(|d| - 1)``."""
    return 2.0 * _hann_leakage(np.abs(d) - 1.0)


def run(gb: Gearbox, quick: bool = False, out: Path | None = None, progress=None,
        prediction_gearbox: Gearbox | None = None,
        prediction_profile: SpeedProfile | None = None, sweeps: bool = True) -> CaseResult:
    """Run V4.  ``prediction_gearbox`` / ``prediction_profile`` (default: the simulated
    ones) give the predicted tracks: a wrong one makes the track checks fail;
    ``sweeps=False`` skips the Campbell diagram and the stability map."""
    t0 = time.perf_counter()
    step = progress or (lambda msg: None)
    lin = linear_variant(gb)
    rpm1 = gb.operating.speed_rpm
    prof = ramp_profile(rpm1, quick)
    rpm0 = prof.speeds_rpm[0]
    cutoff = FLOQUET_CUTOFF_HZ
    fs = 20000.0
    amm, T, dropped, res = _simulate(lin, prof, cutoff, fs, step)
    h_step = 1.0 / fs / SUBSTEPS
    sensors = track_sensors(lin)
    rows = np.asarray(amm_outputs(amm, sensors, 1).rows[0]).real
    n = amm.n
    sig = {nm: res.x @ rows[i, :n] + res.v @ rows[i, n:] for i, nm in enumerate(sensors)}
    window = 0.05 if quick else 0.1
    tf, ff, _ = spectrogram(res.u_mesh[:, 0], fs, window)
    df = ff[1] - ff[0]
    pgb = linear_variant(prediction_gearbox) if prediction_gearbox is not None else lin
    pprof = prediction_profile if prediction_profile is not None else prof
    speed = pprof.speed_rpm(tf)
    pred_amm = build_amm(pgb, 3, fix_motor=motor_held(pgb))
    f0_per_rpm = pred_amm.fundamental_hz / pred_amm.speed_rpm
    ns = 3 if quick else 5
    lo, hi = min(pprof.speeds_rpm), max(pprof.speeds_rpm)
    rpms = np.linspace(lo, hi, ns)
    fmax = 2000.0
    step(f"V4: Floquet predictions at {ns} speeds {lo:g}..{hi:g} rpm")
    preds = _predictions(pgb, rpms, fmax, sensors, cutoff)
    mesh_h = np.asarray(pred_amm.harmonics)
    dspeed = np.gradient(pprof.speed_rpm(tf), tf)  # rpm/s at the frames
    checks, figs = [], []
    # mesh tracks: the Floquet forced line h_i f0 at the frame's speed
    for i, name in enumerate(amm.mesh_names):
        pred = mesh_h[i] * f0_per_rpm * speed
        drift = np.abs(mesh_h[i] * f0_per_rpm * dspeed) * window / 2
        _, _, Zm = spectrogram(res.u_mesh[:, i], fs, window)
        errs = [abs(_ridge(ff, Zm[:, k], np.abs(ff - pred[k]) <= 0.08 * pred[k]) - pred[k])
                / (df / 2 + drift[k]) for k in range(tf.size)]
        checks.append(check_max(f"mesh_track[{name}]", errs, 1.0,
                                "|ridge of the mesh deflection's spectrogram (+-8 % band) - "
                                "Floquet mesh line at the frame's speed| / (half the frame "
                                "resolution + drift within the frame), every frame",
                                {"frames": int(tf.size), "resolution_hz": float(df)}))
    # Floquet tracks, each in the signal demodulated by its own order
    tw = TRACK_WINDOW_S
    t_grid = res.t
    phi0 = f0_per_rpm * np.asarray(pprof.angle(t_grid)) * 60.0 / (2 * np.pi)  # f0 cycles
    corners = np.asarray(prof.times_s[1:-1] if len(prof.times_s) > 2 else [], float)
    track_info = {}
    for nm in sensors:
        free, forced = preds[nm]
        c, info = _floquet_track_check(nm, sig[nm], fs, tw, phi0, pprof, f0_per_rpm, rpms,
                                       free, forced, corners, fmax, h_step, period_error_hz)
        checks.append(c)
        track_info[nm] = info
    if out is not None:
        figs.append(_spectrogram_figure(Path(out), res, sig, sensors, fs, tw, pprof,
                                        mesh_h, f0_per_rpm, track_info, fmax))
    checks = [Check(c.name, c.passed, c.criterion, c.values, tuple(figs)) for c in checks]
    if sweeps:
        full = amm.to_periodic_system()
        system = reduce_modal(full, cutoff).system
        f_ref = amm.natural_frequencies().frequencies_hz[:12]
        orders = amm.mesh_orders
        sweep_checks, sweep_figs = _sweeps((system, full), rpm0, rpm1, f0_per_rpm, f_ref,
                                           orders, 12, quick, out, step,
                                           100.0 * lin.meshes[0].stiffness.variation)
        checks += sweep_checks
        figs += sweep_figs
    notes = __doc__.split("\n", 1)[1].strip() + (
        f"\n\nModel: {amm.n} DOF ({DEFAULT_BASIS} basis) reduced to "
        f"{T.shape[1]} at {cutoff:g} Hz (lowest mode left out {dropped:.0f} Hz); "
        f"trapezoidal step {h_step * 1e6:.2f} us; Floquet-track frames {tw:g} s "
        f"({1 / tw:g} Hz bins, 75 % overlap); predictions at {ns} speeds.")
    return CaseResult("V4", TITLE, tuple(checks), tuple(figs), notes=notes,
                      wall_time_s=time.perf_counter() - t0)


def _ringing_passages(free, forced, pprof, rpms, speed, tc, half, f0_per_rpm):
    """Resonance passages: a forced line (>= 1 % of the sensor's strongest) sweeping
    through a basis frequency leaves the mode ringing, a free response the quasi-stationary
    prediction does not contain (amplitude unknown); lines within 3 bins of a ringing mode
    (less both drifts) are not checked until it has decayed by 100.

    Returns ``(RF, RT, RS)``: per passage the mode's frequency at the frames (np, nf) Hz,
    the passage time (np,) s and the mode's decay rate (np,) 1/s."""
    strong = [h for h in forced if forced[h].max() >= 0.01 * max(
        (v.max() for v in forced.values()), default=0.0)]
    tt = np.linspace(0.0, float(tc[-1] + half), 4001)
    f0t = f0_per_rpm * pprof.speed_rpm(tt)
    ringing = []  # (f_m at the frames (nf,), t_passage, decay)
    for (_mode, j), v in free.items():
        if j != 0:
            continue
        fm = np.interp(pprof.speed_rpm(tt), rpms, v[0])
        for h in strong:
            sgn = np.sign(h * f0t - fm)
            idx = np.flatnonzero(sgn[1:] != sgn[:-1])
            if idx.size:
                ringing.append((np.interp(speed, rpms, v[0]), float(tt[idx[0]]),
                                float(np.mean(v[2]))))
    RF = np.array([r[0] for r in ringing]).reshape(len(ringing), tc.size)
    RT = np.array([r[1] for r in ringing])
    RS = np.array([r[2] for r in ringing])
    return RF, RT, RS


def _floquet_track_check(nm, x, fs, tw, phi0, pprof, f0_per_rpm, rpms, free, forced,
                         corners, fmax, h_step, period_error_hz):
    """The Floquet-track check of one sensor (see the module docstring)."""
    starts, tc, n = _frames(x, fs, tw, tw / 4)
    dfb = fs / n
    speed = pprof.speed_rpm(tc)
    f0 = f0_per_rpm * speed
    df0dt = np.abs(f0_per_rpm * np.gradient(speed, tc)) if tc.size > 1 else np.zeros(1)
    half = tw / 2
    keys = list(free)
    if not keys:
        return Check(f"floquet_tracks[{nm}]", False, "no predicted free lines", {}), {}
    SF = np.array([np.interp(speed, rpms, free[k][0]) for k in keys])  # signed, (nl, nf)
    A = np.array([np.interp(speed, rpms, free[k][1]) for k in keys])
    Sg = np.array([np.interp(speed, rpms, free[k][2]) for k in keys])
    J = np.array([j for _, j in keys], float)
    FK = SF - J[:, None] * f0  # f_k at the frame
    # f_k's change across the frame (the line's drift in its own demodulated signal)
    fk_lo = np.array([np.interp(pprof.speed_rpm(tc - half), rpms, free[k][0]) for k in keys])
    fk_hi = np.array([np.interp(pprof.speed_rpm(tc + half), rpms, free[k][0]) for k in keys])
    own_drift = np.abs((fk_hi - J[:, None] * f0_per_rpm * pprof.speed_rpm(tc + half))
                       - (fk_lo - J[:, None] * f0_per_rpm * pprof.speed_rpm(tc - half))) / 2
    interp = np.array([np.max(np.abs(np.diff(free[k][0], 2)), initial=0.0) for k in keys])
    vis = A * np.exp(-Sg * tc[None, :])
    hj = np.array(sorted(forced), float)
    AF = np.array([np.interp(speed, rpms, forced[int(j)]) for j in hj]).reshape(hj.size, -1)
    RF, RT, RS = _ringing_passages(free, forced, pprof, rpms, speed, tc, half, f0_per_rpm)
    floors = {}
    errs, worst, used = [], [], []
    skipped_ringing = 0
    checked = np.zeros((len(keys), tc.size), bool)
    at_corner = np.array([bool(np.any(np.abs(corners - t) < half)) for t in tc])
    skipped_corner = int(at_corner.sum())
    skipped_interp = int(np.sum(interp > 0.25 * dfb))
    spectra = {}
    for li, (mode, j) in enumerate(keys):
        if interp[li] > 0.25 * dfb:
            continue
        if j not in spectra:
            spectra[j] = _demodulated_spectra(x, fs, starts, n, j * phi0)
            fgrid, Z = spectra[j]
            floors[j] = np.median(Z[np.abs(fgrid) <= fmax], axis=0)
        fgrid, Z = spectra[j]
        for k in range(tc.size):
            if at_corner[k]:
                continue
            if not (2 * dfb < abs(SF[li, k]) < fmax - 2 * dfb) or vis[li, k] <= 0:
                continue
            # every other component in this demodulated frame: frequency, amplitude, order
            fr = np.concatenate([SF[:, k] - j * f0[k], -SF[:, k] - j * f0[k],
                                 (hj - j) * f0[k], (-hj - j) * f0[k]])
            am = np.concatenate([vis[:, k], vis[:, k], AF[:, k], AF[:, k]])
            order = np.concatenate([J - j, -J - j, hj - j, -hj - j])
            fr[li] = np.nan  # the line itself
            drift = np.abs(order) * df0dt[k] * half
            d = (np.abs(fr - FK[li, k]) - drift - own_drift[li, k]) / dfb
            leak = np.nansum(np.where(np.isfinite(d), am * _side_leakage(np.maximum(d, 0.0)),
                                      0.0))
            floor = floors[j][k]
            if vis[li, k] < 3 * floor:
                continue
            if RF.size:
                active = (RT < tc[k] + half) & ((tc[k] - half - RT) * RS < np.log(100.0))
                dr = (np.abs(RF[:, k] - j * f0[k] - FK[li, k]) - abs(j) * df0dt[k] * half
                      - own_drift[li, k]) / dfb
                if np.any(active & (dr < 3.0)):
                    skipped_ringing += 1
                    continue
            eps = (leak + floor) / vis[li, k]
            if eps > EPS_MAX:
                continue
            band = np.abs(fgrid - FK[li, k]) <= dfb + own_drift[li, k]
            order_idx = np.argsort(fgrid)
            fpk = _ridge(fgrid[order_idx], Z[order_idx, k], band[order_idx])
            tol = ((EST_BIAS_BINS + EST_EPS_BINS * eps) * dfb + own_drift[li, k]
                   + interp[li] + float(period_error_hz(abs(SF[li, k]), h_step)))
            e = abs(fpk - FK[li, k]) / tol
            errs.append(e)
            checked[li, k] = True
            used.append((mode, j))
            worst.append((e, float(tc[k]), mode, j, float(SF[li, k]),
                          float(fpk + j * f0[k])))
    n_side = sum(1 for _, j in used if j != 0)
    base = check_max(f"floquet_tracks[{nm}]", errs, 1.0,
                     "|ridge - predicted free line| / tolerance in the signal demodulated by "
                     "the line's order (tolerance: interpolated estimator's error for the "
                     "line's contamination eps <= 1/3 + drift + interpolation bound + "
                     "integrator period error), every frame where the line stands out",
                     {"checked": len(errs), "sidebands_checked": n_side,
                      "frames_with_a_check": int(checked.any(axis=0).sum()),
                      "frames": int(tc.size),
                      "lines": sorted({f"mode {m} {j:+d} f0" for m, j in used}),
                      "resolution_hz": float(dfb),
                      "speeds_computed": [float(r) for r in rpms],
                      "worst": [f"t={w[1]:.3f} s mode {w[2]} {w[3]:+d} f0: {abs(w[4]):.1f} "
                                f"Hz predicted, ridge {abs(w[5]):.1f} Hz ({w[0]:.2f} tol)"
                                for w in sorted(worst, reverse=True)[:3]],
                      "frames_at_profile_corners_skipped": skipped_corner,
                      "tracks_not_checked_interpolation": skipped_interp,
                      "skipped_near_resonance_ringing": skipped_ringing})
    ok = base.passed and n_side >= 5
    c = Check(base.name, ok, base.criterion + "; at least 5 sideband checks", base.values)
    info = {"keys": keys, "tc": tc, "SF": SF, "vis": vis, "checked": checked}
    return c, info


def _hann_leakage(d):
    """Envelope of the Hann window's spectral kernel ``d`` bins from a line: 1 inside the
    main lobe (|d| < 2), else the sidelobe envelope ``1 / (pi |d| (d^2 - 1))`` (-31.5 dB
    at the first sidelobe, 18 dB per octave)."""
    d = np.abs(np.asarray(d, float))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(d < 2.0, 1.0, 1.0 / (np.pi * d * (d ** 2 - 1)))


def _ridge(f, z, band) -> float:
    """Frequency of the largest bin of ``z`` inside ``band``, refined by a parabola through
    the log amplitudes of the bin and its neighbours (Hann window: ~0.1 bin accuracy)."""
    idx = np.flatnonzero(band)
    j = idx[np.argmax(z[idx])]
    if 0 < j < len(z) - 1:
        y0, y1, y2 = np.log(np.maximum(z[j - 1:j + 2], 1e-300))
        den = y0 - 2 * y1 + y2
        if den < 0:
            off = float(np.clip(0.5 * (y0 - y2) / den, -0.5, 0.5))
            return float(f[j] + off * (f[1] - f[0]))
    return float(f[j])


def _sweeps(systems, rpm0, rpm1, f0_per_rpm, f_ref, orders, H, quick, out, step,
            variation_pct: float = 15.0):
    """Campbell diagram (basis frequencies stay) and stability map; (checks, figures).
    ``systems``: (V4's reduced system, the unreduced one the map reduces its own way)."""
    system, full_system = systems
    checks, figs = [], []
    n_speeds = 6 if quick else 30
    rpms = (np.linspace(rpm0, 1.2 * rpm1, n_speeds) if quick
            else np.linspace(300.0, 3000.0, n_speeds))
    step(f"V4: Campbell diagram, {n_speeds} speeds, Hill H={H}")
    camp = campbell(system, rpms * f0_per_rpm, harmonics=H,
                    method="auto")
    ok = np.asarray(camp.success)
    fb = np.asarray(camp.frequencies_hz)
    # lowest 12 positive basis frequencies per speed (exponents come in conjugate pairs)
    low = np.sort(fb, axis=1)[:, ::2][:, :12]
    band = (rpms >= rpm0) & (rpms <= rpm1) & ok
    move = np.abs(low[band] / f_ref - 1).max(axis=0) if band.any() else np.array([np.inf])
    checks.append(check_max("basis_frequencies_stay", move, 2e-2,
                            "max relative change of the lowest 12 Floquet basis frequencies "
                            f"between {rpm0:g} and {rpm1:g} rpm vs the mean-stiffness "
                            "natural frequencies",
                            {"speeds_identified": int(ok.sum()), "speeds": int(n_speeds)}))
    # the stability map: the default model's modes below 2.5 kHz, static correction
    # condensed (validation.suite.cases.v4_map), on a grid that resolves the tongues
    nv, nsp = (11, 100) if quick else (31, 200)
    factors = np.linspace(0.0, 6.0, nv)  # on the description's variation: 6 x 15 % = 90 %
    cs = condensed_system(full_system)
    map_range = (600.0 if quick else 300.0, 3000.0)
    step("V4: stability map, the speeds around the tongues (top variation row)")
    map_rpm = speed_grid(cs, map_range, f0_per_rpm, factors[-1], n_speeds=nsp)
    step(f"V4: stability map {map_rpm.size} speeds x {nv} variations")
    smap, rise = growth_map(cs, map_rpm, f0_per_rpm, factors, progress=step)
    at_op = hill(system, harmonics=H)
    checks.append(Check("operating_point_stable", bool(at_op.success and at_op.stable),
                        "all Floquet multipliers of the testbed at the operating speed "
                        "inside the unit circle",
                        {"max_growth_rate": float(at_op.max_growth_rate),
                         "max_abs_multiplier": float(np.abs(at_op.multipliers).max()),
                         "map_max_growth_rate": float(np.max(smap)),
                         "map_grid": [int(nv), int(map_rpm.size)]}))
    if out is not None:
        figs = [_campbell_figure(Path(out), rpms, low, ok, f0_per_rpm, orders, rpm1),
                stability_figure(Path(out), map_rpm, variation_pct * factors, smap, rpm1,
                                 cs, variation_pct, rise)]
        checks = [Check(checks[0].name, checks[0].passed, checks[0].criterion,
                        checks[0].values, (figs[0],)),
                  Check(checks[1].name, checks[1].passed, checks[1].criterion,
                        checks[1].values, (figs[1],))]
    return checks, figs


def _spectrogram_figure(out, res, sig, sensors, fs, tw, pprof, mesh_h, f0_per_rpm,
                        track_info, fmax) -> str:
    """Spectrograms of the track sensors with the predicted Floquet tracks at each frame's
    speed (marker size: predicted level) and the frame/line pairs that were checked."""
    plt = pyplot()

    units = {nm: ("m" if nm.endswith(".deflection") else "m/s^2") for nm in sensors}
    fig, axes = plt.subplots(1 + len(sensors), 1, figsize=(8.5, 3 + 3.2 * len(sensors)),
                             sharex=True,
                             gridspec_kw={"height_ratios": [1] + [3] * len(sensors)})
    a0 = axes[0]
    a0.plot(res.t, res.motor_speed_rpm, "k-")
    a0.set_ylabel("motor speed (rpm)")
    for ax, nm in zip(axes[1:], sensors, strict=True):
        tf, ff, Z = spectrogram(sig[nm], fs, tw)
        sel = ff <= fmax
        db = 20 * np.log10(np.maximum(Z[sel], 1e-300))
        top = float(np.nanmax(db))
        pc = ax.pcolormesh(tf, ff[sel], db, shading="auto", cmap="viridis", vmin=top - 80.0,
                           vmax=top)
        fig.colorbar(pc, ax=list(axes) if len(sensors) == 1 else ax,
                     label=f"amplitude (dB re 1 {units[nm]})", pad=0.01)
        speed = pprof.speed_rpm(tf)
        for i, h in enumerate(mesh_h):
            ax.plot(tf, h * f0_per_rpm * speed, "w--", lw=0.8,
                    label="Floquet mesh lines" if i == 0 else None)
        info = track_info.get(nm) or {}
        if info:
            vis, SF, tc, chk = info["vis"], info["SF"], info["tc"], info["checked"]
            vmax = vis.max() if vis.size else 1.0
            for li, (_m, j) in enumerate(info["keys"]):
                lev = vis[li] / vmax
                show = (lev > 1e-3) & (np.abs(SF[li]) <= fmax)
                if show.any():
                    ax.scatter(tc[show], np.abs(SF[li, show]),
                               s=2 + 14 * (1 + np.log10(lev[show]) / 3),
                               color="C1" if j else "r", marker="o", linewidths=0)
                if chk[li].any():
                    ax.plot(tc[chk[li]], np.abs(SF[li, chk[li]]), "x", color="w", ms=4,
                            mew=0.8)
        ax.scatter([], [], s=8, color="r", label="Floquet basis lines (size: predicted level)")
        ax.scatter([], [], s=8, color="C1", label="Floquet sidebands f_k + j f0")
        ax.plot([], [], "x", color="w", ms=4, label="checked in this frame")
        ax.set_ylim(0, fmax)
        ax.set_ylabel(f"{nm}\nfrequency (Hz)", fontsize=8)
        ax.legend(fontsize=6, loc="upper left", facecolor="0.55", framealpha=0.9)
    axes[-1].set_xlabel("time (s)")
    fig.suptitle("Speed ramp (default AMM, reduced at 6 kHz): spectrograms and the Floquet "
                 "prediction at each frame's speed", fontsize=9)
    return save(fig, out / "v4_spectrogram.png")


def _campbell_figure(out, rpms, low, ok, f0_per_rpm, orders, rpm_ref) -> str:
    plt = pyplot()

    fig, ax = plt.subplots(figsize=(7, 5.5))
    fmax = 3000.0
    for k in range(low.shape[1]):
        ax.plot(rpms[ok], low[ok, k], "r.-", ms=3, lw=0.8,
                label="Floquet basis frequencies" if k == 0 else None)
    for j in (1, 2, 3, 5):
        for k in range(min(4, low.shape[1])):
            for sgn in (1, -1):
                ax.plot(rpms[ok], np.abs(low[ok, k] + sgn * j * f0_per_rpm * rpms[ok]), ":",
                        color="C0", lw=0.5,
                        label="sidebands |f_b ± j f0|" if (j, k, sgn) == (1, 0, 1) else None)
    for i, o in enumerate(orders):
        for h in (1, 2):
            ax.plot(rpms, h * o * rpms / 60.0, "k--", lw=0.8,
                    label="mesh orders (1x, 2x)" if (i, h) == (0, 1) else None)
            ax.annotate(f"{h}x mesh {i + 1}", (rpms[-1], h * o * rpms[-1] / 60.0),
                        fontsize=6, va="bottom", ha="right")
    ax.axvline(rpm_ref, color="g", lw=0.8, label=f"operating speed {rpm_ref:g} rpm")
    ax.set_xlim(rpms[0], rpms[-1])  # the axis over the data
    ax.set_ylim(0, fmax)
    ax.set_xlabel("motor speed (rpm)")
    ax.set_ylabel("frequency (Hz)")
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title("Campbell diagram (Hill, matrix reused over speeds)", fontsize=9)
    return save(fig, out / "v4_campbell.png")
