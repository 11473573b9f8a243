"""V3: Hill basis frequencies and sidebands vs the FFT peaks of simulated responses.

As in the paper's eigenvalue study, backlash and mesh damping are set to zero (the system is
then exactly linear time-periodic).  The AMM model is integrated from rest with the load
applied at t = 0, which excites every mode; the record's amplitude spectra (Hann window) of
gear 1's angular velocity, gear 2's translation along Z and the Z force of the bearing
nearest gear 2 are searched for significant peaks (above 1e-3 of the largest, 10 dB
prominence).  Predicted lines:

* forced response: the multiples k f0 of the common fundamental f0 (the mesh harmonics
  and their combinations), and
* free response: each basis frequency f_b and its sidebands |f_b + j f0| whose Hill
  eigenvector carries a harmonic-j energy fraction above ``energy_min``.

A peak is explained when a predicted line lies within the FFT resolution 1/T of it.  The
result lists every peak with its match; ``coverage`` is the fraction of the frequency axis
within the tolerance of some line (the chance that a random peak would be "explained"),
reported so that a pass is seen to mean something, and the median deviation of the
matches must be a small fraction of the resolution (chance matches would not be).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from models.description import Gearbox, with_value

from .base import CaseResult, Check

TITLE = "V3 Hill basis frequencies and sidebands vs FFT peaks at the operating speed"


@dataclass(frozen=True)
class Line:
    f: float  # Hz
    label: str
    kind: str  # "forced", "basis" or "sideband"


def linear_variant(gb: Gearbox) -> Gearbox:
    """The description with backlash and mesh damping removed (the paper's V3 setting)."""
    for i in range(len(gb.meshes)):
        gb = with_value(gb, f"meshes[{i}].backlash", 0.0)
        key = "damping" if gb.meshes[i].damping is not None else "damping_ratio"
        gb = with_value(gb, f"meshes[{i}].{key}", 0.0)
    return gb


def predicted_lines(hill_result, f0: float, fmax: float, energy_min: float = 1e-8):
    """Forced lines k f0 and free lines |f_b + j f0| with harmonic energy >= energy_min."""
    lines = [Line(k * f0, f"{k} f0", "forced") for k in range(1, int(fmax / f0) + 1)]
    ex = np.asarray(hill_result.exponents)
    E = np.asarray(hill_result.harmonic_energies)
    H = (E.shape[0] - 1) // 2
    for i in np.flatnonzero(ex.imag > 0):
        fb = ex[i].imag / (2 * np.pi)
        for j in range(-H, H + 1):
            f = abs(fb + j * f0)
            if f > fmax or (j and E[j + H, i] < energy_min):
                continue
            lines.append(Line(f, f"{fb:.1f} Hz" if j == 0 else f"{fb:.1f} Hz {j:+d} f0",
                              "basis" if j == 0 else "sideband"))
    return sorted(lines, key=lambda ln: ln.f)


def match_peaks(peaks_hz, lines, tol_hz: float):
    """Nearest predicted line of each peak; returns a list of (peak, line or None, dev)."""
    fl = np.array([ln.f for ln in lines])
    out = []
    for p in peaks_hz:
        k = int(np.argmin(np.abs(fl - p)))
        dev = float(p - fl[k])
        out.append((float(p), lines[k] if abs(dev) <= tol_hz else None, dev))
    return out


def coverage(lines, tol_hz: float, fmin: float, fmax: float) -> float:
    """Fraction of [fmin, fmax] within tol_hz of a line."""
    grid = np.linspace(fmin, fmax, 200001)
    fl = np.sort([ln.f for ln in lines])
    k = np.clip(np.searchsorted(fl, grid), 1, len(fl) - 1)
    d = np.minimum(np.abs(grid - fl[k - 1]), np.abs(grid - fl[k]))
    return float(np.mean(d <= tol_hz))


def _signals(gb, amm, res):
    gear2 = gb.meshes[0].driven
    ty, tz = amm.gear_translation_rows(gear2)
    shaft2 = gb.gear(gear2).shaft
    bi = min((i for i, b in enumerate(gb.bearings) if b.shaft == shaft2),
             key=lambda i: abs(gb.bearings[i].position - gb.gear(gear2).position))
    kr, cr = amm.bearing_force_rows(bi)
    g1 = gb.meshes[0].driver
    return {
        f"{g1} angular velocity (rad/s)": res.v[:, amm.index(f"theta.{g1}")],
        f"{gear2} translation Z (m)": res.x @ tz,
        f"bearing {gb.bearings[bi].name or bi} force Z (N)": res.x @ kr[1] + res.v @ cr[1],
    }


def run(gb: Gearbox, quick: bool = False, out: Path | None = None, progress=None,
        prediction_gearbox: Gearbox | None = None, harmonics: int | None = None,
        energy_min: float = 1e-16, rel_height: float = 1e-5) -> CaseResult:
    """Run V3.  ``prediction_gearbox`` (default ``gb``) is the description the Hill
    prediction is computed from: a deliberately different one makes the check fail."""
    from floquet import hill

    from ..amm import build_amm
    from ..simulate import simulate
    from ..spectra import amplitude_spectrum, find_peaks

    t0 = time.perf_counter()
    step = progress or (lambda msg: None)
    lin = linear_variant(gb)
    fs = 20000.0
    duration = 0.4 if quick else 1.0
    H = harmonics or 16
    amm = build_amm(lin, 3, fix_motor=lin.motor.drive == "speed")
    step(f"V3: simulating {duration:g} s from rest at {gb.operating.speed_rpm:g} rpm (AMM)")
    res = simulate(amm, duration, dt_out=1.0 / fs, initial="rest")
    pred_gb = linear_variant(prediction_gearbox) if prediction_gearbox is not None else lin
    pred = build_amm(pred_gb, 3, fix_motor=pred_gb.motor.drive == "speed")
    step(f"V3: Hill eigenvalues (H={H})")
    hr = hill(pred.to_periodic_system(), harmonics=H)
    f0 = pred.fundamental_hz
    fmax = 4000.0
    lines = predicted_lines(hr, f0, fmax, energy_min)
    tol = 1.0 / duration
    checks, tables, specs, matched_all = [], [], {}, {}
    for name, x in _signals(lin, amm, res).items():
        s = amplitude_spectrum(x, fs)
        specs[name] = s
        pf, pa = find_peaks(s, rel_height=rel_height, prominence_db=10.0, fmin=20.0, fmax=fmax)
        m = match_peaks(pf, lines, tol)
        matched_all[name] = (m, pa)
        n_bad = sum(ln is None for _, ln, _ in m)
        checks.append(Check(
            f"peaks_explained[{name.split(' (')[0]}]", bool(hr.success and m and n_bad == 0),
            f"every significant FFT peak (> {rel_height:g} of max, 10 dB prominence, "
            f"20-{fmax:g} Hz) within the resolution {tol:.2f} Hz of a predicted line",
            {"peaks": len(m), "unexplained": n_bad,
             "unexplained_hz": [round(p, 2) for p, ln, _ in m if ln is None],
             "max_abs_deviation_hz": max((abs(d) for _, ln, d in m if ln is not None),
                                         default=float("nan"))}))
        tables.append((f"Peaks of {name}", ["peak (Hz)", "amplitude", "match",
                                             "kind", "deviation (Hz)"],
                       [[f"{p:.2f}", f"{a:.3g}", ln.label if ln else "UNEXPLAINED",
                         ln.kind if ln else "", f"{d:+.2f}" if ln else ""]
                        for (p, ln, d), a in zip(m, pa, strict=True)]))
    devs = [abs(d) for m, _ in matched_all.values() for _, ln, d in m if ln is not None]
    med = float(np.median(devs)) if devs else float("inf")
    checks.append(Check(
        "match_quality", med <= 0.1 * tol,
        "median |peak - matched line| <= 0.1 x resolution (chance matches would spread "
        "uniformly over +- resolution, median 0.5 x)",
        {"median_abs_deviation_hz": med, "resolution_hz": tol, "matched_peaks": len(devs)}))
    cov = coverage(lines, tol, 20.0, fmax)
    basis_hit = {ln.f for name, (m, _) in matched_all.items() for _, ln, _ in m
                 if ln is not None and ln.kind == "basis"}
    checks.append(Check(
        "prediction_is_selective", cov < 0.5 and hr.success,
        "predicted lines +- resolution cover < 50 % of 20-4000 Hz (a random peak is more "
        "likely unexplained than explained); Hill basis identified",
        {"coverage": cov, "lines": len(lines), "hill_message": hr.message,
         "hill_size": int(hr.hill_size), "basis_frequencies_seen": len(basis_hit)}))
    figs = ()
    if out is not None:
        out = Path(out)
        figs = (_hill_figure(out, hr, f0), _spectra_figure(out, specs, lines, matched_all, fmax,
                                                           gb.operating.speed_rpm))
        checks = [Check(c.name, c.passed, c.criterion, c.values,
                        (figs[1],) if c.name.startswith("peaks") else (figs[0],))
                  for c in checks]
    return CaseResult("V3", TITLE, tuple(checks), figs, notes=__doc__.split("\n", 1)[1].strip(),
                      tables=tuple(tables), wall_time_s=time.perf_counter() - t0)


def _hill_figure(out: Path, hr, f0) -> str:
    """Hill eigenvalues in the complex plane, basis and redundant marked (paper Fig. 8)."""
    import matplotlib.pyplot as plt

    from ..figures import save

    lam = np.asarray(hr.eigenvalues)
    basis = np.asarray(hr.is_basis)
    fig, ax = plt.subplots(figsize=(7, 5))
    ax.plot(lam.real[~basis], lam.imag[~basis] / (2 * np.pi), "o", ms=3, mfc="none",
            color="C0", label="redundant (sidebands)")
    ax.plot(lam.real[basis], lam.imag[basis] / (2 * np.pi), "s", ms=4, color="C3",
            label="basis")
    ax.set_xlabel(r"Re $\lambda$ (1/s)")
    ax.set_ylabel(r"Im $\lambda$ / 2$\pi$ (Hz)")
    ax.set_ylim(-4000, 4000)
    ax.set_title(f"Hill eigenvalues, H = {hr.harmonics} (size {hr.hill_size}), "
                 f"f0 = {f0:.1f} Hz", fontsize=9)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.grid(alpha=0.3)
    return save(fig, out / "v3_hill_eigenvalues.png")


def _spectra_figure(out: Path, specs, lines, matched, fmax, rpm) -> str:
    """Spectra with predicted basis and sideband frequencies marked (paper Figs. 9-10)."""
    import matplotlib.pyplot as plt

    from ..figures import save

    fig, axes = plt.subplots(len(specs), 1, figsize=(9, 2.6 * len(specs)), sharex=True)
    for ax, (name, s) in zip(np.atleast_1d(axes), specs.items(), strict=True):
        sel = s.f <= fmax
        ax.semilogy(s.f[sel], np.maximum(s.amplitude[sel], 1e-30), "k-", lw=0.6)
        top = s.amplitude[sel].max()
        lo = top * 1e-6
        ax.set_ylim(lo / 30, top * 3)
        fb = [ln.f for ln in lines if ln.kind == "basis"]
        fsb = [ln.f for ln in lines if ln.kind == "sideband"]
        ffo = [ln.f for ln in lines if ln.kind == "forced"]
        ax.plot(fb, np.full(len(fb), lo / 3), "s", color="C3", ms=4, label="Hill basis")
        ax.plot(fsb, np.full(len(fsb), lo / 10), "o", color="C0", ms=3, mfc="none",
                label="Hill sidebands")
        ax.plot(ffo, np.full(len(ffo), lo / 20), "|", color="C2", ms=8,
                label="k f0 (forced)")
        m, pa = matched[name]
        ok = [(p, a) for (p, ln, _), a in zip(m, pa, strict=True) if ln is not None]
        bad = [(p, a) for (p, ln, _), a in zip(m, pa, strict=True) if ln is None]
        if ok:
            ax.plot(*zip(*ok, strict=True), "v", color="C1", ms=4, label="peak, explained")
        if bad:
            ax.plot(*zip(*bad, strict=True), "x", color="m", ms=7, label="peak, UNEXPLAINED")
        ax.set_ylabel(name, fontsize=8)
    np.atleast_1d(axes)[0].legend(fontsize=7, ncol=3, loc="upper right")
    np.atleast_1d(axes)[-1].set_xlabel("frequency (Hz)")
    fig.suptitle(f"Amplitude spectra at {rpm:g} rpm (AMM, from rest) and Hill prediction",
                 fontsize=9)
    return save(fig, out / "v3_spectra.png")
