"""Floquet exponents of a faulted gearbox over the long period (validation.faults.floquet).

Independent reference: the truncated-Fourier-series model of the same gearbox integrated by
:func:`floquet.longperiod.harmonic.long_period_monodromy` (DOP853 on the harmonics over the whole
period, no repetition, no collocation).  The series converges to the tabulated stiffness as
its harmonics grow, so its exponents must approach the local-fault route's.
"""

import json

import numpy as np
import pytest
from cli_run import run_main

from floquet.hill import match_exponents
from floquet.longperiod.harmonic import long_period_monodromy
from floquet.longperiod.localfault import local_fault_monodromy
from models import testbed
from validation.faults.floquet import local_fault_system
from validation.faults.steady import diagnosis_gearbox

CUTOFF = 1000.0


def _crack(depth=1e-3, tooth=0):
    return diagnosis_gearbox(testbed(), [dict(gear="gear1", type="crack", tooth=tooth,
                                              depth=depth)])


def _exponents(res):
    e = np.asarray(res.exponents)
    return e[np.isfinite(e)]


def _series_exponents(gb, top_hz, fix_motor=False):
    """The truncated-series model of ``gb`` (harmonics of the long fundamental up to
    ``top_hz``), reduced at CUTOFF, by DOP853 over the whole period."""
    from floquet.reduction import reduce_modal
    from validation.amm.model import build_amm
    from validation.faults.steady import long_fundamental_hz, long_period_system

    model = build_amm(gb, fix_motor=fix_motor)
    f0 = long_fundamental_hz(model)
    red = reduce_modal(long_period_system(model, n_harmonics=int(np.ceil(top_hz / f0))), CUTOFF)
    r = long_period_monodromy(red.system, tol=1e-8, rtol=1e-8, n_steps=64)
    assert r.success, r.message
    return _exponents(r.result)


def _exact_exponents(depth):
    r = local_fault_monodromy(local_fault_system(_crack(depth), cutoff_hz=CUTOFF)[0])
    assert r.success, r.message
    return _exponents(r.result)


def _on(ref, x):
    """``x`` reordered to pair with ``ref`` one-to-one."""
    ia, ib = match_exponents(ref, x)
    out = np.empty_like(ref)
    out[ia] = x[ib]
    return out


@pytest.mark.slow
def test_crack_effect_matches_the_converging_series_model():
    """The crack's effect on the exponents (1 mm minus a vanishing 1e-7 m crack; the crack
    compliance is continuous in the depth) by the local-fault route against the series
    model's: the difference falls as the series grows (measured 7.0e-4 at 2 kHz, 5.8e-5 at
    8 kHz, of an effect of 0.025 1/s); half the crack is 0.015 away."""
    e1 = _exact_exponents(1e-3)
    e0 = _on(e1, _exact_exponents(1e-7))
    effect = e1 - e0
    diff = {}
    for top in (2000.0, 8000.0):
        s_effect = (_on(e1, _series_exponents(_crack(1e-3), top))
                    - _on(e1, _series_exponents(_crack(1e-7), top)))
        diff[top] = float(np.abs(effect - s_effect).max())
    assert np.abs(effect).max() > 0.01  # the crack does move the exponents
    assert diff[8000.0] < diff[2000.0] / 5, diff
    assert diff[8000.0] < 0.01 * np.abs(effect).max(), diff
    # negative control: the effect of half the crack is far from the series' 1 mm effect
    half = _on(e1, _exact_exponents(0.5e-3)) - e0
    assert np.abs(half - effect).max() > 50 * diff[8000.0]


def _healthy_pem():
    return diagnosis_gearbox(testbed(), [])


def test_vanishing_crack_gives_the_healthy_exponents_unfolded_alike():
    """Over the long period the exponents are known modulo 5.7 Hz; the default unfolding
    (the base-period average system's exponents, themselves by Hill's centroid rule over
    the healthy period) puts a vanishing crack's exactly on the healthy gearbox's (the
    same exact-stiffness route over its own 1/182.4 Hz period)."""
    r = local_fault_monodromy(local_fault_system(_crack(1e-7), cutoff_hz=CUTOFF)[0])
    h_sys, info = local_fault_system(_healthy_pem(), cutoff_hz=CUTOFF)
    assert info["repeats"] == 1
    h = local_fault_monodromy(h_sys)
    assert r.success and h.success, (r.message, h.message)
    e, eh = _exponents(r.result), _exponents(h.result)
    # first order in the depth: 1e-7 / 1e-3 of the 1 mm crack's 0.025 1/s, plus round-off
    assert np.abs(e - _on(e, eh)).max() < 1e-4


def test_healthy_tabulated_stiffness_converging_series():
    """Healthy potential-energy gearbox: the exact-stiffness route against the default
    route's truncated series (DOP853 over the healthy period), converging with its
    harmonics (2 kHz and 8 kHz of the 182.4 Hz fundamental)."""
    from floquet import monodromy
    from floquet.reduction import reduce_modal
    from validation.amm.model import build_amm

    e = _exponents(local_fault_monodromy(local_fault_system(_healthy_pem(),
                                                            cutoff_hz=CUTOFF)[0]).result)
    # the kept modes (the static-correction states above the cutoff, heavily damped and
    # strongly modulated, are a device of the reduction: their family member differs)
    kept = np.abs(e.imag) < 2 * np.pi * CUTOFF
    model = build_amm(_healthy_pem())
    diff = {}
    for top in (2000.0, 8000.0):
        n = int(np.ceil(top * model.period))
        red = reduce_modal(model.to_periodic_system(n_harmonics=n), CUTOFF)
        s = _exponents(monodromy(red.system, rtol=1e-11, unfold="centroid"))
        diff[top] = float(np.abs(e - _on(e, s))[kept].max())
    # measured 0.157 / 0.052 / 0.0092 / 0.00099 1/s at 2 / 4 / 8 / 16 kHz
    assert diff[8000.0] < diff[2000.0] / 5, diff


def _cli(*args):
    """The command line's ``main`` in this process (tests/cli_run.py)."""
    return run_main(*args)


def test_cli_floquet_on_a_faulted_description(faulted_toml):
    r = _cli("floquet", "--config", str(faulted_toml), "--cutoff-hz", "1500", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["route"] == "local-fault monodromy"
    assert d["success"], d["message"]
    assert d["fundamental_hz"] == pytest.approx(5.7, rel=1e-12)
    assert d["error_estimate"] <= 1e-8
    f = np.array(d["frequencies_hz"], dtype=float)
    assert np.sum(~np.isfinite(f)) == d["undetermined"]
    assert d["long_period"]["repeats"] == 32


def test_cli_hill_on_a_faulted_description_is_refused(faulted_toml):
    r = _cli("floquet", "--config", str(faulted_toml), "--method", "hill")
    assert r.returncode == 2
    assert len(r.stderr.strip().splitlines()) == 1
    assert "--method auto" in r.stderr
