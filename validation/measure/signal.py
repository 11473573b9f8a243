"""Signal processing of measured channels (``scipy.signal``): Welch PSD with its confidence
interval, line amplitudes and interpolated peaks, tachometer pulses, computed order tracking
and time-synchronous averaging.

Welch PSD
    Segments of ``nperseg = round(fs / resolution_hz)`` samples, a periodic Hann window by
    default, 50 % overlap, mean of the segments' periodograms (``scipy.signal.welch``).  The
    resolution is the bin spacing ``fs / nperseg``; the equivalent noise bandwidth of the
    window is stated too (1.5 bins for Hann).  Confidence interval: the estimate is
    chi-square with ``nu`` degrees of freedom, ``nu = 2 K / (1 + 2 sum_j (1 - j/K) rho_j)``
    for K segments overlapping with window correlations ``rho_j`` (Welch 1967; Percival &
    Walden 1993, Eq. 292b), so ``[nu P / chi2_{nu, 1-a/2}, nu P / chi2_{nu, a/2}]``.
Peaks
    The amplitude spectrum (amplitude of a sinusoid, ``sqrt(2 S)`` with S the averaged power
    spectrum, window coherent gain removed) is searched for local maxima standing
    ``min_snr_db`` above the noise floor (running median of the PSD over ~``floor_bins``
    bins).  Each peak is interpolated with the exact two-bin Hann estimator (Grandke 1983):
    with ``a = |X_{k+1}| / |X_k|`` (the larger neighbour) the offset is
    ``d = (2a - 1) / (a + 1)`` bins and the amplitude ``|X_k| pi d (1 - d^2) / sin(pi d)``.
    It is exact for one sinusoid in the periodic Hann window; its errors come from the
    leakage of other lines and the negative-frequency image (of order the window's sidelobe
    level at their distance, ``~ (Delta f / df)^-3``) and from noise.  Measured by
    :func:`peak_estimator_error` on sinusoids at random frequencies more than 10 bins from
    others: frequency errors < 1e-3 bins, amplitude errors < 1e-3 relative (test).
Order tracking
    Tachometer pulses: rising crossings of the mid level, interpolated linearly between
    samples.  The shaft angle is a monotone cubic (PCHIP) through ``2 pi k / ppr`` at the
    pulse times, scaled to the wanted shaft by its speed ratio; the signal is resampled
    (cubic interpolation) at uniform angle, ``samples_per_rev`` per revolution, and its
    spectrum is in orders (multiples of the shaft's speed).  Time-synchronous averaging is
    the mean of the angle-resampled record over whole revolutions: components not
    synchronous with the shaft fall by ``1/sqrt(revolutions)`` (noise) or faster.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from floquet.resultstyle import ResultFields

# scipy.signal, .stats, .ndimage and .interpolate (about 0.5 s together) are imported in the
# functions that use them: the command line imports this module at start-up.

__all__ = [
    "PSD",
    "Peaks",
    "OrderSpectrum",
    "TSA",
    "welch_psd",
    "find_lines",
    "find_resonances",
    "interpolate_peak",
    "tach_pulses",
    "shaft_angle",
    "order_track",
    "time_synchronous_average",
    "peak_estimator_error",
]


@dataclass(frozen=True, repr=False)
class PSD(ResultFields):
    """Welch power spectral density and the averaged line amplitudes.

    Attributes
    ----------
    f : (m,) array
        Frequencies (Hz).
    psd : (m,) array
        One-sided PSD (unit^2 / Hz).
    lower, upper : (m,) arrays
        Confidence interval of the PSD at ``confidence``.
    amplitude : (m,) array
        Amplitude of a sinusoid centred on each bin (unit), ``sqrt(2 S)``.
    resolution_hz : float
        Bin spacing fs / nperseg (Hz).
    enbw_hz : float
        Equivalent noise bandwidth of the window (Hz).
    n_averages : int
        Segments averaged.
    dof : float
        Equivalent chi-square degrees of freedom of each bin.
    window : str
    overlap : float
    confidence : float
    """

    UNITS = {"f": "Hz", "resolution_hz": "Hz", "enbw_hz": "Hz", "overlap": "-",
             "confidence": "-", "fs": "Hz"}
    DESCRIPTIONS = {"psd": "one-sided PSD (unit^2 / Hz)", "lower": "confidence interval, low",
                    "upper": "confidence interval, high",
                    "amplitude": "sinusoid amplitude per bin, sqrt(2 S) (unit)"}
    INDEX = "f"

    f: np.ndarray
    psd: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    amplitude: np.ndarray
    resolution_hz: float
    enbw_hz: float
    n_averages: int
    dof: float
    window: str
    overlap: float
    confidence: float
    fs: float

    def describe(self) -> str:
        return (f"Welch PSD: {self.window} window, {self.resolution_hz:.4g} Hz resolution "
                f"(ENBW {self.enbw_hz:.4g} Hz), {self.n_averages} averages at "
                f"{100 * self.overlap:.0f} % overlap, {100 * self.confidence:.0f} % interval "
                f"from chi-square with {self.dof:.1f} dof")


def _dof(window: np.ndarray, step: int, k: int) -> float:
    """Equivalent degrees of freedom of K overlapped, windowed periodograms."""
    n = window.size
    w2 = np.sum(window**2) ** 2
    s = 0.0
    for j in range(1, k):
        shift = j * step
        if shift >= n:
            break
        rho = np.sum(window[: n - shift] * window[shift:]) ** 2 / w2
        s += (1 - j / k) * rho
    return 2.0 * k / (1.0 + 2.0 * s)


def welch_psd(x, fs: float, resolution_hz: float | None = None, *, window: str = "hann",
              overlap: float = 0.5, confidence: float = 0.95, detrend: str = "constant",
              ) -> PSD:
    """Welch PSD of ``x`` (n,) sampled at ``fs`` (Hz) with its confidence interval.

    ``resolution_hz`` sets the segment length ``round(fs / resolution_hz)`` (default: 8
    segments in the record).  Raises ValueError when the record is shorter than one segment.
    """
    import scipy.signal
    import scipy.stats
    x = np.asarray(x, float)
    n = x.size
    if resolution_hz is None:
        nper = max(16, n // 8)
    else:
        if not resolution_hz > 0:
            raise ValueError(f"resolution_hz = {resolution_hz!r}: expected a number > 0 (Hz)")
        nper = int(round(fs / resolution_hz))
    if nper > n:
        raise ValueError(f"resolution_hz = {resolution_hz!r}: expected >= {fs / n:.4g} Hz "
                         f"(the record is {n / fs:.4g} s long)")
    if not 0 <= overlap < 1:
        raise ValueError(f"overlap = {overlap!r}: expected 0 <= overlap < 1")
    nover = int(round(overlap * nper))
    step = nper - nover
    k = 1 + (n - nper) // step
    win = scipy.signal.get_window(window, nper)
    f, p = scipy.signal.welch(x, fs, window=win, nperseg=nper, noverlap=nover,
                              detrend=detrend, scaling="density", average="mean")
    _, s = scipy.signal.welch(x, fs, window=win, nperseg=nper, noverlap=nover,
                              detrend=detrend, scaling="spectrum", average="mean")
    nu = _dof(win, step, k)
    a = 1 - confidence
    lower = nu * p / scipy.stats.chi2.ppf(1 - a / 2, nu)
    upper = nu * p / scipy.stats.chi2.ppf(a / 2, nu)
    amp = np.sqrt(2 * s)
    amp[0] = np.sqrt(s[0])
    enbw = fs * np.sum(win**2) / np.sum(win) ** 2
    return PSD(f, p, lower, upper, amp, fs / nper, float(enbw), int(k), float(nu), window,
               nover / nper, confidence, float(fs))


@dataclass(frozen=True, repr=False)
class Peaks(ResultFields):
    """Peaks of an amplitude spectrum, ascending in frequency.

    ``frequency_hz`` and ``amplitude`` are interpolated (two-bin Hann estimator), ``snr_db``
    is the peak's PSD over the local noise floor.
    """

    UNITS = {"frequency_hz": "Hz", "snr_db": "dB", "resolution_hz": "Hz", "width_hz": "Hz"}
    INDEX = "frequency_hz"

    frequency_hz: np.ndarray
    amplitude: np.ndarray
    snr_db: np.ndarray
    resolution_hz: float
    estimator: str = "two-bin Hann interpolation (Grandke 1983)"
    width_hz: np.ndarray | None = None  # half-power bandwidth (resonances)

    def __len__(self) -> int:
        return self.frequency_hz.size


def interpolate_peak(mag: np.ndarray, k: int, df: float) -> tuple[float, float]:
    """Frequency (Hz, from bin 0) and amplitude of the line at local maximum ``k`` of the
    Hann-windowed magnitude spectrum ``mag`` (bin spacing ``df``)."""
    if k <= 0 or k >= mag.size - 1:
        return k * df, float(mag[k])
    side = 1 if mag[k + 1] >= mag[k - 1] else -1
    a = mag[k + side] / mag[k] if mag[k] > 0 else 0.0
    d = (2 * a - 1) / (a + 1)
    d = float(np.clip(d, 0.0, 1.0))
    gain = 1.0 if d < 1e-12 else np.pi * d * (1 - d**2) / np.sin(np.pi * d)
    if d > 1 - 1e-9:
        gain = 1.0
    return (k + side * d) * df, float(mag[k] * gain)


def find_lines(psd: PSD, *, min_snr_db: float = 10.0, fmin: float = 0.0,
               fmax: float | None = None, floor_bins: int = 51, max_peaks: int = 100,
               ) -> Peaks:
    """Spectral lines of a PSD: peaks standing ``min_snr_db`` above its running-median noise
    floor (broadband resonances: :func:`find_resonances`; the peaks of a model's amplitude
    spectrum: :func:`validation.spectrum.sampled.find_peaks`)."""
    import scipy.ndimage
    import scipy.signal
    fmax = psd.f[-1] if fmax is None else fmax
    floor = scipy.ndimage.median_filter(psd.psd, size=floor_bins, mode="nearest")
    floor = np.maximum(floor, np.finfo(float).tiny)
    snr = 10 * np.log10(np.maximum(psd.psd, np.finfo(float).tiny) / floor)
    idx, _ = scipy.signal.find_peaks(psd.psd)
    sel = (snr[idx] >= min_snr_db) & (psd.f[idx] >= fmin) & (psd.f[idx] <= fmax)
    idx = idx[sel]
    if idx.size > max_peaks:
        idx = np.sort(idx[np.argsort(psd.amplitude[idx])[::-1][:max_peaks]])
    df = psd.resolution_hz
    fa = [interpolate_peak(psd.amplitude, int(i), df) for i in idx]
    f = np.array([v[0] for v in fa]) + psd.f[0]
    a = np.array([v[1] for v in fa])
    return Peaks(f, a, snr[idx], df)


def find_resonances(psd: PSD, *, min_prominence_db: float = 6.0, min_width_bins: float = 3.0,
                    fmin: float = 0.0, fmax: float | None = None, smooth_bins: int = 3,
                    min_snr_db: float = 10.0, floor_bins: int = 201) -> Peaks:
    """Resonance peaks of a broadband response: local maxima of the (``smooth_bins``-median
    smoothed) log PSD with ``min_prominence_db`` prominence, ``min_snr_db`` above the
    running median over ``floor_bins`` bins (averaged noise alone scatters a few dB about
    its median: chi-square with the PSD's dof; a 3-bin median of it does not reach
    10 dB), that are wider than
    ``min_width_bins`` at half prominence (narrower ones are lines: a sinusoid occupies
    the window's main lobe, 2 bins of a Hann window at -6 dB).

    Frequency: the vertex of the parabola ``1 / PSD = a (f - f0)^2 + c`` fitted by least
    squares to the bins above half the peak's power (the half-power band; a single mode's
    |H|^2 is such a Lorentzian near its peak, vertex at the damped frequency to O(zeta^2));
    a peak whose half-power band spans at most 3 bins is shaped by the window, not by the
    damping, and is interpolated as a line (:func:`interpolate_peak`).
    ``amplitude`` holds the peak PSD (unit^2/Hz), ``snr_db`` the prominence, ``width_hz``
    the half-power bandwidth (~ 2 zeta f for a single mode, at least one bin).
    """
    import scipy.ndimage
    import scipy.signal
    fmax = psd.f[-1] if fmax is None else fmax
    p = scipy.ndimage.median_filter(psd.psd, size=smooth_bins, mode="nearest")
    db = 10 * np.log10(np.maximum(p, np.finfo(float).tiny))
    idx, props = scipy.signal.find_peaks(db, prominence=min_prominence_db,
                                         width=min_width_bins, rel_height=0.5)
    floor = scipy.ndimage.median_filter(psd.psd, size=floor_bins, mode="nearest")
    snr = 10 * np.log10(np.maximum(p[idx], np.finfo(float).tiny)
                        / np.maximum(floor[idx], np.finfo(float).tiny))
    sel = (psd.f[idx] >= fmin) & (psd.f[idx] <= fmax) & (snr >= min_snr_db)
    out_f, out_a, out_s, out_w = [], [], [], []
    for i, prom in zip(idx[sel], props["prominences"][sel], strict=True):
        lo = i
        while lo > 0 and p[lo - 1] >= 0.5 * p[i] and i - lo < 50:
            lo -= 1
        hi = i
        while hi < p.size - 1 and p[hi + 1] >= 0.5 * p[i] and hi - i < 50:
            hi += 1
        f0 = psd.f[i]
        if hi - lo <= 2:  # narrower than the window's main lobe: a line-like peak
            f0 = psd.f[0] + interpolate_peak(psd.amplitude, int(i), psd.resolution_hz)[0]
        else:
            ff = psd.f[lo:hi + 1] - psd.f[i]
            y = 1.0 / psd.psd[lo:hi + 1]
            a2, a1, _ = np.linalg.lstsq(np.column_stack([ff**2, ff, np.ones_like(ff)]), y,
                                        rcond=None)[0]
            if a2 > 0:
                f0 = psd.f[i] + float(np.clip(-a1 / (2 * a2), ff[0], ff[-1]))
        out_f.append(f0)
        out_a.append(p[i])
        out_s.append(prom)
        out_w.append((hi - lo + 1) * psd.resolution_hz)
    return Peaks(np.array(out_f), np.array(out_a), np.array(out_s), psd.resolution_hz,
                 estimator="Lorentzian (1/PSD parabola) over the half-power band",
                 width_hz=np.array(out_w))


def peak_estimator_error(n_lines: int = 20, fs: float = 20000.0, seconds: float = 2.0,
                         resolution_hz: float = 5.0, seed: int = 0):
    """Largest frequency error (bins) and relative amplitude error of :func:`find_lines` on
    a sum of sinusoids at random off-bin frequencies and amplitudes, no noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(fs * seconds)) / fs
    fr = np.sort(rng.uniform(200, 0.4 * fs, n_lines))
    while np.min(np.diff(fr)) < 10 * resolution_hz:
        fr = np.sort(rng.uniform(200, 0.4 * fs, n_lines))
    amp = rng.uniform(0.1, 2.0, n_lines)
    ph = rng.uniform(0, 2 * np.pi, n_lines)
    x = (amp[:, None] * np.sin(2 * np.pi * fr[:, None] * t + ph[:, None])).sum(0)
    pk = find_lines(welch_psd(x, fs, resolution_hz), min_snr_db=20.0)
    j = np.array([np.argmin(np.abs(pk.frequency_hz - f)) for f in fr])
    ferr = np.max(np.abs(pk.frequency_hz[j] - fr)) / resolution_hz
    aerr = np.max(np.abs(pk.amplitude[j] / amp - 1))
    return float(ferr), float(aerr)


