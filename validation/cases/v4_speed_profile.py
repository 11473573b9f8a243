"""V4: a motor speed profile (ramp, then steady): basis frequencies stay, sidebands move.

The linear variant of V3 (no backlash, no mesh damping) runs from rest under a motor speed
ramp from 60 % of the operating speed to the operating speed, then steady.  The mesh
phase follows the integral of the speed, so the parametric excitation lines k f0(t) —
among them the two mesh frequencies — sweep with the speed while the structure's
resonances do not.  Checks:

* the spectrogram maximum of each mesh's deflection within +-8 % of its predicted track
  lies on the track
  (teeth x shaft speed at the frame's centre) within the frame's resolution plus the
  track's drift across the frame;
* the lowest basis frequency (the largest free-response peak) stays at the Floquet value
  computed at the frame's speed, within the frame resolution, in every frame;
* Floquet basis frequencies themselves barely move over the speed range (Campbell
  diagram, Hill with the matrix reused across speeds), while their sidebands
  f_b + j f0 move with j times the fundamental;
* the stability map (maximum growth rate over speed and mesh-stiffness variation) is
  computed and shown; the testbed's operating point must be stable.
"""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from models.description import Gearbox, SpeedProfile

from .base import CaseResult, Check, check_max

TITLE = "V4 Speed profile: basis frequencies stay, sidebands follow the speed"


def run(gb: Gearbox, quick: bool = False, out: Path | None = None, progress=None,
        prediction_gearbox: Gearbox | None = None, sweeps: bool = True) -> CaseResult:
    """Run V4.  ``prediction_gearbox`` (default ``gb``) gives the predicted tracks (a
    deliberately wrong one makes the track checks fail); ``sweeps=False`` skips the
    Campbell diagram and the stability map."""
    from ..amm import build_amm
    from ..simulate import simulate
    from ..spectra import spectrogram
    from .v3_spectra import linear_variant

    t0 = time.perf_counter()
    step = progress or (lambda msg: None)
    lin = linear_variant(gb)
    rpm1 = gb.operating.speed_rpm
    rpm0 = 0.6 * rpm1
    t_ramp, t_steady = (0.6, 0.3) if quick else (1.5, 0.5)
    prof = SpeedProfile((0.0, t_ramp, t_ramp + t_steady), (rpm0, rpm1, rpm1))
    lin = replace(lin, operating=replace(lin.operating, profile=prof))
    amm = build_amm(lin, 3, fix_motor=lin.motor.drive == "speed")
    fs = 20000.0
    step(f"V4: simulating the speed profile {rpm0:g} -> {rpm1:g} rpm ({t_ramp + t_steady:g} s)")
    res = simulate(amm, t_ramp + t_steady, dt_out=1.0 / fs, profile=prof, initial="rest")
    g1 = lin.meshes[0].driver
    sig = res.v[:, amm.index(f"theta.{g1}")]
    window = 0.05 if quick else 0.1
    tf, ff, Z = spectrogram(sig, fs, window)
    tf = tf + res.t[0]
    df = ff[1] - ff[0]
    speed = prof.speed_rpm(tf)
    pred_amm = amm if prediction_gearbox is None else build_amm(prediction_gearbox, 3)
    orders = pred_amm.mesh_orders  # mesh frequency / motor rotation frequency
    rate = (rpm1 - rpm0) / 60.0 / t_ramp  # motor Hz per s during the ramp
    checks, figs = [], []
    track_err = {}
    for i, name in enumerate(amm.mesh_names):
        pred = orders[i] * speed / 60.0
        drift = orders[i] * rate * window / 2
        errs = []
        # each mesh's track is read off its own deflection, where its line dominates
        _, _, Zm = spectrogram(res.u_mesh[:, i], fs, window)
        for k in range(tf.size):
            in_ramp = tf[k] - window / 2 < t_ramp
            f_pk = _ridge(ff, Zm[:, k], np.abs(ff - pred[k]) <= 0.08 * pred[k])
            errs.append(abs(f_pk - pred[k]) / (df + drift * in_ramp))
        track_err[name] = np.array(errs)
        checks.append(check_max(f"mesh_track[{name}]", errs, 0.5,
                                "|ridge of the mesh deflection's spectrogram (+-8 % band) - "
                                "teeth x shaft speed| / (frame resolution + drift within the "
                                "frame), every frame",
                                {"frames": int(tf.size), "resolution_hz": float(df)}))

    H = 12
    f_ref = amm.natural_frequencies().frequencies_hz[:12]
    system = amm.to_periodic_system()
    f0_per_rpm = amm.fundamental_hz / rpm1
    # free-response peak at the lowest basis frequency, frame by frame
    f_low = f_ref[0]
    errs = []
    for k in range(tf.size):
        f_pk = _ridge(ff, Z[:, k], np.abs(ff - f_low) <= max(3 * df, 0.3 * f_low))
        errs.append(abs(f_pk - f_low) / df)
    checks.append(check_max("basis_peak_stays", errs, 1.0,
                            f"|spectrogram peak near {f_low:.1f} Hz - basis frequency| / frame "
                            "resolution, every frame (ramp and steady)"))
    if out is not None:
        figs.append(_spectrogram_figure(Path(out), res, tf, ff, Z, prof, orders, f_ref,
                                        amm.fundamental_hz, rpm1))
    checks = [Check(c.name, c.passed, c.criterion, c.values, tuple(figs)) for c in checks]
    if sweeps:
        sweep_checks, sweep_figs = _sweeps(system, rpm0, rpm1, f0_per_rpm, f_ref, orders, H,
                                           quick, out, step)
        checks += sweep_checks
        figs += sweep_figs
    return CaseResult("V4", TITLE, tuple(checks), tuple(figs),
                      notes=__doc__.split("\n", 1)[1].strip(),
                      wall_time_s=time.perf_counter() - t0)


