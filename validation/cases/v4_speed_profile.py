"""V4: a motor speed ramp, frame by frame against the Floquet prediction at the frame's speed.

The linear variant of V3 (no backlash, no mesh damping) runs from rest under a motor speed
ramp from 60 % of the operating speed to the operating speed, then steady (AMM integration,
23-DOF basis, the mesh phase following the integral of the speed).  The Floquet prediction
(:func:`validation.spectrum.predict_spectrum`, transient from rest) is computed at a few
speeds over the ramp and interpolated linearly in speed to each spectrogram frame's speed;
the interpolation error is bounded by the change between neighbouring computed speeds
(reported).  Checks, every frame:

* mesh tracks: the spectrogram ridge of each mesh's deflection within +-8 % of the
  predicted mesh line (the Floquet forced line ``h_i f0`` at the frame's speed) lies on it
  within half the frame resolution plus the track's drift across the frame;
* Floquet tracks: the three strongest predicted free lines of gear 1's angular velocity at
  the frame (basis lines and sidebands ``|f_k + j f0|``, each weighted by its decay since
  the start) that stand out of the leakage of all other lines (the predicted free and
  forced ones and the measured content at 0 Hz, the quasi-static response to the ramp's
  inertial load; Hann kernel at the distance less both lines' drift across the frame, at
  least 3 x their summed leakage) are ridges of its spectrogram (frames holding a corner of
  the speed profile are skipped: the step in the inertial load starts a new free response
  there, not a quasi-stationary one) within half the frame resolution plus the
  line's drift across the frame (``|j| df0/dt`` times half the window) plus the
  interpolation bound;
* the Campbell diagram (Hill, matrix reused over speeds) and the stability map
  (maximum growth rate over speed and mesh-stiffness variation); the testbed's operating
  point must be stable.

A prediction made for another speed profile fails the mesh and Floquet track checks.
"""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from models.description import Gearbox, SpeedProfile, with_value

from .base import CaseResult, Check, check_max

TITLE = "V4 Speed ramp: every frame against the Floquet prediction at its speed"

#: Ritz basis of the simulated and predicted AMM: the 23-DOF one (its highest mode 7.5 kHz
#: against 45 kHz for the default enriched basis, whose stiff integration under a speed
#: profile would dominate the suite's time); simulation and prediction use the same model,
#: which is what this case compares.
BASIS = "modes"

#: (ramp, steady) durations (s), quick and full.
DURATIONS = {True: (0.6, 0.3), False: (1.2, 0.4)}


def ramp_profile(rpm1: float, quick: bool, start_fraction: float = 0.6) -> SpeedProfile:
    """The V4 ramp: ``start_fraction`` of ``rpm1`` to ``rpm1``, then steady."""
    t_ramp, t_steady = DURATIONS[quick]
    return SpeedProfile((0.0, t_ramp, t_ramp + t_steady),
                        (start_fraction * rpm1, rpm1, rpm1))


def _predictions(lin: Gearbox, rpms, fmax: float, sensor: str):
    """Free lines of ``sensor`` at each speed: {(mode, harmonic): (f (ns,), a (ns,),
    decay (ns,))} and the forced mesh harmonics per mesh."""
    from ..spectrum import predict_spectrum

    tracks: dict = {}
    forced: dict = {}
    res = None
    for i, r in enumerate(rpms):
        res = predict_spectrum(with_value(lin, "operating.speed_rpm", float(r)), [sensor],
                               excitation="transient", initial="rest", fmax_hz=fmax,
                               min_relative=0.0, basis=BASIS, cutoff_hz=None)
        for ln in res.sensors[sensor].lines:
            if ln.kind not in ("basis", "sideband"):
                d = forced.setdefault(ln.harmonic, np.zeros(len(rpms)))
                d[i] = ln.amplitude
                continue
            d = tracks.setdefault((ln.mode, ln.harmonic), np.full((3, len(rpms)), np.nan))
            d[:, i] = (ln.frequency_hz, ln.amplitude, ln.decay_rate)
    full = {k: v for k, v in tracks.items() if np.all(np.isfinite(v))}
    return full, forced, res