# --------------------------------------------------------------------------- angle domain
def tach_pulses(x, fs: float, level: float | None = None) -> np.ndarray:
    """Times (s) of the rising crossings of ``level`` (default: mid-range) of a pulse train,
    linearly interpolated between samples."""
    x = np.asarray(x, float)
    level = 0.5 * (x.max() + x.min()) if level is None else level
    i = np.flatnonzero((x[:-1] < level) & (x[1:] >= level))
    frac = (level - x[i]) / (x[i + 1] - x[i])
    return (i + frac) / fs


def shaft_angle(pulse_times, pulses_per_rev: int = 1, ratio: float = 1.0):
    """Monotone interpolant angle(t) (rad) of a shaft turning ``ratio`` times as fast as the
    tachometer's shaft, from the pulse times; returns (angle function, t_first, t_last)."""
    import scipy.interpolate
    tp = np.asarray(pulse_times, float)
    if tp.size < 4:
        raise ValueError(f"tachometer: {tp.size} pulses found: expected >= 4")
    ang = 2 * np.pi * np.arange(tp.size) / pulses_per_rev * ratio
    fn = scipy.interpolate.PchipInterpolator(tp, ang, extrapolate=False)
    return fn, float(tp[0]), float(tp[-1])


@dataclass(frozen=True, repr=False)
class OrderSpectrum(ResultFields):
    """Amplitude spectrum over orders of a shaft (multiples of its rotation frequency)."""

    UNITS = {"orders": "-", "order_resolution": "-", "revolutions": "rev"}
    INDEX = "orders"

    orders: np.ndarray
    amplitude: np.ndarray
    order_resolution: float
    samples_per_rev: int
    revolutions: float


