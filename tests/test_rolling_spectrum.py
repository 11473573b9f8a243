"""The two-frequency steady state of the testbed on an SKF 6205 against the AMM time
integration with the nonlinear Hertzian bearing (validation.amm.rolling.simulate_rolling)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from models.description import load_gearbox
from validation.amm.rolling import simulate_rolling
from validation.spectrum.rolling_lines import fit_lines, rolling_steady_state

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "bearing_6205.toml"
MODEL = {"modes_per_plane": 2, "basis": "modes"}


@pytest.fixture(scope="module")
def runs():
    gb = load_gearbox(EXAMPLE)
    pred = rolling_steady_state(gb, harmonics=(10, 8), **MODEL)
    flat = rolling_steady_state(gb, harmonics=(10, 8), bearing_variation=False, **MODEL)
    sim = simulate_rolling(gb, 0.25, dt_out=1e-4, rtol=1e-8, **MODEL)
    a = float(sim.load_angle[0])
    u = sim.bearing_displacement[:, 0] @ np.array([math.cos(a), math.sin(a)])
    big = max(ln["along_load"][0] for ln in pred.lines if ln["frequency_hz"] > 0)
    sel = [ln for ln in pred.lines if 1 < ln["frequency_hz"] < 4900
           and ln["along_load"][0] > 1e-5 * big]
    f = np.array([ln["frequency_hz"] for ln in sel])
    # two windows after the start transient: their difference is the estimator's band
    fits = [fit_lines(sim.t[m], u[m], f) for m in
            ((sim.t >= 0.05) & (sim.t < 0.15), sim.t >= 0.15)]
    by = {ln["origin"]: (ln, fits[0][i], fits[1][i]) for i, ln in enumerate(sel)}
    return pred, flat, by


def _line(by, origin):
    ln, a0, a1 = by[origin]
    return ln["along_load"][0], a1, abs(a1 - a0), abs(ln["second_order"]).max()


@pytest.mark.slow
def test_bpfo_and_mesh_lines_against_the_nonlinear_simulation(runs):
    pred, _, by = runs
    assert pred.success, pred.message
    assert pred.method.startswith("two-frequency harmonic balance (mesh f_m, ball pass BPFO "
                                  "of input-motor-side)")
    # BPFO: measured 3.5e-4 (the two windows' estimates differ by 4.5e-4)
    p, s, spread, second = _line(by, "1 BPFO (input-motor-side)")
    assert abs(s - p) <= 1e-3 * p
    # mesh lines: measured 1.1e-3 and 7.6e-4 (the windows' spread up to 9e-3: a slow
    # start transient)
    for name in ("mesh stage1 x1", "mesh stage2 x1"):
        p, s, spread, second = _line(by, name)
        assert abs(s - p) <= 1e-2 * p, name
    # mesh +- BPFO sidebands (2e-3 of the mesh line): within the estimator's floor there,
    # the drift of the neighbouring mesh line's estimate between the windows
    pm, _, drift, _ = _line(by, "mesh stage1 x1")
    for name in ("mesh stage1 x1 - 1 BPFO (input-motor-side)",
                 "mesh stage1 x1 + 1 BPFO (input-motor-side)"):
        p, s, spread, second = _line(by, name)
        assert p > 1e-3 * pm, name
        assert abs(s - p) <= drift + spread, name  # measured 2.0e-11, 2.3e-11 <= 2.5e-10


@pytest.mark.slow
def test_without_the_stiffness_variation_there_is_no_bpfo_line(runs):
    """Negative control: the bearing at its cage-mean stiffness and force gives no BPFO line
    or sideband (exactly zero), the simulation has the line."""
    pred, flat, by = runs
    assert flat.success, flat.message
    k_flat = {ln["k"]: ln["along_load"][0] for ln in flat.lines}
    mesh = k_flat[(5, 0)]
    for k in ((0, 1), (5, -1), (5, 1)):
        assert k_flat.get(k, 0.0) <= 1e-14 * mesh
    p, s, _, _ = _line(by, "1 BPFO (input-motor-side)")
    assert s > 0.5 * p > 1e3 * k_flat.get((0, 1), 0.0) + 1e-15


@pytest.mark.slow
def test_mesh_lines_converge_with_the_enriched_basis(runs):
    """The mesh lines depend on the AMM basis through the model (the time integration of
    each model agrees with its own lines, the test above at 2 modes per plane): the
    enriched basis is converged (3 and 4 functions per plane agree to 2e-6, limit 1e-4; 2
    and 3 differ by 2.5e-3 on stage 1's x1); negative control: 2 free-free modes per plane, the
    old default, are 80 % low on stage 2's x1 (3.0e-9 m against 1.53e-8)."""
    gb = load_gearbox(EXAMPLE)
    lines = {}
    for mpp in (3, 4):
        res = rolling_steady_state(gb, harmonics=(10, 8), modes_per_plane=mpp,
                                   basis="enriched")
        assert res.success, res.message
        lines[mpp] = {ln["origin"]: ln["along_load"][0] for ln in res.lines}
    for name in ("mesh stage1 x1", "mesh stage2 x1", "1 BPFO (input-motor-side)"):
        assert abs(lines[4][name] - lines[3][name]) <= 1e-4 * lines[4][name], name
    _, _, by = runs
    modes2 = by["mesh stage2 x1"][0]["along_load"][0]
    assert modes2 < 0.5 * lines[3]["mesh stage2 x1"]