def run(gb: Gearbox, quick: bool = False, out: Path | None = None, progress=None,
        prediction_gearbox: Gearbox | None = None,
        prediction_profile: SpeedProfile | None = None, sweeps: bool = True) -> CaseResult:
    """Run V4.  ``prediction_gearbox`` / ``prediction_profile`` (default: the simulated
    ones) give the predicted tracks: a wrong one makes the track checks fail;
    ``sweeps=False`` skips the Campbell diagram and the stability map."""

    from ..amm import build_amm
    from ..simulate import simulate
    from ..spectra import spectrogram
    from .v3_spectra import linear_variant

    t0 = time.perf_counter()
    step = progress or (lambda msg: None)
    lin = linear_variant(gb)
    rpm1 = gb.operating.speed_rpm
    prof = ramp_profile(rpm1, quick)
    rpm0 = prof.speeds_rpm[0]
    t_end = prof.times_s[-1]
    lin_p = replace(lin, operating=replace(lin.operating, profile=prof))
    amm = build_amm(lin_p, 3, BASIS, fix_motor=lin.motor.drive == "speed")
    fs = 20000.0
    step(f"V4: simulating the speed profile {rpm0:g} -> {rpm1:g} rpm ({t_end:g} s)")
    res = simulate(amm, t_end, dt_out=1.0 / fs, profile=prof, initial="rest")
    g1 = lin.meshes[0].driver
    sensor = f"{g1}.angular_velocity"
    sig = res.v[:, amm.index(f"theta.{g1}")]
    window = 0.05 if quick else 0.1
    tf, ff, Z = spectrogram(sig, fs, window)
    tf = tf + res.t[0]
    df = ff[1] - ff[0]
    pgb = linear_variant(prediction_gearbox) if prediction_gearbox is not None else lin
    pprof = prediction_profile if prediction_profile is not None else prof
    speed = pprof.speed_rpm(tf)
    pred_amm = build_amm(pgb, 3, BASIS, fix_motor=pgb.motor.drive == "speed")
    f0_per_rpm = pred_amm.fundamental_hz / pred_amm.speed_rpm
    ns = 3 if quick else 5
    lo, hi = min(pprof.speeds_rpm), max(pprof.speeds_rpm)
    rpms = np.linspace(lo, hi, ns)
    fmax = 1500.0
    step(f"V4: Floquet predictions at {ns} speeds {lo:g}..{hi:g} rpm")
    tracks, forced, last = _predictions(pgb, rpms, fmax, sensor)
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
    # Floquet free tracks at the frame's speed
    keys = list(tracks)
    F = np.array([np.interp(speed, rpms, tracks[k][0]) for k in keys])  # (nl, nf)
    A = np.array([np.interp(speed, rpms, tracks[k][1]) for k in keys])
    S = np.array([np.interp(speed, rpms, tracks[k][2]) for k in keys])
    # interpolation bound: largest second difference of the frequency over the speeds
    interp = np.array([np.max(np.abs(np.diff(tracks[k][0], 2)), initial=0.0) for k in keys])
    vis = A * np.exp(-S * tf[None, :])
    fj = np.array(sorted(forced), dtype=float)
    FF = fj[:, None] * f0_per_rpm * speed[None, :]  # forced lines at the frames
    AF = np.array([np.interp(speed, rpms, forced[int(j)]) for j in fj]).reshape(fj.size, -1)
    errs, used, worst = [], [], []
    drift_free = np.array([abs(j) for _, j in keys], float)[:, None] * f0_per_rpm * \
        np.abs(dspeed)[None, :] * window / 2
    drift_forced = fj[:, None] * f0_per_rpm * np.abs(dspeed)[None, :] * window / 2
    corners = np.asarray(prof.times_s[1:-1] if len(prof.times_s) > 2 else [], float)
    skipped = 0
    for k in range(tf.size):
        if np.any(np.abs(corners - tf[k]) < window / 2):
            skipped += 1  # a corner of the profile inside the frame: a step response
            continue
        inside = (F[:, k] > 2 * df) & (F[:, k] < fmax - 2 * df)
        # only lines standing out of the leakage of every other line: the predicted free
        # and forced ones, and the measured content at 0 Hz (quasi-static response to the
        # ramp's inertial load, not a line of the periodic model); distances less the
        # drift of both lines across the frame
        allf = np.concatenate([F[:, k], FF[:, k], [0.0]])
        alla = np.concatenate([vis[:, k], AF[:, k], [Z[0, k]]])
        alld = np.concatenate([drift_free[:, k], drift_forced[:, k], [0.0]])
        for li in range(len(keys)):
            d = np.maximum(np.abs(allf - F[li, k]) - alld - drift_free[li, k], 0.0) / df
            leak = alla * _hann_leakage(d)
            leak[li] = 0.0
            inside[li] &= bool(vis[li, k] >= 3 * leak.sum())
        order = np.argsort(-np.where(inside, vis[:, k], -1.0))[:3]
        for li in order:
            if not inside[li]:
                continue
            drift = drift_free[li, k]
            f_pk = _ridge(ff, Z[:, k], np.abs(ff - F[li, k]) <= df + drift)
            errs.append(abs(f_pk - F[li, k]) / (df / 2 + drift + interp[li]))
            used.append(keys[li])
            worst.append((errs[-1], float(tf[k]), keys[li], float(F[li, k]), f_pk))
    checks.append(check_max("floquet_tracks", errs, 1.0,
                            "|spectrogram ridge - predicted free line (Floquet at the frame's "
                            "speed)| / (half the frame resolution + drift + interpolation "
                            "bound), the 3 strongest basis/sideband lines of gear 1's angular "
                            "velocity in every frame",
                            {"checked": len(errs), "lines": sorted({f"mode {m} {j:+d} f0"
                                                                   for m, j in used}),
                             "speeds_computed": rpms.tolist(),
                             "worst": [f"t={w[1]:.3f} s mode {w[2][0]} {w[2][1]:+d} f0: "
                                       f"{w[3]:.1f} Hz predicted, ridge {w[4]:.1f} Hz"
                                       for w in sorted(worst, reverse=True)[:3]],
                             "sidebands_checked": int(sum(1 for _, j in used if j != 0)),
                             "frames_at_profile_corners_skipped": skipped}))
    if out is not None:
        figs.append(_spectrogram_figure(Path(out), res, tf, ff, Z, prof, speed, mesh_h,
                                        f0_per_rpm, keys, F, vis, fmax))
    checks = [Check(c.name, c.passed, c.criterion, c.values, tuple(figs)) for c in checks]
    if sweeps:
        system = amm.to_periodic_system()
        f_ref = amm.natural_frequencies().frequencies_hz[:12]
        orders = amm.mesh_orders
        sweep_checks, sweep_figs = _sweeps(system, rpm0, rpm1, f0_per_rpm, f_ref, orders, 12,
                                           quick, out, step)
        checks += sweep_checks
        figs += sweep_figs
    return CaseResult("V4", TITLE, tuple(checks), tuple(figs),
                      notes=__doc__.split("\n", 1)[1].strip(),
                      wall_time_s=time.perf_counter() - t0)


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


