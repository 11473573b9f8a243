"""compare_record on a record of known lines: explained with 0 dB amplitude ratio, an absent
strong line missed, an extra line unexplained; speed from a tachometer channel."""

import numpy as np
import pytest

from models import testbed
from validation.measure import load_measurement, read_measurement
from validation.measure.compare import PredictedLine, _speed, compare_record

FS = 20000.0


def _record(tmp_path, cols, meas="speed_rpm = 1710.0", sensor="input-far.force_y", unit="N",
            tach=None):
    names = list(cols)
    np.savez(tmp_path / "m.npz", **cols)
    text = f"[measurement]\n{meas}\nresolution_hz = 1.0\n"
    for n in names:
        s, u = ("", "V") if n == tach else (f'sensor = "{sensor}"\n', unit)
        text += (f'[[channels]]\nfile = "m.npz"\ncolumn = "{n}"\nname = "{n}"\n{s}'
                 f'unit = "{u}"\nsample_rate = {FS}\n')
    (tmp_path / "m.toml").write_text(text)
    return read_measurement(load_measurement(tmp_path / "m.toml"), 1.0)


def test_lines_explained_missed_and_unexplained(tmp_path):
    t = np.arange(int(4 * FS)) / FS
    rng = np.random.default_rng(0)
    x = (2.0 * np.sin(2 * np.pi * 547.2 * t) + 0.5 * np.sin(2 * np.pi * 1333.3 * t)
         + 0.01 * rng.standard_normal(t.size))
    rec = _record(tmp_path, {"a": x})
    lines = {"input-far.force_y": [
        PredictedLine(547.2, 2.0, "N", "stage2 mesh x1", "mesh"),
        PredictedLine(912.0, 1.0, "N", "stage1 mesh x1", "mesh"),
        PredictedLine(300.0, float("nan"), "N", "basis mode 3", "basis")]}
    res = compare_record(rec, lines, fmax=2000.0)
    c = res.channels["a"]
    by_f = {round(p["frequency_hz"]): p for p in c.peaks}
    assert set(by_f) == {547, 1333}
    p = by_f[547]
    assert p["explained"] and p["origin"] == "stage2 mesh x1"
    assert abs(p["frequency_error_hz"]) < 0.01
    assert abs(p["amplitude_ratio_db"]) < 0.05  # two-bin estimator: < 1e-3 relative
    assert not by_f[1333]["explained"]
    assert [m["origin"] for m in c.missed_lines] == ["stage1 mesh x1"]
    # negative control: at half the amplitude the ratio says -6 dB
    res2 = compare_record(rec, {"input-far.force_y": [
        PredictedLine(547.2, 4.0, "N", "x", "mesh")]}, fmax=2000.0)
    assert res2.channels["a"].peaks[0]["amplitude_ratio_db"] == pytest.approx(-6.02, abs=0.05)


def test_speed_from_tachometer(tmp_path):
    gb = testbed()
    t = np.arange(int(2 * FS)) / FS
    f_in = 1710.0 / 60 * 2.5  # pulses of the input shaft turning 2.5 times the testbed speed
    theta = 2 * np.pi * f_in * t
    tach = (np.mod(theta, 2 * np.pi) < 0.5).astype(float) * 5.0
    x = np.sin(2 * np.pi * 547.2 * t)
    rec = _record(tmp_path, {"a": x, "tach": tach},
                  meas='tachometer = "tach"\npulses_per_rev = 1\nshaft = "input"', tach="tach")
    rpm, note = _speed(rec, gb)
    assert rpm == pytest.approx(1710.0 * 2.5, rel=1e-4)
    assert "tachometer" in note


def test_tsa_per_shaft_from_the_input_tachometer(tmp_path):
    # tach on the input shaft; TSA of the intermediate shaft (speed ratio 32/80) recovers a
    # waveform periodic in the intermediate shaft's angle, amplitude 1 (noise sd 1 averaged)
    from models.gears.geometry import shaft_speed_ratios
    from validation.measure.compare import shaft_angle_of
    from validation.measure.signal import time_synchronous_average

    gb = testbed()
    r = float(shaft_speed_ratios(gb)["intermediate"])
    t = np.arange(int(4 * FS)) / FS
    th_in = 2 * np.pi * (28.5 * t + 2.0 * t**2)  # run-up from 28.5 Hz
    tach = (np.mod(th_in, 2 * np.pi) < 0.3).astype(float)
    th = r * th_in
    rng = np.random.default_rng(1)
    x = np.cos(3 * th) + rng.standard_normal(t.size)
    rec = _record(tmp_path, {"a": x, "tach": tach},
                  meas='tachometer = "tach"\nshaft = "input"', tach="tach")
    fn, t0, t1 = shaft_angle_of(rec, gb, "intermediate")
    tsa = time_synchronous_average(rec.channels["a"].x, FS, fn, t0, t1, samples_per_rev=64)

    def order3(avg):  # amplitude of order 3 (the tach fixes the angle origin up to a phase)
        return 2 * abs(np.mean(avg * np.exp(-3j * tsa.angle)))

    # noise sd 1 per sample; the resampling interpolates (one sample's noise per angle
    # point), the average over N revolutions leaves 1/sqrt(N) per point
    sigma = 1 / np.sqrt(tsa.revolutions)
    assert abs(order3(tsa.average) - 1) < 4 * sigma * np.sqrt(2 / 64)
    others = tsa.average - order3(tsa.average) * np.cos(3 * tsa.angle + np.angle(
        np.mean(tsa.average * np.exp(-3j * tsa.angle))))
    assert 0.6 * sigma < np.std(others) < 1.4 * sigma
    # negative control: the input shaft's angle does not synchronize the intermediate's order
    fn2, a, b = shaft_angle_of(rec, gb, "input")
    wrong = time_synchronous_average(rec.channels["a"].x, FS, fn2, a, b, samples_per_rev=64)
    assert np.std(wrong.average) < 0.3
