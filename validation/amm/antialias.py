"""Anti-aliased sampling of a time integration's output: a linear-phase Kaiser FIR low-pass
at ``oversample`` times the record's rate, then every ``oversample``-th sample.

A time integration's dense output at the record's rate ``fs`` is the signal at those
instants, with everything above ``fs / 2`` folded into the band below.  An acquisition
system filters before it samples; :func:`antialias_decimate` does the same: flat (ripple
``10^(-ATTENUATION_DB / 20)``) up to ``PASS_FRACTION fs``, ``ATTENUATION_DB`` down from
``fs / 2`` up.  :func:`filter_margin` is the time the filter needs on each side of the kept
record (its half length), so a simulation of ``duration + 2 filter_margin(...)`` gives a
record of ``duration``.  Used by :mod:`validation.amm.bearing_record` (the bearing-fault
records of the dataset) and :func:`validation.amm.rolling.rolling_simulate_data` (the
``simulate`` command with rolling bearings).
"""

from __future__ import annotations

import functools
import math

import numpy as np

__all__ = ["antialias_decimate", "antialias_note", "filter_margin", "lowpass_taps",
           "OVERSAMPLE", "PASS_FRACTION", "ATTENUATION_DB"]

#: output samples of the simulation per record sample
OVERSAMPLE = 4
#: the record is flat (ripple 10^(-ATTENUATION_DB / 20)) up to this fraction of its rate
PASS_FRACTION = 0.45
#: attenuation (dB) from half the record's rate up
ATTENUATION_DB = 100.0


@functools.lru_cache(maxsize=16)
def lowpass_taps(fs_in: float, fs_out: float, attenuation_db: float = ATTENUATION_DB,
                 pass_fraction: float = PASS_FRACTION) -> np.ndarray:
    """The Kaiser-window FIR (odd length, linear phase) at input rate ``fs_in`` (Hz): flat to
    ``pass_fraction fs_out``, ``attenuation_db`` down from ``fs_out / 2``.

    Kaiser's design formulas (those of ``scipy.signal.kaiserord`` and ``firwin``, in numpy:
    importing ``scipy.signal`` costs a sweep worker 0.6 s of CPU).

    Returns
    -------
    (n_taps,) array
        The taps (unit gain at 0 Hz; read-only, shared between calls).
    """
    a = float(attenuation_db)
    width = (0.5 - pass_fraction) * fs_out / (0.5 * fs_in)  # transition, of the Nyquist
    if a > 50:
        beta = 0.1102 * (a - 8.7)
    elif a > 21:
        beta = 0.5842 * (a - 21) ** 0.4 + 0.07886 * (a - 21)
    else:
        beta = 0.0
    numtaps = int(math.ceil((a - 7.95) / 2.285 / (math.pi * width) + 1)) | 1
    cut = (pass_fraction * fs_out + 0.5 * fs_out) / 2 / (0.5 * fs_in)  # of the Nyquist
    m = np.arange(numtaps) - (numtaps - 1) / 2
    h = cut * np.sinc(cut * m) * np.kaiser(numtaps, beta)
    h /= h.sum()
    h.flags.writeable = False
    return h


def filter_margin(fs: float, oversample: int = OVERSAMPLE) -> float:
    """Time (s) the filter needs on each side of a record at ``fs`` (Hz) taken from a
    simulation output at ``oversample fs``: its half length plus two output steps
    (0 when ``oversample == 1``: no filter)."""
    if oversample == 1:
        return 0.0
    fs_sim = float(fs) * oversample
    return (lowpass_taps(fs_sim, float(fs)).size // 2 + 2 * oversample) / fs_sim


def antialias_note(oversample: int = OVERSAMPLE) -> str:
    """The filter in words (a record's ``antialias`` label)."""
    if oversample == 1:
        return "none (the integrator's output at fs)"
    return (f"Kaiser FIR low-pass at {oversample} x fs, flat to {PASS_FRACTION:g} fs, "
            f"{ATTENUATION_DB:g} dB from fs / 2, decimated by {oversample}")


def antialias_decimate(x, fs_in: float, factor: int, *, attenuation_db: float = ATTENUATION_DB,
                       pass_fraction: float = PASS_FRACTION) -> tuple[np.ndarray, int]:
    """Low-pass and keep every ``factor``-th sample (module docstring).

    Parameters
    ----------
    x : (N,) or (N, m) array
        Signal(s) sampled at ``fs_in`` (Hz), time along the first axis.
    fs_in : float
        Its sample rate (Hz).
    factor : int
        Decimation factor (>= 1); the output rate is ``fs_in / factor``.
    attenuation_db : float
        Stop-band attenuation (dB) from half the output rate up, and the pass-band ripple
        ``10^(-attenuation_db / 20)``.
    pass_fraction : float
        Pass-band edge as a fraction of the output rate (< 0.5).

    Returns
    -------
    y : (M,) or (M, m) array
        The decimated signal, ``y[i]`` at input sample ``skip + factor i`` (zero phase).
    skip : int
        Input samples dropped at the start: the filter's half length on each side is left
        out (there the filter would see the record's edge).
    """
    if isinstance(factor, bool) or not isinstance(factor, int) or factor < 1:
        raise ValueError(f"factor = {factor!r}: expected a whole number >= 1")
    if not 0 < pass_fraction < 0.5:
        raise ValueError(f"pass_fraction = {pass_fraction!r}: expected 0 < x < 0.5")
    x = np.asarray(x, float)
    if factor == 1:
        return x.copy(), 0
    h = lowpass_taps(float(fs_in), float(fs_in) / factor, attenuation_db, pass_fraction)
    half = h.size // 2
    if x.shape[0] <= 2 * half + factor:
        raise ValueError(f"x = array of {x.shape[0]} samples: expected more than the filter's "
                         f"{h.size} taps ({2 * half + factor} samples)")
    mean = np.mean(x, axis=0)
    y = _convolve_valid(x - mean, h) + mean  # y[j] centred on x[j + half]
    skip = half + (-half) % factor                               # keep the original grid
    return y[skip - half::factor], skip


def _convolve_valid(x: np.ndarray, h: np.ndarray) -> np.ndarray:
    """``x`` (time along axis 0) convolved with ``h``, the fully overlapped part only
    (``scipy.signal.fftconvolve(..., mode="valid")`` along axis 0), by FFT."""
    from scipy import fft

    n = x.shape[0] + h.size - 1
    nfft = fft.next_fast_len(n, real=True)
    hf = fft.rfft(h, nfft)
    hf = hf if x.ndim == 1 else hf.reshape((-1,) + (1,) * (x.ndim - 1))
    y = fft.irfft(fft.rfft(x, nfft, axis=0) * hf, nfft, axis=0)
    return y[h.size - 1:x.shape[0]]
