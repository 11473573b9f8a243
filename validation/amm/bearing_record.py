"""Bearing-fault records of the AMM as an acquisition system takes them: anti-aliased.

:func:`validation.amm.rolling.simulate_bearing_fault` returns the integrator's dense output
at the record's sample rate ``fs``: the signal at those instants, with everything above
``fs / 2`` folded into the band below.  The Hertzian contact of the elements (the load
zone's edge, a spall's impacts) gives the housing force ball-pass harmonics far above
``fs / 2`` (on the testbed's SKF 6205 at 1797 rpm, ``k BPFO`` to ``k = 60`` and beyond, a
few 1e-6 N against the mesh lines' 1e-5 N near 6 kHz), and their aliases ``fs - k BPFO``
lie between the in-band harmonics: in the envelope of a band near ``fs / 2`` they beat
with them at ``fs - 112 BPFO = 24.9 Hz`` (and ``111 BPFO - fs`` = 82.5 Hz) and their
``BPFO`` multiples, sidebands no bearing line predicts.  A data-acquisition system filters
before it samples; :func:`bearing_fault_record` does the same: the simulation's output at
``oversample`` times ``fs``, a linear-phase Kaiser low-pass (flat to ``PASS_FRACTION fs``,
``ATTENUATION_DB`` down from ``fs / 2``), then every ``oversample``-th sample.  The
integration is the same (its steps are set by its tolerance, not by the output grid).
"""

from __future__ import annotations

import math

import numpy as np

from validation.amm.rolling import BearingFaultRecord, simulate_bearing_fault

__all__ = ["antialias_decimate", "bearing_fault_record", "OVERSAMPLE", "PASS_FRACTION",
           "ATTENUATION_DB"]

#: output samples of the simulation per record sample
OVERSAMPLE = 4
#: the record is flat (ripple 10^(-ATTENUATION_DB / 20)) up to this fraction of its rate
PASS_FRACTION = 0.45
#: attenuation (dB) from half the record's rate up
ATTENUATION_DB = 100.0


def _lowpass(fs_in: float, fs_out: float, attenuation_db: float, pass_fraction: float):
    from scipy import signal

    width = (0.5 - pass_fraction) * fs_out
    numtaps, beta = signal.kaiserord(attenuation_db, width / (0.5 * fs_in))
    return signal.firwin(numtaps | 1, (pass_fraction * fs_out + 0.5 * fs_out) / 2,
                         window=("kaiser", beta), fs=fs_in)


def antialias_decimate(x, fs_in: float, factor: int, *, attenuation_db: float = ATTENUATION_DB,
                       pass_fraction: float = PASS_FRACTION) -> tuple[np.ndarray, int]:
    """Low-pass and keep every ``factor``-th sample (module docstring).

    Parameters
    ----------
    x : (N,) array
        Signal sampled at ``fs_in`` (Hz).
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
    y : (M,) array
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
    from scipy.signal import fftconvolve

    h = _lowpass(float(fs_in), float(fs_in) / factor, attenuation_db, pass_fraction)
    half = h.size // 2
    if x.size <= 2 * half + factor:
        raise ValueError(f"x = array of {x.size} samples: expected more than the filter's "
                         f"{h.size} taps ({2 * half + factor} samples)")
    mean = float(np.mean(x))
    y = fftconvolve(x - mean, h, mode="valid") + mean   # y[j] centred on x[j + half]
    skip = half + (-half) % factor                       # keep the original sample grid
    return y[skip - half::factor], skip


def bearing_fault_record(gb=None, *, duration: float = 1.0, fs: float = 20000.0,
                         settle: float = 0.0, oversample: int = OVERSAMPLE,
                         noise: float = 0.0, seed: int = 0, **options) -> BearingFaultRecord:
    """:func:`validation.amm.rolling.simulate_bearing_fault` taken through an anti-alias
    filter (module docstring), optionally after a settling time.

    Parameters
    ----------
    gb : Gearbox, optional
        As :func:`simulate_bearing_fault`.
    duration : float
        Record length (s) after ``settle``.
    fs : float
        Record sample rate (Hz).
    settle : float
        Simulated time (s) dropped before the record (the start transient).
    oversample : int
        Simulation output samples per record sample (>= 1; 1: no filter, the plain record).
    noise : float
        Standard deviation (N) of white noise added to the *record* (after the filter).
    seed : int
        Seed of the slip (as :func:`simulate_bearing_fault`) and of the noise.
    **options
        Other keywords of :func:`simulate_bearing_fault` (``location``, ``depth``, ...).

    Returns
    -------
    BearingFaultRecord
        As :func:`simulate_bearing_fault` (``t`` from ``settle``), ``labels`` with
        ``antialias`` (the filter in words) and ``settle_s``.
    """
    if isinstance(oversample, bool) or not isinstance(oversample, int) or oversample < 1:
        raise ValueError(f"oversample = {oversample!r}: expected a whole number >= 1")
    for v, what in ((duration, "duration"), (fs, "fs")):
        if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
            raise ValueError(f"{what} = {v!r}: expected a number > 0")
    if not (isinstance(settle, int | float) and math.isfinite(settle) and settle >= 0):
        raise ValueError(f"settle = {settle!r}: expected a time >= 0 (s)")
    fs_sim = float(fs) * oversample
    margin = 0.0
    if oversample > 1:
        margin = (_lowpass(fs_sim, fs, ATTENUATION_DB, PASS_FRACTION).size // 2
                  + 2 * oversample) / fs_sim
    rec = simulate_bearing_fault(gb, duration=settle + duration + 2 * margin, fs=fs_sim,
                                 seed=seed, noise=0.0, **options)
    t0 = float(rec.t[0])
    y, skip = antialias_decimate(rec.signal, fs_sim, oversample)
    t = rec.t[skip::oversample][:y.size]
    keep = (t >= t0 + settle - 1e-12) & (t < t0 + settle + duration - 1e-12)
    t, y = t[keep], y[keep]
    if noise > 0:
        y = y + np.random.default_rng(seed + 1).normal(0.0, noise, y.size)
    how = ("none (the integrator's output at fs)" if oversample == 1 else
           f"Kaiser FIR low-pass at {oversample} x fs, flat to {PASS_FRACTION:g} fs, "
           f"{ATTENUATION_DB:g} dB from fs / 2")
    return BearingFaultRecord(
        t=t, signal=y, fs=float(fs), shaft_hz=rec.shaft_hz, frequencies=rec.frequencies,
        labels={**rec.labels, "antialias": how, "settle_s": float(settle)},
        simulation=rec.simulation)
