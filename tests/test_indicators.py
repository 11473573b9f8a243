"""Condition indicators (validation.faults.indicators) on synthetic signals with known values.

Closed forms: kurtosis of a sinusoid 3/2 (E cos^4 / (E cos^2)^2 = (3/8)/(1/4)), of Gaussian
noise 3; sixth moment ratio of a sinusoid 5/2 ((5/16)/(1/8)), of Gaussian noise 15;
FM0 of a pure mesh tone 2 (peak-to-peak 2A over A); sideband energy ratio of a synthetic
spectrum = sum of the given sideband amplitudes over the mesh amplitude; the TSA comb
filter |sin(pi M r) / (M sin(pi r))| for a component at non-integer shaft order r.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from validation.faults.indicators import (
    difference_signal,
    fm0,
    fm4,
    indicators,
    kurtosis,
    m6a,
    na4,
    order_amplitudes,
    residual_signal,
    rms,
    sideband_energy_ratio,
    sideband_level,
    tsa,
)

Z = 32  # teeth
N = 1024  # samples per revolution


def _rev(n=N):
    return np.arange(n) / n  # shaft angle, revolutions


def test_moments_of_sinusoid_and_gaussian():
    th = _rev(4096)
    s = 0.7 * np.cos(2 * np.pi * 5 * th + 0.3)
    assert kurtosis(s) == pytest.approx(1.5, rel=1e-12)
    assert rms(s) == pytest.approx(0.7 / math.sqrt(2), rel=1e-12)
    g = np.random.default_rng(1).standard_normal(200_000)
    # standard errors of the sample kurtosis and sixth moment: sqrt(24/n), sqrt(720/n)-ish
    assert kurtosis(g) == pytest.approx(3.0, abs=4 * math.sqrt(24 / g.size))
    from validation.faults.indicators import _moment_ratio

    assert _moment_ratio(s, 6) == pytest.approx(2.5, rel=1e-12)
    assert _moment_ratio(g, 6) == pytest.approx(15.0, abs=0.6)


def test_tsa_keeps_synchronous_and_combs_the_rest():
    fs, f_shaft, M = 2048.0 * 10, 10.0, 40
    t = np.arange(int(M * fs / f_shaft) + 1) / fs
    sync = np.cos(2 * np.pi * Z * f_shaft * t) + 0.3 * np.sin(2 * np.pi * 3 * f_shaft * t)
    r = 7.37  # non-integer shaft order
    asyn = np.cos(2 * np.pi * r * f_shaft * t)
    noise = 0.5 * np.random.default_rng(2).standard_normal(t.size)
    res = tsa(sync + asyn + noise, fs, f_shaft, samples_per_revolution=N)
    assert res.n_revolutions == M and res.samples_per_revolution == N
    th = res.angle
    ref = np.cos(2 * np.pi * Z * th) + 0.3 * np.sin(2 * np.pi * 3 * th)
    # the asynchronous tone averages to a known comb-filter response (its phase walks)
    comb = abs(math.sin(math.pi * M * r) / (M * math.sin(math.pi * r)))
    A = order_amplitudes(res.average - ref)
    assert comb < 0.05
    # exactly: (1/M) sum_k cos(2 pi r (theta + k)) = D cos(2 pi r theta + pi r (M - 1))
    D = math.sin(math.pi * M * r) / (M * math.sin(math.pi * r))
    avg_a = tsa(asyn, fs, f_shaft, samples_per_revolution=N).average
    assert np.allclose(avg_a, D * np.cos(2 * np.pi * r * th + math.pi * r * (M - 1)),
                       atol=1e-12)
    # Gaussian noise shrinks by sqrt(M): residual of the average is noise/sqrt(M) + comb
    err = res.average - ref
    assert np.std(err) < 3 * (0.5 / math.sqrt(M) * math.sqrt(fs / f_shaft / N) + comb)
    assert np.std(err) < 0.1
    assert A[Z] < 0.02 and A.max() < 0.1
    # resampled (non-integer samples per revolution): cubic-spline TSA of a smooth tone
    f2 = 10.3  # fs / f2 is not an integer
    sync2 = np.cos(2 * np.pi * Z * f2 * t) + 0.3 * np.sin(2 * np.pi * 3 * f2 * t)
    res2 = tsa(sync2, fs, f2, samples_per_revolution=256)
    ref2 = np.cos(2 * np.pi * Z * res2.angle) + 0.3 * np.sin(2 * np.pi * 3 * res2.angle)
    # cubic spline error ~ (omega h)^4 / 384 with ~62 samples per cycle of order 32: ~1e-7
    assert np.abs(res2.average - ref2).max() < 1e-5


def test_fm0_of_pure_mesh_tone_is_two():
    th = _rev()
    a = 2.5 * np.cos(2 * np.pi * Z * th)
    assert fm0(a, Z) == pytest.approx(2.0, rel=1e-12)
    # with a third mesh harmonic: extremes +-(A1 + A3) at the sampled phases 0 and pi
    b = a + 1.0 * np.cos(2 * np.pi * 3 * Z * th)
    assert fm0(b, Z) == pytest.approx(2.0, rel=1e-12)


def test_residual_and_difference_remove_the_regular_components():
    th = _rev()
    mesh = np.cos(2 * np.pi * Z * th) + 0.5 * np.cos(2 * np.pi * 2 * Z * th)
    shaft = 0.8 * np.cos(2 * np.pi * th)
    sb = 0.2 * np.cos(2 * np.pi * (Z + 1) * th) + 0.1 * np.cos(2 * np.pi * (2 * Z - 1) * th)
    other = 0.05 * np.cos(2 * np.pi * 5 * th + 1.0)
    x = mesh + shaft + sb + other + 3.0
    assert np.allclose(residual_signal(x, Z), sb + other, atol=1e-12)
    assert np.allclose(difference_signal(x, Z), other, atol=1e-12)
    # FM4 and M6A of a difference signal that is a sinusoid: 1.5 and 2.5
    assert fm4(x, Z) == pytest.approx(1.5, rel=1e-9)
    assert m6a(x, Z) == pytest.approx(2.5, rel=1e-9)
    # nothing left: undetermined, NaN (not a number passed off as valid)
    assert math.isnan(fm4(mesh + shaft + sb, Z))


def test_fm4_of_gaussian_difference_and_localized_fault():
    rng = np.random.default_rng(3)
    th = _rev(8192)
    mesh = np.cos(2 * np.pi * Z * th)
    noise = 0.01 * rng.standard_normal(th.size)
    healthy = fm4(mesh + noise, Z)
    assert healthy == pytest.approx(3.0, abs=4 * math.sqrt(24 / th.size))
    # one damaged tooth: a short impulse once per revolution raises FM4 well above 3
    impulse = 0.2 * np.exp(-0.5 * ((th - 0.3) / 0.002) ** 2)
    assert fm4(mesh + noise + impulse, Z) > 10


def test_na4_with_and_without_history():
    th = _rev()
    x = np.cos(2 * np.pi * Z * th) + 0.3 * np.cos(2 * np.pi * 7 * th)
    assert na4(x, Z) == pytest.approx(1.5, rel=1e-9)
    var = np.mean(residual_signal(x, Z) ** 2)
    # history with twice the variance: mean variance 1.5 var -> NA4 / 1.5^2
    assert na4(x, Z, history_variances=[2 * var]) == pytest.approx(1.5 / 1.5**2, rel=1e-9)


def test_sideband_level_and_energy_ratio():
    th = _rev()
    A_mesh = 2.0
    amps = {-3: 0.05, -1: 0.2, 1: 0.3, 2: 0.1, 6: 0.04, 7: 0.5}  # 7 is beyond 6 sidebands
    x = A_mesh * np.cos(2 * np.pi * Z * th)
    for k, a in amps.items():
        x = x + a * np.cos(2 * np.pi * (Z + k) * th + 0.1 * k)
    assert sideband_level(x, Z) == pytest.approx((0.2, 0.3), rel=1e-12)
    expected = sum(a for k, a in amps.items() if abs(k) <= 6) / A_mesh
    assert sideband_energy_ratio(x, Z) == pytest.approx(expected, rel=1e-12)
    assert sideband_energy_ratio(A_mesh * np.cos(2 * np.pi * Z * th), Z) == pytest.approx(
        0.0, abs=1e-12)


def test_indicators_dict_and_bad_input():
    fs, f_shaft = 20480.0, 20.0
    t = np.arange(int(10 * fs / f_shaft) + 1) / fs
    x = np.cos(2 * np.pi * Z * f_shaft * t) + 0.01 * np.random.default_rng(4).standard_normal(
        t.size)
    d = indicators(x, fs, f_shaft, Z)
    assert set(d) >= {"rms", "kurtosis", "fm0", "fm4", "na4", "m6a", "sideband_energy_ratio"}
    assert d["n_revolutions"] == 10 and d["fm0"] == pytest.approx(2.0, rel=0.05)
    with pytest.raises(ValueError, match="revolution"):
        tsa(x[:100], fs, f_shaft)
    with pytest.raises(ValueError, match="teeth"):
        fm4(x[:1024], 600)
    with pytest.raises(ValueError, match="finite"):
        rms([1.0, np.nan, 2.0, 3.0])
