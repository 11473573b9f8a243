"""Amplitude spectra and peak lists of sampled responses (for V3/V4 and ``simulate``)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from floquet.resultstyle import ResultFields

__all__ = ["Spectrum", "amplitude_spectrum", "find_peaks", "spectrogram"]


@dataclass(frozen=True, repr=False)
class Spectrum(ResultFields):
    """One-sided amplitude spectrum.

    Attributes
    ----------
    f : (m,) array
        Frequencies (Hz), spacing ``resolution_hz``.
    amplitude : (m,) array
        Amplitude of a sinusoid at each bin (signal units), Hann window, coherent gain
        corrected.
    resolution_hz : float
        Bin spacing 1 / (record length) (Hz).
    """

    UNITS = {"f": "Hz", "resolution_hz": "Hz"}
    DESCRIPTIONS = {"f": "bin frequencies", "amplitude": "sinusoid amplitude per bin (Hann)"}
    INDEX = "f"

    f: np.ndarray
    amplitude: np.ndarray
    resolution_hz: float


def amplitude_spectrum(x, fs: float, detrend: bool = True, pad: int = 1) -> Spectrum:
    """Hann-windowed amplitude spectrum of ``x`` (n,) sampled at ``fs`` (Hz).

    ``pad`` > 1 zero-pads the record by that factor (interpolated bins; the resolution of
    the record stays ``fs / n``).
    """
    x = np.asarray(x, float)
    if x.ndim != 1 or x.size < 8:
        raise ValueError(f"x: expected a 1-D record of >= 8 samples, got shape {x.shape}")
    if detrend:
        x = x - x.mean()
    n = x.size
    w = np.hanning(n)
    X = np.fft.rfft(x * w, n * pad)
    amp = 2 * np.abs(X) / w.sum()
    f = np.fft.rfftfreq(n * pad, 1 / fs)
    return Spectrum(f, amp, fs / n)


def find_peaks(spec: Spectrum, rel_height: float = 1e-3, prominence_db: float = 10.0,
               fmin: float = 0.0, fmax: float | None = None, max_peaks: int = 200):
    """Significant peaks of a spectrum: above ``rel_height`` times the largest amplitude
    and ``prominence_db`` above their surroundings.  Returns (frequencies, amplitudes),
    ascending in frequency."""
    import scipy.signal  # heavy (about 1 s): imported when used, not with the module

    a = spec.amplitude
    sel = (spec.f >= fmin) & (spec.f <= (fmax if fmax is not None else spec.f[-1]))
    db = 20 * np.log10(np.maximum(a, 1e-300))
    idx, props = scipy.signal.find_peaks(db, prominence=prominence_db,
                                         height=20 * np.log10(rel_height * a[sel].max()))
    idx = idx[sel[idx]]
    if idx.size > max_peaks:
        idx = np.sort(idx[np.argsort(a[idx])[::-1][:max_peaks]])
    # parabolic interpolation of the log amplitude for a sub-bin frequency
    df = spec.f[1] - spec.f[0]
    fpk = []
    for i in idx:
        if 0 < i < len(a) - 1:
            y0, y1, y2 = db[i - 1], db[i], db[i + 1]
            den = y0 - 2 * y1 + y2
            off = 0.5 * (y0 - y2) / den if den != 0 else 0.0
            fpk.append(spec.f[i] + off * df)
        else:
            fpk.append(spec.f[i])
    return np.array(fpk), a[idx]


def spectrogram(x, fs: float, window_s: float, overlap: float = 0.75):
    """Short-time amplitude spectra: returns (t (k,), f (m,), amplitude (m, k))."""
    import scipy.signal  # heavy (about 1 s): imported when used, not with the module

    nper = max(16, int(round(window_s * fs)))
    f, t, Z = scipy.signal.stft(np.asarray(x, float), fs=fs, window="hann", nperseg=nper,
                                noverlap=int(overlap * nper), detrend="constant",
                                boundary=None, padded=False)
    return t, f, 2 * np.abs(Z)
