"""The compiled rolling-bearing law (validation.amm.rolling_kernel) against the numpy law it
replaces in the time integration (validation.amm.rolling.RollingBearingForces,
``compiled=False``): the same equations to rounding, and records that differ by less than
the integrator's own error."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from models.description.schema import BearingDefect
from models.testbed import testbed
from validation.amm.drive import described_amm
from validation.amm.rolling import (
    RollingBearingForces,
    linearized_description,
    rolling_static_state,
    simulate_bearing_fault,
    with_rolling_bearings,
)

MODEL = {"modes_per_plane": 2, "basis": "modes"}
#: rounding of sums of ~10 terms of cos, sin and powers: ~1e-15 relative
ROUNDING = 1e-12


def _gb(defects: dict):
    """The testbed with an SKF 6205 at every bearing and ``defects`` (index -> defect)."""
    gb = with_rolling_bearings(testbed())
    bs = list(gb.bearings)
    for i, d in defects.items():
        bs[i] = dataclasses.replace(bs[i], rolling=dataclasses.replace(bs[i].rolling, defect=d))
    return dataclasses.replace(gb, bearings=tuple(bs))


def _pair(defects, angles):
    gb = _gb(defects)
    model = described_amm(linearized_description(gb, **MODEL), **MODEL)
    kw = {"duration": 0.3, "load_angles": angles}
    comp = RollingBearingForces(model, gb, **kw)
    ref = RollingBearingForces(model, gb, compiled=False, **kw)
    return model, comp, ref, rolling_static_state(model, ref)


CASES = {
    "outer with slip, inner": {0: BearingDefect("outer", 20e-6, 10.0, None, 1.0, 2),
                               3: BearingDefect("inner", 15e-6, 12.0, 30.0, 0.0, 0)},
    # shallower than the static approach (~1 um): the element keeps a reduced contact
    "element with slip": {0: BearingDefect("element", 0.6e-6, 10.0, None, 2.0, 5)},
    "healthy": {},
}


@pytest.mark.parametrize("name", list(CASES))
def test_compiled_law_is_the_numpy_law(name):
    model, comp, ref, x = _pair(CASES[name], {0: 0.3, 3: -1.2})
    rng = np.random.default_rng(1)
    # times over 0.3 s: ~3 cage revolutions, dozens of element passes over each spall;
    # states around the static one so that elements enter and leave contact
    ts = np.sort(rng.uniform(0.0, 0.3, 1500))
    xs = x + rng.normal(0.0, 0.3, (ts.size, x.size)) * np.abs(x)
    F_ref = np.array([ref.bearing_loads(t, xk) for t, xk in zip(ts, xs, strict=True)])
    F_comp = comp.loads_along(ts, xs)
    scale = np.max(np.abs(F_ref))
    assert np.max(np.abs(F_comp - F_ref)) <= ROUNDING * scale
    sel = slice(0, None, 50)
    for t, xk in zip(ts[sel], xs[sel], strict=True):
        g_ref, g_comp = ref(t, xk, None), comp(t, xk, None)
        assert np.max(np.abs(g_comp - g_ref)) <= ROUNDING * np.max(np.abs(g_ref))
        k_ref, k_comp = ref.tangent(t, xk), comp.tangent(t, xk)
        assert np.max(np.abs(k_comp - k_ref)) <= ROUNDING * np.max(np.abs(k_ref))
    # the in-place terms of the integration: M^-1 F in y = [x - x_ref, v]
    Minv, n = np.linalg.inv(model.M), model.n
    add_rhs, add_jac = comp.premultiplied(Minv, x)
    assert ref.premultiplied(Minv, x) is None  # the numpy path takes the generic hook
    for t, xk in zip(ts[sel], xs[sel], strict=True):
        y = np.concatenate([xk - x, np.zeros(n)])
        out, J = np.zeros(2 * n), np.zeros((2 * n, 2 * n))
        add_rhs(t, y, out)
        add_jac(t, y, J)
        a_ref = Minv @ ref(t, xk, None)
        assert np.max(np.abs(out[n:] - a_ref)) <= ROUNDING * np.max(np.abs(Minv @ ref.RtKlR @ xk))
        j_ref = Minv @ ref.jacobian(t, xk, None)[0]
        assert np.max(np.abs(J[n:, :n] - j_ref)) <= ROUNDING * np.max(np.abs(j_ref))
        assert not np.any(out[:n]) and not np.any(J[:n]) and not np.any(J[n:, n:])
    if not CASES[name]:
        return
    # negative controls: the sampled times do see the spalls (the same slip without the
    # spalls differs by far more than the limit), and the comparison resolves a spall 0.1 %
    # deeper
    flat = {i: dataclasses.replace(d, depth=0.0) for i, d in CASES[name].items()}
    _, no_spall, _, _ = _pair(flat, {0: 0.3, 3: -1.2})
    assert np.max(np.abs(no_spall.loads_along(ts, xs) - F_ref)) > 1e-3 * scale
    deeper = {i: dataclasses.replace(d, depth=1.001 * d.depth) for i, d in CASES[name].items()}
    _, comp2, _, _ = _pair(deeper, {0: 0.3, 3: -1.2})
    assert np.max(np.abs(comp2.loads_along(ts, xs) - F_ref)) > 1e3 * ROUNDING * scale


def test_compiled_record_within_the_integrators_error():
    # the dataset's record (outer spall, 1 % slip, 12 kHz, rtol 1e-6): the compiled and the
    # numpy law take different step sequences (rounding), so their records differ by the
    # integration error; each is measured against a record at rtol 1e-9 (numpy law)
    kw = {"location": "outer", "duration": 0.025, "slip_percent": 1.0, "fs": 12000.0,
          "rtol": 1e-6}
    fine = simulate_bearing_fault(**{**kw, "rtol": 1e-9}, compiled=False).signal
    ref = simulate_bearing_fault(**kw, compiled=False).signal
    comp = simulate_bearing_fault(**kw).signal
    scale = np.ptp(fine)
    e_ref = np.max(np.abs(ref - fine)) / scale
    e_comp = np.max(np.abs(comp - fine)) / scale
    assert 0 < e_ref < 1e-4  # the reference path's own error at rtol 1e-6 (~8e-6)
    # as accurate as the reference at the same tolerance (2x: the error of one step
    # sequence vs another), and the two records within the sum of their errors
    assert e_comp <= 2 * e_ref
    assert np.max(np.abs(comp - ref)) / scale <= e_comp + e_ref
    # negative control: a spall 1 % deeper changes the record by far more than that
    deeper = simulate_bearing_fault(**kw, depth=20.2e-6).signal
    assert np.max(np.abs(deeper - ref)) / scale > 10 * (e_comp + e_ref)
    assert math.isfinite(scale) and scale > 0