def _ridge(f, z, band) -> float:
    """Frequency of the largest bin of ``z`` inside ``band``, refined by a parabola through
    the log amplitudes of the bin and its neighbours (Hann window: ~0.1 bin accuracy)."""
    idx = np.flatnonzero(band)
    j = idx[np.argmax(z[idx])]
    if 0 < j < len(z) - 1:
        y0, y1, y2 = np.log(np.maximum(z[j - 1:j + 2], 1e-300))
        den = y0 - 2 * y1 + y2
        if den < 0:
            return float(f[j] + 0.5 * (y0 - y2) / den * (f[1] - f[0]))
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
    nv, nsp = (2, 4) if quick else (6, 40)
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


def _spectrogram_figure(out, res, tf, ff, Z, prof, orders, f_ref, f0_ref, rpm_ref) -> str:
    import matplotlib.pyplot as plt

    from ..figures import save

    fig, (a0, a1) = plt.subplots(2, 1, figsize=(8, 7), sharex=True,
                                 gridspec_kw={"height_ratios": [1, 3]})
    a0.plot(res.t, res.motor_speed_rpm, "k-")
    a0.set_ylabel("motor speed (rpm)")
    fmax = 2000.0
    sel = ff <= fmax
    pc = a1.pcolormesh(tf, ff[sel], 20 * np.log10(np.maximum(Z[sel], 1e-12)), shading="auto",
                       cmap="viridis")
    fig.colorbar(pc, ax=(a0, a1), label="amplitude (dB re 1 rad/s)", pad=0.01)
    tt = np.linspace(res.t[0], res.t[-1], 200)
    sp = prof.speed_rpm(tt) / 60.0
    for i, o in enumerate(orders):
        a1.plot(tt, o * sp, "w--", lw=1, label="mesh frequencies" if i == 0 else None)
    f0 = f0_ref * prof.speed_rpm(tt) / rpm_ref
    for j in (-5, -3, 3, 5):
        a1.plot(tt, np.abs(f_ref[0] + j * f0), ":", color="orange", lw=0.9,
                label="sidebands |f_b1 + j f0|, j = ±3, ±5" if j == -5 else None)
    for f in f_ref[f_ref < fmax]:
        a1.axhline(f, color="r", lw=0.5, alpha=0.7)
    a1.plot([], [], "r-", lw=0.5, label="basis frequencies")
    a1.set_ylim(0, fmax)
    a1.set_ylabel("frequency (Hz)")
    a1.set_xlabel("time (s)")
    a1.legend(fontsize=7, loc="upper left")
    fig.suptitle("Gear 1 angular velocity under a speed ramp: spectrogram and predicted tracks",
                 fontsize=9)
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
    ax.set_xlim(0, rpms[-1])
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
    if np.nanmax(g) > 0 > np.nanmin(g):
        ax.contour(rpms, variations, g, levels=[0.0], colors="k", linewidths=1)
    ax.axvline(rpm_ref, color="g", lw=0.8)
    ax.set_xlabel("motor speed (rpm)")
    ax.set_ylabel("mesh stiffness variation (x testbed's 15 %)")
    ax.set_title("Stability map (monodromy): growth > 0 is parametric instability", fontsize=9)
    return save(fig, out / "v4_stability_map.png")
