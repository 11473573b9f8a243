"""V6 pieces and their negative controls: the healthy gearbox has no shaft-order sidebands
above the TSA noise floor while a small crack's rise above it; the Floquet prediction
matches time integration for the right description and fails for a wrong one (half the
crack depth)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from models import testbed
from validation.faults.indicators import fm4, order_amplitudes, tsa
from validation.faults.steady import diagnosis_gearbox, with_noise
from validation.suite.cases import get_case

v6 = get_case("V6")


def _sidebands(sig):
    A = order_amplitudes(tsa(sig.x, sig.fs, sig.shaft_hz, v6.SAMPLES))
    z = sig.teeth
    return np.concatenate([A[z - 6: z], A[z + 1: z + 7]])


def test_healthy_has_no_sidebands_above_noise_and_a_crack_has():
    gb = testbed()
    floor = 2 * v6.NOISE_RMS / math.sqrt(v6.REVOLUTIONS * v6.SAMPLES)
    healthy = with_noise(v6._signal(gb, 0.0, 1710.0, 0, max_frequency_hz=8000.0),
                         v6.NOISE_RMS, 11)
    cracked = with_noise(v6._signal(gb, 0.25e-3, 1710.0, 0, max_frequency_hz=8000.0),
                         v6.NOISE_RMS, 11)
    assert _sidebands(healthy).max() < 5 * floor  # the case's criterion passes
    assert _sidebands(cracked).max() > 5 * floor  # ... and fails with a crack
    # noise only in the healthy difference signal: FM4 within 4 standard errors of 3
    avg = tsa(healthy.x, healthy.fs, healthy.shaft_hz, v6.SAMPLES)
    assert abs(fm4(avg, healthy.teeth) - 3) < 4 * math.sqrt(24 / v6.SAMPLES)
    avg = tsa(cracked.x, cracked.fs, cracked.shaft_hz, v6.SAMPLES)
    assert fm4(avg, cracked.teeth) > 3 + 4 * math.sqrt(24 / v6.SAMPLES)


@pytest.mark.slow
def test_prediction_vs_simulation_and_its_negative_control():
    gb = testbed()
    depth = 1.0e-3
    ok = v6.prediction_vs_simulation(gb, depth, 1710.0, 1)
    assert ok["max_line_error"] <= ok["limit"], ok["max_line_error"]
    wrong = diagnosis_gearbox(gb, [dict(gear="gear1", type="crack", tooth=0, depth=depth / 2)])
    bad = v6.prediction_vs_simulation(gb, depth, 1710.0, 1, prediction_gearbox=wrong,
                                      simulation=ok["simulation"])
    assert bad["max_line_error"] > bad["limit"]
