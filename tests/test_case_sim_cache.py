"""V4 keeps its last ramp simulation (a second run with another prediction reuses it): the
kept record must be the simulated description's own.  A ``Gearbox``'s repr is a summary
(name, counts, teeth, speed): two descriptions differing in a bearing stiffness print the
same, so a cache keyed on it would hand one the other's record."""

from __future__ import annotations

from models import testbed, with_value
from validation.analyses import FLOQUET_CUTOFF_HZ
from validation.suite.cases import v4_speed_profile as v4
from validation.suite.cases.v3_spectra import linear_variant


def test_v4_simulation_kept_per_description_not_per_summary(monkeypatch):
    calls = []

    def fake_simulate(amm, T, prof, t_end, dt, **kw):
        calls.append(amm)
        return object()

    monkeypatch.setattr(v4, "simulate_reduced", fake_simulate)
    monkeypatch.setattr(v4, "_SIM_CACHE", {})
    lin = linear_variant(testbed())
    stiffer = with_value(lin, "bearings[2].stiffness_y", 1.05 * lin.bearings[2].stiffness_y)
    assert repr(stiffer) == repr(lin) and stiffer != lin  # the summary hides the change
    prof = v4.ramp_profile(lin.operating.speed_rpm, True)
    first = v4._simulate(lin, prof, FLOQUET_CUTOFF_HZ, 20000.0, lambda msg: None)
    again = v4._simulate(lin, prof, FLOQUET_CUTOFF_HZ, 20000.0, lambda msg: None)
    assert again[3] is first[3] and len(calls) == 1  # the same description: reused
    other = v4._simulate(stiffer, prof, FLOQUET_CUTOFF_HZ, 20000.0, lambda msg: None)
    assert len(calls) == 2 and other[3] is not first[3]  # control: simulated anew
    slower = v4.ramp_profile(lin.operating.speed_rpm, True, start_fraction=0.5)
    v4._simulate(stiffer, slower, FLOQUET_CUTOFF_HZ, 20000.0, lambda msg: None)
    assert len(calls) == 3  # another profile: simulated anew


def test_v3_beam_simulation_kept_per_description_not_per_summary(monkeypatch):
    from validation.suite.cases import v3_spectra as v3

    calls = []

    def fake_simulate_exudyn(gb, **kw):
        calls.append(gb)
        return object()

    monkeypatch.setattr(v3, "simulate_exudyn", fake_simulate_exudyn)
    monkeypatch.setattr(v3, "_SIM_CACHE", {})
    lin = linear_variant(testbed())
    stiffer = with_value(lin, "bearings[2].stiffness_y", 1.05 * lin.bearings[2].stiffness_y)
    assert repr(stiffer) == repr(lin) and stiffer != lin
    first = v3._simulate(lin, 0.01, 8, 20000.0)
    assert v3._simulate(lin, 0.01, 8, 20000.0) is first and len(calls) == 1  # reused
    other = v3._simulate(stiffer, 0.01, 8, 20000.0)
    assert len(calls) == 2 and other is not first and calls[-1] is stiffer  # control: anew
