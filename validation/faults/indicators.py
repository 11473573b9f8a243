"""Gear condition indicators from vibration signals (simulated or measured).

Definitions follow the review of Lebold, McClintic, Campbell, Byington & Maynard (2000,
"Review of vibration analysis methods for gearbox diagnostics and prognostics") and Hanna,
Hatch et al. (GE Bently, sideband energy ratio).  ``x`` is a signal sampled at ``fs`` (Hz)
at constant speed; the shaft of interest turns at ``shaft_hz`` and carries a gear of
``teeth`` teeth, so its mesh harmonics are the shaft orders ``m * teeth``.

* :func:`tsa` -- time-synchronous average: the signal resampled to ``n`` points per
  revolution (cubic spline) and averaged over the whole revolutions of the record.
  Components not synchronous with the shaft are attenuated by the comb filter
  ``|sin(pi M f/f_s) / (M sin(pi f/f_s))|`` over M revolutions.
* :func:`residual_signal` -- the TSA without its mesh harmonics and shaft orders
  ``1..shaft_orders`` (by zeroing those orders of its spectrum);
  :func:`difference_signal` -- the residual also without the first-order sidebands
  (orders ``m z +- 1``) of the mesh harmonics.
* :func:`rms`, :func:`kurtosis` (normalised fourth moment, 3 for Gaussian noise, 1.5 for a
  sinusoid).
* :func:`fm0` -- peak-to-peak of the TSA over the sum of its mesh-harmonic amplitudes.
* :func:`fm4` -- kurtosis of the difference signal; :func:`m6a` -- its normalised sixth
  moment (15 for Gaussian noise, 2.5 for a sinusoid).
* :func:`na4` -- fourth moment of the residual over the square of the mean residual
  variance of the record and of earlier records (the trend history); without history it is
  the kurtosis of the residual.
* :func:`sideband_level` -- amplitudes of the sidebands of order ``+-k`` around a mesh
  harmonic, and :func:`sideband_energy_ratio` -- sum of the amplitudes of the first
  ``n_sidebands`` (6) sidebands on both sides of a mesh harmonic over that harmonic's
  amplitude.

Order amplitudes are those of the TSA's discrete Fourier series: ``A_k = 2 |X_k| / n``
(the amplitude of a cosine at shaft order k).  A quantity with a zero denominator (a
difference signal that is identically zero) is NaN, not a number.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

from floquet.resultstyle import ResultBunch, ResultFields

__all__ = [
    "TSAResult",
    "FaultIndicators",
    "tsa",
    "order_amplitudes",
    "residual_signal",
    "difference_signal",
    "rms",
    "kurtosis",
    "fm0",
    "fm4",
    "m6a",
    "na4",
    "sideband_level",
    "sideband_energy_ratio",
    "indicators",
]


@dataclass(frozen=True, repr=False)
class TSAResult(ResultFields):
    """Time-synchronous average of one shaft.

    Attributes
    ----------
    average : (n,) array
        One revolution, signal units, starting at the record's first sample.
    n_revolutions : int
        Whole revolutions averaged.
    shaft_hz : float
    angle : (n,) array
        Shaft angle of the samples (revolutions, 0 .. (n-1)/n).
    """

    UNITS = {"shaft_hz": "Hz", "angle": "rev"}
    DESCRIPTIONS = {"average": "one revolution's average (signal units)"}
    INDEX = "angle"

    average: np.ndarray
    n_revolutions: int
    shaft_hz: float
    angle: np.ndarray

    @property
    def samples_per_revolution(self) -> int:
        return self.average.size


def _check_signal(x, name="x") -> np.ndarray:
    x = np.asarray(x, float)
    if x.ndim != 1 or x.size < 4 or not np.all(np.isfinite(x)):
        raise ValueError(f"{name}: expected a 1-D array of >= 4 finite samples")
    return x


def tsa(x, fs: float, shaft_hz: float, samples_per_revolution: int | None = None,
        t0: float = 0.0) -> TSAResult:
    """Time-synchronous average of ``x`` (sampled at ``fs`` Hz, first sample at ``t0``) over
    the revolutions of a shaft turning at ``shaft_hz`` (constant speed).

    ``samples_per_revolution`` defaults to ``round(fs / shaft_hz)`` (rounded up to even).
    """
    x = _check_signal(x)
    if not (fs > 0 and shaft_hz > 0):
        raise ValueError(f"fs = {fs!r}, shaft_hz = {shaft_hz!r}: expected positive numbers")
    n = samples_per_revolution or int(round(fs / shaft_hz))
    n += n % 2
    duration = (x.size - 1) / fs
    # whole revolutions whose n samples lie in the record (the last at (n-1)/n of a turn)
    n_rev = int(np.floor(duration * shaft_hz + 1.0 / n + 1e-9))
    if n_rev < 1:
        raise ValueError(f"x: {duration:g} s of signal, expected at least one revolution "
                         f"({1 / shaft_hz:g} s)")
    t = np.arange(x.size) / fs
    ratio = fs / (n * shaft_hz)
    if abs(ratio - round(ratio)) < 1e-9:  # revolution samples are record samples
        step = int(round(ratio))
        y = x[: n_rev * n * step: step]
    else:
        tq = (np.arange(n_rev * n) / n) / shaft_hz
        y = CubicSpline(t, x)(tq)
    avg = y.reshape(n_rev, n).mean(axis=0)
    return TSAResult(avg, n_rev, float(shaft_hz), np.arange(n) / n)


def _avg(a) -> np.ndarray:
    return a.average if isinstance(a, TSAResult) else _check_signal(a, "tsa")


def order_amplitudes(average) -> np.ndarray:
    """Amplitudes ``A_k`` (signal units) of shaft orders k = 0 .. n/2 of one revolution."""
    a = _avg(average)
    X = np.fft.rfft(a) / a.size
    A = 2 * np.abs(X)
    A[0] /= 2
    if a.size % 2 == 0:
        A[-1] /= 2
    return A


def _mesh_orders(n: int, teeth: int) -> np.ndarray:
    return np.arange(teeth, n // 2 + 1, teeth)


def _filtered(average, teeth: int, shaft_orders: int, sidebands: int) -> np.ndarray:
    a = _avg(average)
    n = a.size
    if not (isinstance(teeth, int | np.integer) and 1 <= teeth < n // 2):
        raise ValueError(f"teeth = {teeth!r}: expected an integer from 1 to {n // 2 - 1} "
                         f"(the TSA has {n} samples per revolution)")
    X = np.fft.rfft(a)
    remove = {0}
    remove.update(range(1, shaft_orders + 1))
    for m in _mesh_orders(n, teeth):
        for k in range(-sidebands, sidebands + 1):
            remove.add(int(m + k))
    idx = np.array(sorted(i for i in remove if 0 <= i < X.size))
    X[idx] = 0.0
    return np.fft.irfft(X, n)


def residual_signal(average, teeth: int, shaft_orders: int = 1) -> np.ndarray:
    """TSA without the mean, shaft orders 1..``shaft_orders`` and the mesh harmonics."""
    return _filtered(average, teeth, shaft_orders, 0)


def difference_signal(average, teeth: int, shaft_orders: int = 1) -> np.ndarray:
    """Residual signal also without the first-order sidebands of the mesh harmonics."""
    return _filtered(average, teeth, shaft_orders, 1)


def rms(x) -> float:
    x = _check_signal(x)
    return float(np.sqrt(np.mean(x**2)))


def _moment_ratio(x, k: int, var=None, scale=0.0) -> float:
    """``m_k / m2^(k/2)``; NaN when the variance is round-off of a signal of rms ``scale``."""
    x = np.asarray(x, float)
    d = x - x.mean()
    v = np.mean(d**2) if var is None else var
    if not v > max(1e-300, (1e-10 * scale) ** 2) or not np.isfinite(v):
        return float("nan")
    return float(np.mean(d**k) / v ** (k // 2))


def kurtosis(x) -> float:
    """Normalised fourth central moment ``m4 / m2^2`` (3 for Gaussian noise)."""
    return _moment_ratio(_check_signal(x), 4)


def fm0(average, teeth: int) -> float:
    """Peak-to-peak of the TSA over the sum of its mesh-harmonic amplitudes."""
    a = _avg(average)
    A = order_amplitudes(a)
    s = float(A[_mesh_orders(a.size, teeth)].sum())
    return float(np.ptp(a) / s) if s > 0 else float("nan")


def fm4(average, teeth: int, shaft_orders: int = 1) -> float:
    """Kurtosis of the difference signal (3 for a healthy gear's Gaussian-like residue)."""
    return _moment_ratio(difference_signal(average, teeth, shaft_orders), 4,
                         scale=rms(_avg(average)))


def m6a(average, teeth: int, shaft_orders: int = 1) -> float:
    """Normalised sixth moment ``m6 / m2^3`` of the difference signal."""
    return _moment_ratio(difference_signal(average, teeth, shaft_orders), 6,
                         scale=rms(_avg(average)))


def na4(average, teeth: int, history_variances=(), shaft_orders: int = 1) -> float:
    """Fourth moment of the residual over the squared mean variance of the residuals of
    this record and of earlier records (``history_variances``, signal units squared)."""
    r = residual_signal(average, teeth, shaft_orders)
    d = r - r.mean()
    v = np.mean(np.concatenate([[np.mean(d**2)], np.asarray(history_variances, float)]))
    return _moment_ratio(r, 4, var=v, scale=rms(_avg(average)))


def sideband_level(average, teeth: int, harmonic: int = 1, order: int = 1) -> tuple:
    """Amplitudes (lower, upper) of the sidebands of shaft order ``order`` around mesh
    harmonic ``harmonic`` (signal units)."""
    A = order_amplitudes(average)
    m = harmonic * teeth
    if m + order >= A.size or m - order < 1:
        raise ValueError(f"harmonic = {harmonic}, order = {order}: beyond the TSA's "
                         f"{A.size - 1} orders")
    return float(A[m - order]), float(A[m + order])


def sideband_energy_ratio(average, teeth: int, harmonic: int = 1, n_sidebands: int = 6) -> float:
    """Sum of the amplitudes of sidebands 1..``n_sidebands`` on both sides of mesh harmonic
    ``harmonic`` over that harmonic's amplitude."""
    A = order_amplitudes(average)
    m = harmonic * teeth
    if m + n_sidebands >= A.size or m - n_sidebands < 1:
        raise ValueError(f"harmonic = {harmonic}, n_sidebands = {n_sidebands}: beyond the "
                         f"TSA's {A.size - 1} orders")
    side = A[m - n_sidebands: m].sum() + A[m + 1: m + n_sidebands + 1].sum()
    return float(side / A[m]) if A[m] > 0 else float("nan")


class FaultIndicators(ResultBunch):
    """The condition indicators of one signal (:func:`indicators`): a flat mapping of floats.

    ``rms``, ``tsa_rms`` (signal units), ``kurtosis``, ``fm0``, ``fm4``, ``na4``, ``m6a``,
    ``sideband_level`` (signal units), ``sideband_energy_ratio`` (dimensionless) and
    ``n_revolutions`` averaged.
    """

    UNITS = {"kurtosis": "-", "fm0": "-", "fm4": "-", "na4": "-", "m6a": "-",
             "sideband_energy_ratio": "-"}


def indicators(x, fs: float, shaft_hz: float, teeth: int,
               samples_per_revolution=None) -> FaultIndicators:
    """All indicators of one signal for one shaft/gear: a flat mapping of floats."""
    avg = tsa(x, fs, shaft_hz, samples_per_revolution)
    lo, hi = sideband_level(avg, teeth)
    return FaultIndicators({
        "rms": rms(x),
        "kurtosis": kurtosis(x),
        "tsa_rms": rms(avg.average),
        "fm0": fm0(avg, teeth),
        "fm4": fm4(avg, teeth),
        "na4": na4(avg, teeth),
        "m6a": m6a(avg, teeth),
        "sideband_level": lo + hi,
        "sideband_energy_ratio": sideband_energy_ratio(avg, teeth),
        "n_revolutions": avg.n_revolutions,
    })