def _resample_to_angle(x, fs, angle_fn, t0, t1, samples_per_rev):
    import scipy.interpolate
    t = np.arange(x.size) / fs
    inside = (t >= t0) & (t <= t1)
    th = angle_fn(t[inside])
    n_rev = int(np.floor((th[-1] - th[0]) / (2 * np.pi)))
    grid = th[0] + 2 * np.pi * np.arange(n_rev * samples_per_rev) / samples_per_rev
    t_of_th = scipy.interpolate.PchipInterpolator(th, t[inside])
    xs = scipy.interpolate.CubicSpline(t, x)(t_of_th(grid))
    return xs, n_rev


def order_track(x, fs: float, angle_fn, t0: float, t1: float, samples_per_rev: int = 256,
                revs_per_segment: int | None = None) -> OrderSpectrum:
    """Computed order tracking: ``x`` resampled at uniform shaft angle, Welch-averaged
    amplitude spectrum in orders (Hann window, ``revs_per_segment`` revolutions per segment,
    default the whole record)."""
    xs, n_rev = _resample_to_angle(np.asarray(x, float), fs, angle_fn, t0, t1,
                                   samples_per_rev)
    if n_rev < 1:
        raise ValueError("order_track: the record covers less than one revolution")
    rps = n_rev if revs_per_segment is None else min(revs_per_segment, n_rev)
    p = welch_psd(xs, float(samples_per_rev), resolution_hz=1.0 / rps)
    return OrderSpectrum(p.f, p.amplitude, 1.0 / rps, samples_per_rev, float(n_rev))


