"""Signal processing against closed forms: white-noise PSD coverage (Monte Carlo), the peak
estimator on sinusoids of known frequency/amplitude, order tracking of a run-up, TSA."""

import numpy as np
import pytest
import scipy.stats

from validation.measure.signal import (
    _dof,
    find_lines,
    order_track,
    peak_estimator_error,
    shaft_angle,
    tach_pulses,
    time_synchronous_average,
    welch_psd,
)


def _coverage(overlap, naive=False, records=150, n=1000, fs=1000.0, seed=1):
    rng = np.random.default_rng(seed)
    true = 2.0 / fs  # one-sided PSD of unit-variance white noise
    hits = []
    for _ in range(records):
        p = welch_psd(rng.standard_normal(n), fs, resolution_hz=10.0, overlap=overlap)
        lo, hi = p.lower, p.upper
        if naive:  # chi-square with 2K dof, as if the segments were independent
            nu = 2 * p.n_averages
            lo = nu * p.psd / scipy.stats.chi2.ppf(0.975, nu)
            hi = nu * p.psd / scipy.stats.chi2.ppf(0.025, nu)
        hits.append(((lo <= true) & (true <= hi))[1:-1])
    return float(np.mean(hits))


@pytest.mark.parametrize("overlap", [0.0, 0.5])
def test_psd_confidence_interval_covers_white_noise(overlap):
    # 150 x 49 bins: binomial sd 0.0025 (bins nearly independent); 0.012 = ~4.5 sd
    assert abs(_coverage(overlap) - 0.95) < 0.012


def test_psd_interval_negative_control_independent_segments():
    # at 75 % overlap the segments are correlated: 2K dof (~74) overstates nu (~39) and the
    # interval is too narrow: coverage falls well below 95 %
    assert _coverage(0.75, naive=True) < 0.90
    assert abs(_coverage(0.75) - 0.95) < 0.015


def test_dof_closed_forms():
    w = np.hanning(1001)[:-1]  # periodic Hann
    assert _dof(w, 1000, 10) == pytest.approx(20.0)  # no overlap: 2K
    # 50 % overlapped Hann: rho_1 = (sum w_n w_{n+N/2})^2 / (sum w^2)^2 = 1/36 exactly
    k = 50
    assert _dof(w, 500, k) == pytest.approx(2 * k / (1 + 2 * (1 - 1 / k) / 36), rel=1e-9)


def test_psd_level_and_resolution():
    fs, n = 2000.0, 40000
    x = np.random.default_rng(2).standard_normal(n) * 3.0
    p = welch_psd(x, fs, resolution_hz=4.0)
    assert p.resolution_hz == 4.0 and p.f[1] - p.f[0] == 4.0
    assert p.enbw_hz == pytest.approx(1.5 * 4.0)  # Hann: 1.5 bins
    assert np.mean(p.psd[1:-1]) == pytest.approx(9.0 * 2 / fs, rel=0.02)
    with pytest.raises(ValueError, match="resolution_hz"):
        welch_psd(x[:100], fs, resolution_hz=4.0)


def test_peak_estimator_on_known_sinusoids():
    # noise-free sums of 20 sinusoids at random off-bin frequencies >= 10 bins apart
    for seed, res in ((0, 5.0), (3, 2.0)):
        ferr, aerr = peak_estimator_error(seed=seed, resolution_hz=res)
        assert ferr < 1e-3  # bins
        assert aerr < 1e-3  # relative
    # negative control: the plain bin maximum is off by up to half a bin, amplitude -1.4 dB
    fs, f0 = 1000.0, 103.37
    t = np.arange(10000) / fs
    p = welch_psd(np.sin(2 * np.pi * f0 * t), fs, resolution_hz=2.0)
    k = int(np.argmax(p.amplitude))
    assert abs(p.f[k] - f0) > 0.1 * p.resolution_hz
    assert p.amplitude[k] < 0.95
    pk = find_lines(p, min_snr_db=20)
    assert abs(pk.frequency_hz[0] - f0) < 1e-3 * p.resolution_hz
    assert pk.amplitude[0] == pytest.approx(1.0, rel=1e-3)


def test_peak_in_noise_and_snr():
    fs = 5000.0
    rng = np.random.default_rng(4)
    t = np.arange(50000) / fs
    x = 0.2 * np.sin(2 * np.pi * 777.7 * t) + rng.standard_normal(t.size) * 0.05
    pk = find_lines(welch_psd(x, fs, resolution_hz=5.0))
    assert len(pk) == 1
    assert pk.frequency_hz[0] == pytest.approx(777.7, abs=0.05 * 5.0)
    assert pk.amplitude[0] == pytest.approx(0.2, rel=0.05)


def _runup(fs=5000.0, seconds=4.0, f0=10.0, f1=30.0):
    t = np.arange(int(fs * seconds)) / fs
    theta = 2 * np.pi * (f0 * t + 0.5 * (f1 - f0) / seconds * t**2)
    tach = (np.mod(theta, 2 * np.pi) < 0.3).astype(float)  # one pulse per revolution
    return t, theta, tach


def test_order_tracking_of_a_runup():
    fs = 5000.0
    t, theta, tach = _runup(fs)
    x = np.sin(7 * theta) + 0.5 * np.sin(12.5 * theta)
    tp = tach_pulses(tach, fs)
    a = (30.0 - 10.0) / 4.0  # Hz/s
    k = np.arange(1, tp.size + 1)  # revolution k starts at f0 t + a t^2 / 2 = k
    exact = (-10.0 + np.sqrt(100.0 + 2 * a * k)) / a
    assert tp.size == 79
    np.testing.assert_allclose(tp, exact, atol=1 / fs)  # within one sample
    fn, t0, t1 = shaft_angle(tp, 1)
    osp = order_track(x, fs, fn, t0, t1, samples_per_rev=64)
    k7 = np.argmin(np.abs(osp.orders - 7))
    assert osp.amplitude[k7] == pytest.approx(1.0, rel=0.02)
    pk = find_lines(welch_psd(np.sin(7 * theta), fs, resolution_hz=fs / t.size))
    # negative control: in time the order smears over 70-210 Hz, no line stands out
    assert np.max(pk.amplitude, initial=0.0) < 0.5


def test_tsa_recovers_the_synchronous_waveform():
    fs = 5000.0
    t, theta, tach = _runup(fs, f0=20.0, f1=20.0)
    rng = np.random.default_rng(5)
    sync = np.cos(3 * theta) + 0.3 * np.sin(8 * theta)
    x = sync + np.sin(2 * np.pi * 137.1 * t) + rng.standard_normal(t.size)
    fn, t0, t1 = shaft_angle(tach_pulses(tach, fs), 1)
    tsa = time_synchronous_average(x, fs, fn, t0, t1, samples_per_rev=128)
    th = tsa.angle + fn(t0)
    ref = np.cos(3 * th) + 0.3 * np.sin(8 * th)
    err = np.sqrt(np.mean((tsa.average - ref) ** 2))
    # noise sd 1 per sample at ~2 samples per angle point, averaged over ~78 revolutions
    assert tsa.revolutions >= 75
    assert err < 3.0 / np.sqrt(tsa.revolutions)
    assert err > 0.1 / np.sqrt(tsa.revolutions)  # it is an average, not the clean signal