def _sweeps(system, rpm0, rpm1, f0_per_rpm, f_ref, orders, H, quick, out, step):
    """Campbell diagram (basis frequencies stay) and stability map; (checks, figures)."""
    from floquet import hill
    from floquet.stability import campbell, stability_map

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
    nv, nsp = (2, 4) if quick else (4, 20)
    # factors on the testbed's variation; 6 x 15 % = 90 % keeps k(t) > 0
    variations = np.linspace(1.0, 6.0, nv)
    map_rpm = np.linspace(600.0 if quick else 300.0, 3000.0, nsp)
    step(f"V4: stability map {nsp} speeds x {nv} variations (monodromy)")
    smap = stability_map(system, map_rpm * f0_per_rpm, variations, method="monodromy",
                         rtol=1e-8)
    at_op = hill(system, harmonics=H)
    checks.append(Check("operating_point_stable", bool(at_op.success and at_op.stable),
                        "all Floquet multipliers of the testbed at the operating speed "
                        "inside the unit circle",
                        {"max_growth_rate": float(at_op.max_growth_rate),
                         "max_abs_multiplier": float(np.abs(at_op.multipliers).max())}))
    if out is not None:
        figs = [_campbell_figure(Path(out), rpms, low, ok, f0_per_rpm, orders, rpm1),
                _stability_figure(Path(out), map_rpm, variations, smap, rpm1)]
        checks = [Check(checks[0].name, checks[0].passed, checks[0].criterion,
                        checks[0].values, (figs[0],)),
                  Check(checks[1].name, checks[1].passed, checks[1].criterion,
                        checks[1].values, (figs[1],))]
    return checks, figs


