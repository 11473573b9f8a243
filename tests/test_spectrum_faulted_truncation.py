"""The faulted spectrum's truncation criterion on the potential-energy stiffness.

V6's description (:func:`validation.faults.steady.diagnosis_gearbox`: the PEM stiffness, its steps
where pairs enter and leave contact, on every mesh), a 1.5 mm crack on gear 3 (f0 = 11.4 Hz
at 1710 rpm: half the harmonics of V6's gear-1 crack for the same truncation frequency; the
estimate is set by the healthy teeth's steps, 8.7e-6 at 160 kHz for either gear), 23-DOF
AMM (``modes`` basis), default sensors and 5 kHz band.  ``success`` claims that the lines of the
band (stated in the message and ``details["truncation_band_hz"]``) are within ``tol`` =
1e-5 of each sensor's strongest line by the H vs H/2 estimate.  Checked against the lines of
a solve at twice the returned truncation (320 kHz); and two cases that must not be a
success: the truncation fixed at 20 kHz (estimate 3e-2), and 2280 rpm, where the estimate
is still 2.2e-5 at the 160 kHz cap.
"""

from __future__ import annotations

import numpy as np
import pytest

from models import testbed
from validation.faults.steady import diagnosis_gearbox
from validation.spectrum.healthy import predict_spectrum

BASIS = "modes"
CRACK = [dict(gear="gear3", type="crack", tooth=0, depth=1.5e-3)]
#: These tests are about the harmonic balance's truncation (the default route of
#: potential-energy descriptions is the knot route).
HB = "harmonic-balance"


def _v6(rpm):
    return diagnosis_gearbox(testbed(), CRACK, speed_rpm=rpm)


@pytest.mark.slow  # ~7 s: solves at 10 .. 320 kHz
def test_reported_lines_meet_the_stated_tolerance_at_twice_the_truncation():
    gb = _v6(1710.0)
    res = predict_spectrum(gb, None, basis=BASIS, fault_route=HB)
    assert res.success, res.message
    d = res.details
    f0 = res.fundamental_hz
    assert d["response_harmonics"] * f0 == pytest.approx(160e3, rel=1e-3)  # the cap reached
    band = d["truncation_band_hz"]
    assert band == pytest.approx(np.floor(5000.0 / f0) * f0) and f"to {band:.0f} Hz" in \
        res.message
    tol = d["truncation_tol"]
    ref = predict_spectrum(gb, None, basis=BASIS, fault_route=HB,
                           fault_max_frequency_hz=2 * d["response_harmonics"] * f0)
    for nm, s in res.sensors.items():
        est = d["truncation_estimate"][nm]
        assert est <= tol
        a = {ln.harmonic: ln.amplitude for ln in s.lines}
        b = {ln.harmonic: ln.amplitude for ln in ref.sensors[nm].lines}
        top = max(b.values())
        assert max(ln.frequency_hz for ln in s.lines) <= band + 1e-9
        # lines left out (below min_relative) count as 0 on either side
        err = max(abs(a.get(k, 0.0) - b.get(k, 0.0)) for k in set(a) | set(b)) / top
        assert err <= est <= tol, (nm, err, est)  # measured 1.3e-7 / 1.8e-8


def test_truncation_not_met_is_not_a_success():
    low = predict_spectrum(_v6(1710.0), None, basis=BASIS, fault_max_frequency_hz=20e3,
                         fault_route=HB)
    assert not low.success
    assert max(low.details["truncation_estimate"].values()) > 1e-3  # measured 3.0e-2
    assert "above tol 1e-05" in low.message
    fast = predict_spectrum(_v6(2280.0), None, basis=BASIS, fault_route=HB)  # to the cap
    assert fast.details["response_harmonics"] * fast.fundamental_hz == pytest.approx(
        160e3, rel=1e-3)
    assert not fast.success, fast.message
    assert max(fast.details["truncation_estimate"].values()) > 1e-5  # measured 2.2e-5
    assert "above tol" in fast.message
