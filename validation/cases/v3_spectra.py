"""V3: the predicted spectrum per sensor (AMM Floquet lines with amplitudes) against an
independent simulation, the Exudyn beam-element model.

As in the paper's eigenvalue study, backlash and mesh damping are set to zero (the system is
then exactly linear time-periodic).  Prediction: :func:`validation.spectrum.predict_spectrum`
on the AMM (default basis), transient excitation from the static deflection at t = 0 (the
start the Exudyn simulation uses): the forced lines ``k f0`` of the periodic steady state
under the load plus every basis Floquet mode's lines ``|f_k + j f0|`` with their amplitude
and decay.  Reference: the Exudyn model with beam-element shafts (other discretization,
generalized-alpha integrator), simulated from the same start; Hann amplitude spectra of
three sensors (stage 1 mesh deflection, the housing acceleration beside gear 2, gear 1's
angular velocity).

Every significant peak (above 1e-3 of the largest, 10 dB prominence, 20 Hz to ``fmax``,
frequency by parabolic interpolation of the log amplitude) must be explained by a predicted
line whose expected FFT amplitude (line amplitude times the Hann-weighted decay over the
record) is within the amplitude band, at a frequency within the per-peak tolerance:

* forced lines (exact multiples of f0): 0.1 of a bin (the interpolated estimator's
  accuracy for an isolated Hann peak), 0.5 bin when another predicted line of at least a
  tenth of its amplitude lies within 4 bins (overlapping Hann main lobes bias the peak);
* free lines of basis mode k (its basis line and sidebands): 0.1 bin plus the period error
  of the simulation's integrator at that frequency (trapezoidal bound ``f (2 pi f h)^2 /
  12``, step ``h``) plus the two models' own difference of the k-th undamped natural
  frequency at mean mesh stiffness, computed here (the beam model converges 1-3 % below
  the AMM between 0.4 and 3 kHz as its mesh is refined, 8 elements per shaft being closest:
  a model difference, reported, not tuned).

A peak is explained by a line of comparable strength (within 20 dB) at its frequency.
Amplitudes, separate checks: forced lines within 3 dB (all), free lines with a median
|difference| within 6 dB (their amplitudes are the small difference between the static start
and the periodic state, sensitive to both models' mode shapes line by line; those beyond 10
dB are listed); neither applies where the amplitude is known to be model-sensitive: forced
lines near a resonance (within the model difference plus 1 % of a natural frequency of
either model: the line's amplitude follows the resonance's position), lines with such a
neighbour within 4 bins (leakage), and the lines of a mode whose nearest neighbour lies
closer than the two models' difference of its frequency (such a mode cannot be paired one to
one between the models: close modes mix their shapes).  The tables give every peak's dB
difference.  The report gives each peak's match, the coverage of the band by the tolerance
windows of the significant lines and the chance that every peak of a random set would be
explained (coverage to the power of the number of peaks).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from models.description import Gearbox, with_value

from .base import CaseResult, Check

TITLE = "V3 Predicted lines per sensor (AMM Floquet) vs the Exudyn beam model's spectra"

FORCED_DB, FREE_DB, SENSITIVE_DB, FREE_MEDIAN_DB = 3.0, 10.0, 20.0, 6.0
ESTIMATOR_BINS = 0.1

_SIM_CACHE: dict = {}


def linear_variant(gb: Gearbox) -> Gearbox:
    """The description with backlash and mesh damping removed (the paper's V3 setting)."""
    for i in range(len(gb.meshes)):
        gb = with_value(gb, f"meshes[{i}].backlash", 0.0)
        key = "damping" if gb.meshes[i].damping is not None else "damping_ratio"
        gb = with_value(gb, f"meshes[{i}].{key}", 0.0)
    return gb


def v3_sensors(gb: Gearbox) -> list[str]:
    """Stage 1 mesh deflection, housing acceleration Z at the bearing nearest to stage 1's
    driven gear, stage 1 driver's angular velocity."""
    from ..spectrum import default_sensors

    return default_sensors(gb) + [f"{gb.meshes[0].driver}.angular_velocity"]


@dataclass(frozen=True)
class Match:
    peak_hz: float
    peak_amplitude: float
    line: object  # validation.spectrum.Line or None
    expected: float  # expected FFT amplitude of the line (0 if none)
    deviation_hz: float
    tolerance_hz: float
    db: float
    band_db: float = np.inf  # amplitude band of the matched line


def _simulate(lin: Gearbox, duration: float, elements: int, fs: float):
    from models.derived import mesh_stiffness_model
    from models.exudyn_build import simulate_exudyn
    from models.mesh_stiffness import ConstantStiffness, SinusoidalStiffness

    key = (repr(lin), duration, elements, fs)
    hit = _SIM_CACHE.get(key)
    if hit is not None:
        return hit
    smooth = all(isinstance(mesh_stiffness_model(lin, i),
                            ConstantStiffness | SinusoidalStiffness)
                 for i in range(len(lin.meshes)))
    out = simulate_exudyn(lin, model="beam", duration=duration, sample_rate_hz=fs,
                          mesh_function="symbolic" if smooth else "python",
                          elements_per_shaft=elements, static_start=True)
    _SIM_CACHE.clear()
    _SIM_CACHE[key] = out
    return out


def model_frequencies(lin: Gearbox, elements: int):
    """Undamped natural frequencies (mean mesh stiffness, ascending) of the AMM and of the
    beam model: (f_amm, f_beam)."""
    from models.exudyn_build import exudyn_natural_frequencies

    from ..amm import build_amm

    fix = lin.motor.drive == "speed"
    fa = build_amm(lin, 3, fix_motor=fix).natural_frequencies().frequencies_hz
    fb = exudyn_natural_frequencies(lin, model="beam", fix_motor=fix,
                                    elements_per_shaft=elements)["frequencies_hz"]
    m = min(fa.size, fb.size)
    return np.asarray(fa[:m]), np.asarray(fb[:m])


def match_peaks(pf, pa, lines, t, df, h, fa, fb, threshold=0.0):
    """Match each peak to the predicted line that explains it (see the module doc).

    Free lines of basis mode k: tolerance 0.1 bin + integrator period error + the two
    models' difference ``|fb_k - fa_k|`` of the k-th natural frequency.  Forced lines: 0.1
    bin; their amplitude is not checked when they lie near a resonance (within the model
    difference plus 1 % of a natural frequency of either model), where it is sensitive to
    the resonance's position.
    """
    w = np.hanning(t.size)
    out = []
    exp = np.array([ln.amplitude * np.sum(w * np.exp(-ln.decay_rate * t)) / w.sum()
                    for ln in lines])
    fl = np.array([ln.frequency_hz for ln in lines])
    free = np.array([ln.kind in ("basis", "sideband") for ln in lines])
    shift = np.abs(fb - fa)
    mode_shift = np.array([shift[ln.mode - 1] if ln.mode and ln.mode <= shift.size else
                           np.inf for ln in lines])
    # a line with a neighbour within 4 bins (Hann main lobes +-2 bins overlap) of at least
    # a tenth of its own expected amplitude (or visible, for a line itself below the
    # detection threshold): the peak's frequency and amplitude are biased by the leakage
    crowded = np.array([bool(np.any((np.abs(fl - f) < 4 * df) & (np.arange(fl.size) != i)
                                    & (exp >= min(0.1 * exp[i], threshold))))
                        for i, f in enumerate(fl)])
    est = np.where(crowded, 0.5, ESTIMATOR_BINS) * df
    tol = est + np.where(free, fl * (2 * np.pi * fl * h) ** 2 / 12 + mode_shift, 0.0)
    near = np.zeros(fl.size, bool)
    for fk, sk in zip(np.concatenate([fa, fb]), np.concatenate([shift, shift]), strict=True):
        near |= np.abs(fl - fk) <= sk + 0.01 * fk
    # a mode whose neighbour is closer than the models' difference of its frequency cannot
    # be paired one to one between the models (close modes mix): frequency only
    gap = np.minimum(np.abs(np.diff(fa, prepend=-np.inf)), np.abs(np.diff(fa, append=np.inf)))
    paired = np.array([bool(ln.mode and ln.mode <= gap.size and
                            gap[ln.mode - 1] > shift[ln.mode - 1]) for ln in lines])
    band = np.where(free, np.where(paired & ~crowded, FREE_DB, SENSITIVE_DB),
                    np.where(near | crowded, SENSITIVE_DB, FORCED_DB))
    for f, a in zip(pf, pa, strict=True):
        dev = f - fl
        db = 20 * np.log10(np.maximum(a, 1e-300) / np.maximum(exp, 1e-300))
        ok = (np.abs(dev) <= tol) & (np.abs(db) <= SENSITIVE_DB)
        if ok.any():
            k = int(np.flatnonzero(ok)[np.argmax(exp[ok])])
            out.append(Match(float(f), float(a), lines[k], float(exp[k]), float(dev[k]),
                             float(tol[k]), float(db[k]), float(band[k])))
        else:
            k = int(np.argmin(np.abs(dev) / tol - np.log10(np.maximum(exp, 1e-300))))
            out.append(Match(float(f), float(a), None, float(exp[k]), float(dev[k]),
                             float(tol[k]), float(db[k]), float(band[k])))
    return out, exp, tol


def coverage(lines, exp, tol, threshold, fmin, fmax) -> float:
    """Fraction of [fmin, fmax] within the tolerance of a line that could be seen (expected
    amplitude above ``threshold``)."""
    grid = np.linspace(fmin, fmax, 200001)
    hit = np.zeros(grid.size, bool)
    for ln, e, tl in zip(lines, exp, tol, strict=True):
        if e >= threshold:
            hit |= np.abs(grid - ln.frequency_hz) <= tl
    return float(hit.mean())


def run(gb: Gearbox, quick: bool = False, out: Path | None = None, progress=None,
        prediction_gearbox: Gearbox | None = None, elements_per_shaft: int = 8,
        rel_height: float = 1e-3) -> CaseResult:
    """Run V3.  ``prediction_gearbox`` (default ``gb``) is the description the prediction
    is computed from: a deliberately different one makes the check fail."""
    from models.exudyn_sensors import exudyn_signals

    from ..spectra import amplitude_spectrum, find_peaks
    from ..spectrum import predict_spectrum

    t0 = time.perf_counter()
    step = progress or (lambda msg: None)
    lin = linear_variant(gb)
    pred_gb = linear_variant(prediction_gearbox) if prediction_gearbox is not None else lin
    fs = 20000.0
    duration = 0.15 if quick else 0.4
    fmax = 3000.0 if quick else 4000.0
    names = v3_sensors(lin)
    step(f"V3: Floquet prediction (AMM, transient from the static deflection, {fmax:g} Hz)")
    pred = predict_spectrum(pred_gb, names, excitation="transient", initial="static",
                            fmax_hz=fmax, min_relative=1e-7)
    step(f"V3: Exudyn beam model, {elements_per_shaft} elements per shaft, {duration:g} s "
         f"at {fs:g} Hz")
    sim = _simulate(lin, duration, elements_per_shaft, fs)
    sig = exudyn_signals(sim, names)
    t = np.asarray(sim["t"]) - float(sim["t"][0])
    h = 0.25 / fs  # simulate_exudyn's default step
    fa, fb = model_frequencies(lin, elements_per_shaft)
    # modes up to twice the band (paired by order; far above, the pairing means nothing)
    fa, fb = fa[fa < 2 * fmax], fb[fa < 2 * fmax]
    inband = fa < fmax
    model_rel = float(np.max(np.abs(fb[inband] / fa[inband] - 1)))
    checks, tables, specs, matched = [], [], {}, {}
    all_matches = []
    cov_all = []
    for nm in names:
        x = sig[nm]
        s = amplitude_spectrum(x, fs)
        specs[nm] = s
        pf, pa = find_peaks(s, rel_height=rel_height, prominence_db=10.0, fmin=20.0,
                            fmax=fmax)
        lines = list(pred.sensors[nm].lines)
        thr = rel_height * (pa.max() if pa.size else 0.0) * 10 ** (-FREE_DB / 20)
        m, exp, tol = match_peaks(pf, pa, lines, t, s.resolution_hz, h, fa, fb, thr)
        matched[nm] = (m, lines, exp)
        all_matches += m
        bad = [x for x in m if x.line is None]
        cov = coverage(lines, exp, tol, thr, 20.0, fmax)
        cov_all.append(cov)
        checks.append(Check(
            f"peaks_explained[{nm}]", bool(pred.success and m and not bad),
            f"every significant peak (> {rel_height:g} of max, 10 dB prominence, 20-{fmax:g} "
            f"Hz) explained by a predicted line of comparable strength (within "
            f"{SENSITIVE_DB:g} dB) at its frequency: forced lines within {ESTIMATOR_BINS:g} "
            "bin (0.5 with a neighbour within 4 bins), free lines within that plus the "
            "integrator's period error plus the models' difference of that mode's frequency "
            f"(up to {model_rel:.2%})",
            {"peaks": len(m), "unexplained": len(bad),
             "unexplained_hz": [round(x.peak_hz, 2) for x in bad],
             "max_abs_deviation_over_tolerance": max(
                 (abs(x.deviation_hz) / x.tolerance_hz for x in m if x.line), default=np.nan),
             "max_abs_db": max((abs(x.db) for x in m if x.line), default=np.nan),
             "coverage": cov, "chance_all_explained": cov ** len(m) if m else np.nan}))
        tables.append((f"Peaks of {nm} ({pred.sensors[nm].unit})",
                       ["peak (Hz)", "amplitude", "predicted", "origin", "kind",
                        "dev (Hz)", "tol (Hz)", "dB"],
                       [[f"{x.peak_hz:.2f}", f"{x.peak_amplitude:.3g}", f"{x.expected:.3g}",
                         x.line.origin if x.line else "UNEXPLAINED",
                         x.line.kind if x.line else "", f"{x.deviation_hz:+.2f}",
                         f"{x.tolerance_hz:.2f}", f"{x.db:+.1f}"] for x in m]))
    forced = [x for x in all_matches if x.line is not None and x.line.kind in
              ("mesh", "forced") and x.band_db == FORCED_DB]
    bad_f = [x for x in forced if abs(x.db) > FORCED_DB]
    checks.append(Check(
        "forced_line_amplitudes", bool(forced and not bad_f),
        f"every matched forced line away from resonances and neighbours within {FORCED_DB:g} "
        "dB of its prediction (all sensors)",
        {"lines": len(forced), "outside": [f"{x.peak_hz:.1f} Hz {x.db:+.1f} dB"
                                           for x in bad_f],
         "max_abs_db": max((abs(x.db) for x in forced), default=np.nan)}))
    free_m = [x for x in all_matches if x.line is not None and x.line.kind in
              ("basis", "sideband") and x.band_db == FREE_DB]
    med = float(np.median([abs(x.db) for x in free_m])) if free_m else np.nan
    checks.append(Check(
        "free_line_amplitudes", bool(free_m and med <= FREE_MEDIAN_DB),
        f"median |dB| of the matched free lines of paired, isolated modes <= "
        f"{FREE_MEDIAN_DB:g} dB (a factor 2: free-line amplitudes are the small "
        "difference of the static start and the periodic state, model-sensitive line by "
        "line; the typical level must be right)",
        {"lines": len(free_m), "median_abs_db": med,
         "beyond_10_db": [f"{x.peak_hz:.1f} Hz {x.db:+.1f} dB" for x in free_m
                          if abs(x.db) > FREE_DB]}))
    n_free = sum(1 for x in all_matches if x.line is not None and x.line.kind in
                 ("basis", "sideband"))
    checks.append(Check(
        "free_lines_seen", n_free >= 3,
        "at least 3 peaks explained by free Floquet lines (basis or sideband): the check "
        "is not only about the forced mesh lines",
        {"free_line_peaks": n_free, "model_frequency_difference": model_rel,
         "resolution_hz": 1.0 / duration, "record_s": duration,
         "beam_elements_per_shaft": elements_per_shaft, "step_s": h,
         "prediction": pred.message, "reduction": pred.details.get("reduction"),
         "exudyn_realtime_factor": sim.get("realtime_factor")}))
    figs = ()
    if out is not None:
        units = {nm: pred.sensors[nm].unit for nm in names}
        fig = _spectra_figure(Path(out), specs, matched, fmax, gb.operating.speed_rpm,
                              elements_per_shaft, units)
        figs = (fig,)
        checks = [Check(c.name, c.passed, c.criterion, c.values, figs) for c in checks]
    notes = __doc__.split("\n", 1)[1].strip() + (
        f"\n\nRecord {duration:g} s (resolution {1 / duration:.2f} Hz) at {fs:g} Hz, beam "
        f"mesh {elements_per_shaft} elements per shaft, model frequency difference "
        f"{model_rel:.2%}, band coverage per sensor "
        + ", ".join(f"{c:.1%}" for c in cov_all) + ".")
    return CaseResult("V3", TITLE, tuple(checks), figs, notes=notes, tables=tuple(tables),
                      wall_time_s=time.perf_counter() - t0)


def _spectra_figure(out: Path, specs, matched, fmax, rpm, elements, units) -> str:
    """Simulated spectra with the predicted lines at their expected amplitudes."""
    import matplotlib.pyplot as plt

    from ..figures import save

    colors = {"mesh": "C3", "forced": "C2", "basis": "C0", "sideband": "C1"}
    fig, axes = plt.subplots(len(specs), 1, figsize=(9, 2.8 * len(specs)), squeeze=False)
    for ax, (nm, s) in zip(axes[:, 0], specs.items(), strict=True):
        sel = s.f <= fmax
        ax.semilogy(s.f[sel], np.maximum(s.amplitude[sel], 1e-300), "k-", lw=0.5,
                    label=f"Exudyn beam ({elements} el./shaft), Hann")
        top = s.amplitude[sel].max()
        m, lines, exp = matched[nm]
        seen = set()
        for ln, e in zip(lines, exp, strict=True):
            if e < top * 1e-5 or ln.frequency_hz > fmax:
                continue
            lab = f"predicted {ln.kind}" if ln.kind not in seen else None
            seen.add(ln.kind)
            ax.vlines(ln.frequency_hz, top * 1e-6, e, color=colors[ln.kind], lw=0.8,
                      label=lab)
        bad = [(x.peak_hz, x.peak_amplitude) for x in m if x.line is None]
        if bad:
            ax.plot(*zip(*bad, strict=True), "x", color="m", ms=8, label="peak UNEXPLAINED")
        ax.set_ylim(top * 1e-6, top * 3)
        ax.set_xlim(0, fmax)
        ax.set_ylabel(f"{nm}\n({units[nm]})", fontsize=7)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    axes[-1, 0].set_xlabel("frequency (Hz)")
    fig.suptitle(f"V3 at {rpm:g} rpm: predicted lines at their expected FFT amplitude (AMM "
                 "Floquet) over the Exudyn beam model's spectra", fontsize=9)
    return save(fig, out / "v3_spectra.png")
