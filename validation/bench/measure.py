"""Benchmarks of compare and identify (called by :func:`validation.bench.run.run_bench`).

``identify.frequencies_s``
    Wall time of :func:`validation.measure.identify.identify` fitting five parameters
    (four bearing stiffnesses and a gear mass, each changed 15-30 % in the truth) to ten
    natural frequencies of the default testbed's AMM model (noise-free targets).
``compare.per_minute_of_signal_s``
    Wall time to read a 60 s, 20 kHz, 4-channel record (``.npz``) and compare it
    (:func:`validation.measure.compare.compare_record`: Welch PSD, peaks, line matching,
    missed lines) with precomputed lines; the prediction, which does not scale with the
    record, is timed apart (``prediction_s``, the fallback line set).  ``quick``: a 15 s
    record, the time scaled to 60 s (the work is linear in the record length).
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from models import testbed
from validation.measure import load_measurement, read_measurement
from validation.measure.compare import compare_record, fallback_lines
from validation.measure.identify import Targets, apply, identify, make_parameters, model_frequencies

__all__ = ["bench_measure"]


def bench_measure(quick: bool = False) -> dict:

    gb = testbed()
    specs = [("bearings.input-far.stiffness_y", 5e7, 2e8),
             ("bearings.intermediate-a.stiffness_z", 5e7, 2e8),
             ("bearings.output-a.stiffness_y", 5e7, 2e8),
             ("bearings.intermediate-b.stiffness_z", 5e7, 2e8),
             ("gears.gear2.mass", 2.0, 4.5)]
    ps = make_parameters(gb, specs)
    fac = np.array([0.8, 1.25, 1.3, 0.85, 1.15])
    truth = apply(gb, ps, [p.start * f for p, f in zip(ps, fac, strict=True)])
    fm = model_frequencies(truth)[2:12]
    t0 = time.perf_counter()
    res = identify(gb, ps, Targets(fm, tuple(f"m{k}" for k in range(fm.size))))
    t_id = time.perf_counter() - t0
    err = float(np.max(np.abs(res.identified / (np.array([p.start for p in ps]) * fac) - 1)))

    fs, seconds = 20000.0, (15.0 if quick else 60.0)  # quick: a quarter, scaled to 60 s
    sensors = ["input-far.force_y", "intermediate-a.force_z",
               "output-a.housing_acceleration_y", "gear1.angular_velocity"]
    rng = np.random.default_rng(0)
    n = int(fs * seconds)
    t = np.arange(n) / fs
    with tempfile.TemporaryDirectory() as tmp:
        data = {f"c{i}": (np.sin(2 * np.pi * 547.2 * t) + 0.3 * np.sin(2 * np.pi * 912.0 * t)
                          + 0.05 * rng.standard_normal(n)) for i in range(4)}
        np.savez(Path(tmp) / "m.npz", **data)
        toml = "[measurement]\nspeed_rpm = 1710.0\nresolution_hz = 1.0\n"
        units = {"input-far.force_y": "N", "intermediate-a.force_z": "N",
                 "output-a.housing_acceleration_y": "m/s^2",
                 "gear1.angular_velocity": "rad/s"}
        for i, s in enumerate(sensors):
            toml += (f'[[channels]]\nfile = "m.npz"\ncolumn = "c{i}"\nsensor = "{s}"\n'
                     f'unit = "{units[s]}"\nsample_rate = {fs}\n')
        (Path(tmp) / "m.toml").write_text(toml)
        t0 = time.perf_counter()
        lines = fallback_lines(gb, sensors, 5000.0, 1710.0)
        t_pred = time.perf_counter() - t0
        t0 = time.perf_counter()
        rec = read_measurement(load_measurement(Path(tmp) / "m.toml"), 1.0)
        cmp = compare_record(rec, lines, fmax=5000.0)
        t_cmp = time.perf_counter() - t0
    return {"identify_s": t_id, "identify_max_relative_error": err,
            "identify_nfev": res.nfev, "compare_s": t_cmp * 60.0 / seconds,
            "prediction_s": t_pred, "compare_peaks": sum(len(c.peaks)
                                                         for c in cmp.channels.values())}
