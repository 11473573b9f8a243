"""Rolling bearings on several shafts: the (1 + m)-frequency steady state
(validation.spectrum.rolling_lines) against the AMM time integration with the nonlinear
Hertzian bearings (validation.amm.rolling.simulate_rolling), on
examples/bearing_6205_all_shafts.toml (an SKF 6205 on each of the three shafts)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from models.description import load_gearbox
from validation.amm.rolling import simulate_rolling
from validation.spectrum.rolling_lines import (
    fit_lines,
    merge_frequencies,
    rational_relations,
    rolling_steady_state,
)

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "bearing_6205_all_shafts.toml"
MODEL = {"modes_per_plane": 2, "basis": "modes"}
NAMES = ("input-motor-side", "intermediate-a", "output-a")
H = (10, 6, 4, 4)


def test_equal_frequencies_merge_and_tooth_ratios_are_named():
    """Closed form: BPFO = 3.585 f_shaft on shafts at 1, 32/80 and 32/80 x 48/64 of the motor
    speed are in the ratio 10 : 4 : 3; a second bearing of the same geometry on the first
    shaft has the first one's frequency.  Negative control: a frequency off by 1e-6 is not
    merged and has no small-integer relation."""
    f = 3.585 * 28.5
    freqs, group = merge_frequencies([f, f * 0.4, f * (1 + 1e-12), f * 0.3])
    assert group == [0, 1, 0, 2] and len(freqs) == 3
    assert sorted((p, q) for _, _, p, q in rational_relations(freqs)) == [(2, 5), (3, 4), (3, 10)]
    off, g = merge_frequencies([f, f * (1 + 1e-6)])
    assert g == [0, 1] and rational_relations(off) == []


@pytest.fixture(scope="module")
def runs():
    gb = load_gearbox(EXAMPLE)
    pred = rolling_steady_state(gb, harmonics=H, tol=1e-3, **MODEL)
    flat = rolling_steady_state(gb, harmonics=H, tol=1e-3, frozen=("intermediate-a",), **MODEL)
    sim = simulate_rolling(gb, 0.25, dt_out=1e-4, rtol=1e-8, **MODEL)
    sel = {}
    for b in range(3):
        big = max(ln["along_load"][b] for ln in pred.lines if ln["frequency_hz"] > 0)
        sel.update({ln["k"]: ln for ln in pred.lines if 1 < ln["frequency_hz"] < 4900
                    and ln["along_load"][b] > 1e-3 * big})
    sel = sorted(sel.values(), key=lambda ln: ln["frequency_hz"])
    f = np.array([ln["frequency_hz"] for ln in sel])
    by = {}
    for b in range(3):
        a = float(sim.load_angle[b])
        u = sim.bearing_displacement[:, b] @ np.array([math.cos(a), math.sin(a)])
        # two windows after the start transient: their difference is the estimator's band
        fits = [fit_lines(sim.t[m], u[m], f) for m in
                ((sim.t >= 0.05) & (sim.t < 0.15), sim.t >= 0.15)]
        for i, ln in enumerate(sel):
            by[(b, ln["origin"])] = (ln["along_load"][b], fits[1][i],
                                     abs(fits[1][i] - fits[0][i]),
                                     float(np.abs(ln["second_order"][2 * b:2 * b + 2]).max()))
    return pred, flat, by


@pytest.mark.slow
def test_each_bearings_bpfo_and_the_mesh_lines_against_the_nonlinear_simulation(runs):
    pred, _, by = runs
    assert pred.success, pred.message
    assert pred.method.startswith("4-frequency harmonic balance (mesh f_m, ball passes BPFO of "
                                  "input-motor-side; intermediate-a; output-a)")
    assert np.allclose(pred.base_frequencies_hz[1:] / pred.base_frequencies_hz[1],
                       [1, 0.4, 0.3], rtol=1e-12)
    assert "rational relations" in pred.message
    # input and output BPFO: measured 1.4e-4 and 1.0e-4 (limit 1e-3, as with one bearing)
    for b in (0, 2):
        p, s, spread, second = by[(b, f"1 BPFO ({NAMES[b]})")]
        assert abs(s - p) <= 1e-3 * p, NAMES[b]
    # intermediate BPFO: measured 0.185; the linearization's own size there (the second-order
    # response, 0.24 of the line) plus the windows' spread (0.015) is the limit
    p, s, spread, second = by[(1, "1 BPFO (intermediate-a)")]
    assert abs(s - p) <= spread + second
    for b in range(3):
        # stage 1 x1: measured 3.2e-3, 4.0e-3, 1.4e-3
        p, s, spread, _ = by[(b, "mesh stage1 x1")]
        assert abs(s - p) <= 1e-2 * p, (b, "stage1")
        # stage 2 x1: measured 4.0e-2, 4.8e-2, 1.4e-2; limit the largest relative
        # second-order size of that line over the bearings (6.0e-2, at the intermediate one)
        worst = max(by[(c, "mesh stage2 x1")][3] / by[(c, "mesh stage2 x1")][0]
                    for c in range(3))
        p, s, spread, _ = by[(b, "mesh stage2 x1")]
        assert abs(s - p) <= spread + worst * p, (b, "stage2")


@pytest.mark.slow
def test_a_frozen_bearing_loses_exactly_its_bpfo_lines(runs):
    """Negative control: the intermediate bearing at its cage-mean stiffness and force: every
    line with a BPFO (intermediate-a) component is exactly zero, the other bearings' BPFO
    lines stay; the simulation has the intermediate line."""
    pred, flat, by = runs
    assert flat.success, flat.message
    mesh = max(ln["along_load"].max() for ln in flat.lines)
    hit = [ln for ln in flat.lines if ln["k"][2] != 0]
    assert all(ln["along_load"].max() <= 1e-14 * mesh for ln in hit)
    k_flat = {ln["k"]: ln["along_load"] for ln in flat.lines}
    k_full = {ln["k"]: ln["along_load"] for ln in pred.lines}
    for b, k in ((0, (0, 1, 0, 0)), (2, (0, 0, 0, 1))):
        assert abs(k_flat[k][b] - k_full[k][b]) <= 0.05 * k_full[k][b]
    p, s, _, _ = by[(1, "1 BPFO (intermediate-a)")]
    assert s > 0.5 * p > 1e3 * k_flat.get((0, 0, 1, 0), np.zeros(3))[1] + 1e-15