@dataclass(frozen=True, repr=False)
class TSA(ResultFields):
    """Time-synchronous average over whole revolutions of a shaft.

    ``angle`` (samples_per_rev,) in rad, ``average`` (samples_per_rev,) in the signal's unit,
    ``revolutions`` averaged, ``residual_rms`` the RMS of what is not synchronous.
    """

    UNITS = {"angle": "rad"}
    INDEX = "angle"

    angle: np.ndarray
    average: np.ndarray
    revolutions: int
    residual_rms: float


def time_synchronous_average(x, fs: float, angle_fn, t0: float, t1: float,
                             samples_per_rev: int = 256) -> TSA:
    """Average of the angle-resampled record over its whole revolutions."""
    xs, n_rev = _resample_to_angle(np.asarray(x, float), fs, angle_fn, t0, t1,
                                   samples_per_rev)
    if n_rev < 2:
        raise ValueError(f"time_synchronous_average: {n_rev} revolution(s): expected >= 2")
    blocks = xs.reshape(n_rev, samples_per_rev)
    avg = blocks.mean(0)
    return TSA(2 * np.pi * np.arange(samples_per_rev) / samples_per_rev, avg, int(n_rev),
               float(np.sqrt(np.mean((blocks - avg) ** 2))))


def constant_speed_angle(speed_hz: float, duration: float):
    """Angle function of a shaft at constant speed (for TSA without a tachometer)."""
    return (lambda t: 2 * np.pi * speed_hz * np.asarray(t, float)), 0.0, float(duration)
