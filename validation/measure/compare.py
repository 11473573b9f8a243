"""Compare a measurement with the predicted spectral lines: peaks explained or unexplained,
strong predicted lines missed.

Interface of a predicted line (duck-typed; :class:`validation.spectrum.healthy.Line` has it):
``frequency_hz`` (Hz), ``amplitude`` (peak amplitude of the line in ``unit``, NaN when not
predicted), ``unit`` (SI), ``origin`` (label), ``kind`` (``"mesh"``, ``"forced"``,
``"basis"``, ``"sideband"``).  :func:`predict_lines` gets them from
:func:`validation.spectrum.healthy.predict_spectrum`; :func:`fallback_lines` gives the
frequencies only (amplitudes NaN).

Per channel (Welch PSD at the measurement's ``resolution_hz``, default 1 Hz):

* measured peaks: lines standing 10 dB above the running-median floor
  (:func:`~validation.measure.signal.find_lines`, two-bin Hann interpolation) and resonances
  (:func:`~validation.measure.signal.find_resonances`), merged within two bins; a local
  maximum inside a resonance's half-power band counts as that resonance unless it stands
  20 dB above the floor;
* a peak is *explained* by the nearest predicted line within the tolerance: two bins plus
  ``1e-4 f`` for mesh and forced lines (kinematically exact: multiples of the mesh
  fundamental), ``max(2 bins, rel_tol f)`` for basis and sideband lines (a model's natural
  frequencies are uncertain by ``rel_tol``, 1 % by default); it gets the line's origin, the
  frequency error, and the amplitude ratio in dB (measured / predicted line amplitude) where
  the prediction has an amplitude comparable with a stationary line (mesh and forced lines;
  free-decay lines of a transient have no stationary amplitude: NaN);
* *missed lines*: predicted mesh/forced lines at least ``strong`` (10 %) of the sensor's
  strongest one that no measured peak matches and where the measured amplitude spectrum
  stays below half the predicted amplitude (a line hidden on a resonance is not missed).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from floquet.resultstyle import ResultFields
from models.description.gearbox import with_value
from models.gears.geometry import fundamental_hz, mesh_frequencies_hz, shaft_speed_ratios
from models.sensors import resolve
from validation.common.io import atomic_folder, write_json_atomic, write_text_atomic
from validation.common.jsonify import json_ready, json_text
from validation.measure.description import load_measurement
from validation.measure.identify import frequency_shift, model_frequencies
from validation.measure.readers import read_measurement
from validation.measure.report import compare_figure, compare_markdown, to_html
from validation.measure.sensors import check_sensors
from validation.measure.signal import (
    constant_speed_angle,
    find_lines,
    find_resonances,
    shaft_angle,
    tach_pulses,
    welch_psd,
)
from validation.spectrum import predict_spectrum

__all__ = ["PredictedLine", "ChannelComparison", "CompareResult", "predict_lines",
           "fallback_lines", "compare_record", "shaft_angle_of", "run_compare"]

COMPARE_FILES = ("report.md", "report.html", "compare.json")


@dataclass(frozen=True)
class PredictedLine:
    frequency_hz: float
    amplitude: float
    unit: str
    origin: str
    kind: str


def fallback_lines(gb, sensors, fmax: float, speed_rpm: float, n_sidebands: int = 1):
    """Line frequencies without amplitudes: mesh-fundamental multiples (mesh harmonics
    labelled), damped natural frequencies at mean stiffness (the basis frequencies to within
    the periodic shift) and their sidebands ``+- j f0``."""
    gb = with_value(gb, "operating.speed_rpm", float(speed_rpm))
    f0 = fundamental_hz(gb)
    meshf = mesh_frequencies_hz(gb)
    units = {s.name: s.unit for s in resolve(gb, sensors)}
    fn = model_frequencies(gb)
    d, _ = frequency_shift(gb, fn, "damped")
    basis = fn + d
    lines = []
    for j in range(1, int(fmax / f0) + 1):
        f = j * f0
        lab = [f"{m} mesh x{round(f / v)}" for m, v in meshf.items()
               if abs(f / v - round(f / v)) < 1e-9]
        lines.append((f, " = ".join(lab) if lab else f"{j} f0", "mesh" if lab else "forced"))
    for k, fb in enumerate(basis, start=1):
        if fb <= fmax:
            lines.append((fb, f"basis mode {k}", "basis"))
        for j in range(1, n_sidebands + 1):
            for sgn in (1, -1):
                f = fb + sgn * j * f0
                if 0 < f <= fmax:
                    lines.append((f, f"mode {k} {'+' if sgn > 0 else '-'} {j} f0", "sideband"))
    out = {}
    for s in sensors:
        out[s] = [PredictedLine(f, math.nan, units[s], o, kd) for f, o, kd in lines]
    return out


def predict_lines(gb, sensors, *, model: str = "amm", excitation: str = "load",
                  fmax: float = 5000.0, speed_rpm: float | None = None):
    """Predicted lines per sensor and a note on where they come from.

    ``excitation="load"`` (default, fast): the mesh and forced lines with amplitudes from the
    spectrum command's load excitation, plus the basis and sideband frequencies of
    :func:`fallback_lines` (damped modes at mean stiffness, amplitudes NaN).  Any other
    excitation of the spectrum command (``transient``, slow: Floquet shapes of every mode)
    gives its own lines only.
    """
    rpm = gb.operating.speed_rpm if speed_rpm is None else speed_rpm
    res = predict_spectrum(gb, list(sensors), model=model, speed_rpm=rpm,
                           excitation=excitation, fmax_hz=fmax)
    out = {k: list(v.lines) for k, v in res.sensors.items()}
    note = (f"predicted by the spectrum command ({model}, {excitation} excitation at "
            f"{rpm:g} rpm): {res.message}")
    if excitation == "load":
        free = fallback_lines(gb, sensors, fmax, rpm)
        for k in out:
            out[k] += [ln for ln in free[k] if ln.kind in ("basis", "sideband")]
        note += ("; basis and sideband frequencies from the damped modes at mean mesh "
                 "stiffness (no amplitudes)")
    if not res.success:
        note = "NOT converged: " + note
    return out, note


@dataclass(frozen=True, repr=False)
class ChannelComparison(ResultFields):
    """One channel of :func:`compare_record`: its PSD, measured peaks, missed lines."""

    UNITS = {"resolution_hz": "Hz"}
    name: str
    sensor: str
    unit: str
    resolution_hz: float
    psd: object
    peaks: list
    missed_lines: list
    lines: list
    clipped: bool = False

    def to_dict(self) -> dict:
        return {"sensor": self.sensor, "unit": self.unit, "resolution_hz": self.resolution_hz,
                "clipped": self.clipped, "psd": self.psd.describe(), "peaks": self.peaks,
                "missed_lines": self.missed_lines}


@dataclass(frozen=True, repr=False)
class CompareResult(ResultFields):
    """A measurement against the predicted lines (:func:`compare_record`), per channel."""

    UNITS = {"speed_rpm": "rpm", "seconds": "s"}

    def _summary(self) -> str:
        msg = " ".join(str(self.message).split())
        return f"{len(self.channels)} channels, {self.prediction}, {self.speed_rpm:.6g} rpm, {msg}"
    channels: dict
    prediction: str
    speed_rpm: float
    success: bool
    message: str
    seconds: float
    details: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"channels": {k: c.to_dict() for k, c in self.channels.items()},
                "prediction": self.prediction, "speed_rpm": self.speed_rpm,
                "success": self.success, "message": self.message, "seconds": self.seconds}

    def plot(self, name: str, path):
        """Measured amplitude spectrum of one channel with the predicted lines overlaid."""
        return compare_figure(self.channels[name], path, self.prediction)


def _tolerance(kind: str, f: float, res: float, rel_tol: float) -> float:
    if kind in ("mesh", "forced"):
        return 2 * res + 1e-4 * f
    return max(2 * res, rel_tol * f)


def _measured_peaks(psd, fmax):
    lines = find_lines(psd, min_snr_db=10.0, fmin=2 * psd.resolution_hz, fmax=fmax)
    res = find_resonances(psd, fmin=2 * psd.resolution_hz, fmax=fmax)
    # a resonance wider than the window shows local maxima on its top: those within its
    # half-power band are the resonance, unless they stand 20 dB above the floor (a line)
    bands = [(f - w / 2, f + w / 2) for f, w in zip(res.frequency_hz, res.width_hz,
                                                    strict=True)]
    peaks = [(f, a, s, "line") for f, a, s in zip(lines.frequency_hz, lines.amplitude,
                                                   lines.snr_db, strict=True)
             if s >= 20.0 or not any(lo - psd.resolution_hz <= f <= hi + psd.resolution_hz
                                     for lo, hi in bands)]
    for f, s in zip(res.frequency_hz, res.snr_db, strict=True):
        if not any(abs(f - p[0]) <= 2 * psd.resolution_hz for p in peaks):
            k = int(np.argmin(np.abs(psd.f - f)))
            peaks.append((f, float(psd.amplitude[k]), s, "resonance"))
    peaks.sort()
    return peaks


def compare_record(record, lines_by_sensor: dict, *, fmax: float | None = None,
                   rel_tol: float = 0.01, strong: float = 0.1, resolution_hz: float = 1.0,
                   prediction: str = "", speed_rpm: float = math.nan) -> CompareResult:
    """Compare every vibration channel of a record with the lines of its sensor."""
    t0 = time.perf_counter()
    out = {}
    n_unexplained = 0
    for name, d in record.vibration.items():
        band = min(0.4 * d.fs, 5000.0) if fmax is None else fmax
        psd = welch_psd(d.x, d.fs, resolution_hz)
        res = psd.resolution_hz
        lines = [ln for ln in lines_by_sensor[d.channel.sensor] if ln.frequency_hz <= band]
        lf = np.array([ln.frequency_hz for ln in lines])
        peaks = []
        matched = set()
        for f, a, snr, how in _measured_peaks(psd, band):
            best, err = None, math.inf
            for i, ln in enumerate(lines):
                e = f - ln.frequency_hz
                if abs(e) <= _tolerance(ln.kind, ln.frequency_hz, res, rel_tol) and \
                        abs(e) < abs(err):
                    best, err = i, e
            entry = {"frequency_hz": float(f), "amplitude": float(a), "snr_db": float(snr),
                     "shape": how, "explained": best is not None, "origin": None,
                     "kind": None, "frequency_error_hz": None, "amplitude_ratio_db": None}
            if best is not None:
                ln = lines[best]
                matched.add(best)
                ratio = None
                if ln.kind in ("mesh", "forced") and how == "line" and \
                        math.isfinite(ln.amplitude) and ln.amplitude > 0:
                    ratio = float(20 * math.log10(a / ln.amplitude))
                entry.update(origin=ln.origin, kind=ln.kind, frequency_error_hz=float(err),
                             amplitude_ratio_db=ratio)
            else:
                n_unexplained += 1
            peaks.append(entry)
        forced = [i for i, ln in enumerate(lines) if ln.kind in ("mesh", "forced")
                  and math.isfinite(ln.amplitude)]
        top = max((lines[i].amplitude for i in forced), default=0.0)
        missed = []
        for i in forced:
            ln = lines[i]
            if i in matched or ln.amplitude < strong * top or ln.frequency_hz < 2 * res:
                continue
            k = int(np.argmin(np.abs(psd.f - ln.frequency_hz)))
            if psd.amplitude[k] >= 0.5 * ln.amplitude:
                continue  # present but not resolved as a peak (e.g. on a resonance)
            missed.append({"frequency_hz": float(ln.frequency_hz),
                           "amplitude": float(ln.amplitude), "origin": ln.origin,
                           "kind": ln.kind, "measured_amplitude": float(psd.amplitude[k])})
        del lf
        out[name] = ChannelComparison(name, d.channel.sensor, lines[0].unit if lines else "",
                                      float(res), psd, peaks, missed, lines, d.clipped)
    n_missed = sum(len(c.missed_lines) for c in out.values())
    clipped = [k for k, c in out.items() if c.clipped]
    msg = (f"{sum(len(c.peaks) for c in out.values())} peaks, {n_unexplained} unexplained; "
           f"{n_missed} strong predicted line(s) not seen")
    if clipped:
        msg += f"; clipped channel(s): {', '.join(clipped)}"
    return CompareResult(out, prediction, float(speed_rpm), not clipped, msg,
                         time.perf_counter() - t0)


def _speed(record, gb):
    meas = record.measurement
    if meas.speed_rpm is not None:
        return meas.speed_rpm, ""
    tach = record.tachometer
    tp = tach_pulses(tach.x, tach.fs)
    if tp.size < 3:
        raise ValueError(f"measurement.tachometer = {meas.tachometer!r}: {tp.size} pulses "
                         "found: expected >= 3")
    shaft = meas.shaft or gb.motor.shaft
    ratio = shaft_speed_ratios(gb)
    if shaft not in ratio:
        raise ValueError(f"measurement.shaft = {shaft!r}: expected one of "
                         f"{', '.join(ratio)}")
    rev_s = np.diff(tp) * meas.pulses_per_rev
    rpm_shaft = 60.0 / rev_s
    motor = rpm_shaft / float(ratio[shaft])
    spread = float((motor.max() - motor.min()) / motor.mean())
    note = f"speed from the tachometer: {motor.mean():.2f} rpm (spread {100 * spread:.2g} %)"
    return float(motor.mean()), note


def shaft_angle_of(record, gb, shaft: str):
    """Angle function of ``shaft`` over the record (for TSA and order tracking per shaft):
    from the tachometer (pulses per revolution of ``measurement.shaft``, scaled by the
    speed ratio of the gear train) or, at constant speed, ``2 pi f_shaft t``.

    Returns (angle(t) in rad, t_first, t_last) as :func:`validation.measure.signal.shaft_angle`.
    """
    ratio = shaft_speed_ratios(gb)
    if shaft not in ratio:
        raise ValueError(f"shaft = {shaft!r}: expected one of {', '.join(ratio)}")
    meas = record.measurement
    if meas.speed_rpm is not None:
        return constant_speed_angle(meas.speed_rpm / 60 * float(ratio[shaft]), record.duration)
    tach = record.tachometer
    seen = meas.shaft or gb.motor.shaft
    return shaft_angle(tach_pulses(tach.x, tach.fs), meas.pulses_per_rev,
                       float(ratio[shaft] / ratio[seen]))


def run_compare(args, gb) -> int:
    """The ``compare`` command (see :mod:`validation.cli.measure`) on the description ``gb``
    (``--config`` and ``--set``, loaded by the command line)."""
    meas = load_measurement(args.measurement)
    check_sensors(meas, gb)
    res_hz = meas.resolution_hz or 1.0
    record = read_measurement(meas, res_hz)
    rpm, note = _speed(record, gb)
    sensors = sorted({c.sensor for c in meas.vibration_channels})
    fs = min(d.fs for d in record.vibration.values())
    band = min(0.4 * fs, 5000.0) if args.fmax is None else args.fmax
    lines, pred = predict_lines(gb, sensors, model=args.model, excitation=args.excitation,
                                fmax=band, speed_rpm=rpm)
    res = compare_record(record, lines, fmax=band, resolution_hz=res_hz, prediction=pred,
                         speed_rpm=rpm)
    if note:
        res = CompareResult(res.channels, res.prediction, res.speed_rpm, res.success,
                            res.message + "; " + note, res.seconds)
    data = json_ready(res.to_dict())
    if args.out:
        out = Path(args.out)
        names = list(res.channels)
        pngs = tuple(f"{n}.png" for n in names)
        with atomic_folder(out, COMPARE_FILES + pngs) as tmp:
            figs = {n: compare_figure(res.channels[n], tmp / f"{n}.png", res.prediction)
                    for n in names}
            md = compare_markdown(res, figs)
            write_text_atomic(tmp / "report.md", md)
            write_text_atomic(tmp / "report.html", to_html(md, "measurement comparison"))
            write_json_atomic(tmp / "compare.json", data)
    if args.json:
        print(json_text(data))
    else:
        print(res.message)
        for n, c in res.channels.items():
            un = [p for p in c.peaks if not p["explained"]]
            at = ", ".join(f"{p['frequency_hz']:.1f}" for p in un[:8])
            print(f"  {n} ({c.sensor}): {len(c.peaks)} peaks, {len(un)} unexplained"
                  + (f" at {at} Hz" if un else ""))
        if args.out:
            print(f"wrote {args.out}/")
    return 0 if res.success else 1