def _spectrogram_figure(out, res, tf, ff, Z, prof, speed, mesh_h, f0_per_rpm, keys, F, vis,
                        fmax) -> str:
    """Spectrogram with the Floquet tracks at each frame's speed (marker size: level)."""
    import matplotlib.pyplot as plt

    from ..figures import save

    fig, (a0, a1) = plt.subplots(2, 1, figsize=(8, 7), sharex=True,
                                 gridspec_kw={"height_ratios": [1, 3]})
    a0.plot(res.t, res.motor_speed_rpm, "k-")
    a0.set_ylabel("motor speed (rpm)")
    sel = ff <= fmax
    db = 20 * np.log10(np.maximum(Z[sel], 1e-300))
    top = float(np.nanmax(db))
    # an 80 dB colour range below the strongest component: the lines, not the noise floor
    pc = a1.pcolormesh(tf, ff[sel], db, shading="auto", cmap="viridis", vmin=top - 80.0,
                       vmax=top)
    fig.colorbar(pc, ax=(a0, a1), label="amplitude (dB re 1 rad/s)", pad=0.01)
    for i, h in enumerate(mesh_h):
        a1.plot(tf, h * f0_per_rpm * speed, "w--", lw=1,
                label="Floquet mesh lines" if i == 0 else None)
    top = vis.max() if vis.size else 1.0
    for li, (_m, j) in enumerate(keys):
        lev = vis[li] / top
        show = lev > 1e-3
        if show.any():
            a1.scatter(tf[show], F[li, show], s=2 + 20 * (1 + np.log10(lev[show]) / 3),
                       color="C1" if j else "r", marker="o", linewidths=0,
                       label=None)
    a1.scatter([], [], s=8, color="r", label="Floquet basis lines (size: predicted level)")
    a1.scatter([], [], s=8, color="C1", label="Floquet sidebands |f_k + j f0|")
    a1.set_ylim(0, fmax)
    a1.set_ylabel("frequency (Hz)")
    a1.set_xlabel("time (s)")
    a1.legend(fontsize=7, loc="upper right")
    fig.suptitle("Gear 1 angular velocity under a speed ramp: spectrogram and the Floquet "
                 "prediction at each frame's speed", fontsize=9)
    return save(fig, out / "v4_spectrogram.png")


def _campbell_figure(out, rpms, low, ok, f0_per_rpm, orders, rpm_ref) -> str:
    import matplotlib.pyplot as plt

    from ..figures import save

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


def _stability_figure(out, rpms, variations, smap, rpm_ref) -> str:
    import matplotlib.pyplot as plt

    from ..figures import save

    g = np.asarray(smap.max_growth_rate, float)
    fig, ax = plt.subplots(figsize=(7, 4))
    from matplotlib.colors import TwoSlopeNorm

    lo, hi = float(np.nanmin(g)), float(np.nanmax(g))
    norm = TwoSlopeNorm(vcenter=0.0, vmin=min(lo, -1e-9), vmax=max(hi, 1e-9))
    pc = ax.pcolormesh(rpms, variations, g, shading="nearest", cmap="RdBu_r", norm=norm)
    fig.colorbar(pc, ax=ax, label="max growth rate Re(lambda) (1/s)")
    from matplotlib.lines import Line2D

    handles = []
    if np.nanmax(g) > 0 > np.nanmin(g):
        ax.contour(rpms, variations, g, levels=[0.0], colors="k", linewidths=1)
        handles.append(Line2D([], [], color="k", lw=1, label="stability boundary (growth 0)"))
    ax.axvline(rpm_ref, color="g", lw=0.8)
    handles.append(Line2D([], [], color="g", lw=0.8, label=f"operating speed {rpm_ref:g} rpm"))
    ax.legend(handles=handles, fontsize=8, loc="lower left")
    ax.set_ylim(bottom=0.0)  # a variation is not negative (cells are centred on the grid)
    ax.set_xlabel("motor speed (rpm)")
    ax.set_ylabel("mesh stiffness variation (x testbed's 15 %)")
    ax.set_title("Stability map (monodromy): growth > 0 is parametric instability", fontsize=9)
    return save(fig, out / "v4_stability_map.png")
