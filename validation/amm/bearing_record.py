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
``ATTENUATION_DB`` down from ``fs / 2``), then every ``oversample``-th sample
(:mod:`validation.amm.antialias`).  The integration is the same (its steps are set by its
tolerance, not by the output grid).
"""

from __future__ import annotations

import math

import numpy as np

from validation.amm.antialias import (
    ATTENUATION_DB,
    OVERSAMPLE,
    PASS_FRACTION,
    antialias_decimate,
    antialias_note,
    filter_margin,
)
from validation.amm.rolling import BearingFaultRecord, simulate_bearing_fault

__all__ = ["antialias_decimate", "bearing_fault_record", "OVERSAMPLE", "PASS_FRACTION",
           "ATTENUATION_DB"]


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
        As :func:`simulate_bearing_fault` (``t`` from ``settle`` plus the filter's margin
        :func:`validation.amm.antialias.filter_margin`, ``duration fs + 1`` samples as the
        plain record's grid), ``labels`` with
        ``antialias`` (the filter in words), ``oversample``, ``passband_hz`` (the flat band's
        edge, Hz; NaN without a filter), ``stopband_db`` (attenuation from ``fs / 2``, dB;
        NaN without a filter) and ``settle_s``.
    """
    if isinstance(oversample, bool) or not isinstance(oversample, int) or oversample < 1:
        raise ValueError(f"oversample = {oversample!r}: expected a whole number >= 1")
    for v, what in ((duration, "duration"), (fs, "fs")):
        if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
            raise ValueError(f"{what} = {v!r}: expected a number > 0")
    if not (isinstance(settle, int | float) and math.isfinite(settle) and settle >= 0):
        raise ValueError(f"settle = {settle!r}: expected a time >= 0 (s)")
    fs_sim = float(fs) * oversample
    margin = filter_margin(fs, oversample)
    rec = simulate_bearing_fault(gb, duration=settle + duration + 2 * margin, fs=fs_sim,
                                 seed=seed, noise=0.0, **options)
    t0 = float(rec.t[0])
    y, skip = antialias_decimate(rec.signal, fs_sim, oversample)
    t = rec.t[skip::oversample][:y.size]
    first = int(np.searchsorted(t, t0 + settle + margin - 0.5 / fs_sim))  # after the margin
    keep = slice(first, first + int(math.floor(duration * fs + 1e-9)) + 1)  # as the plain grid
    t, y = t[keep], y[keep]
    if noise > 0:
        y = y + np.random.default_rng(seed + 1).normal(0.0, noise, y.size)
    how = antialias_note(oversample)
    return BearingFaultRecord(
        t=t, signal=y, fs=float(fs), shaft_hz=rec.shaft_hz, frequencies=rec.frequencies,
        labels={**rec.labels, "antialias": how, "oversample": oversample,
                "passband_hz": PASS_FRACTION * fs if oversample > 1 else math.nan,
                "stopband_db": ATTENUATION_DB if oversample > 1 else math.nan,
                "settle_s": float(settle)},
        simulation=rec.simulation)
