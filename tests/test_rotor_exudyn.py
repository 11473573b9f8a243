"""Rotor excitations on the Exudyn modal model against the AMM's harmonic transfer.

The testbed with an unbalance on gear 1, integrated by Exudyn (modal shafts, the Python mesh
law with its stiffness variation): the input-shaft x1 line of gear 1's (y, z) translation
against the AMM's harmonic-transfer prediction (:func:`floquet.forced.harmonic_transfer` at
the shaft frequency).
"""

import numpy as np
import pytest

from floquet.forced import harmonic_transfer
from floquet.modal import Outputs
from models.description.loading import gearbox_from_dict
from models.description.schema import gearbox_to_dict
from models.testbed import testbed
from validation.amm.drive import motor_held
from validation.amm.model import build_amm
from validation.spectrum.rotor_lines import amm_rotor_forces

pytest.importorskip("exudyn")

UNBALANCE = {"gear": "gear1", "mass": 2e-3, "radius": 0.03, "phase_deg": 25.0}


def _with(**tables):
    d = gearbox_to_dict(testbed())
    d.update(tables)
    return gearbox_from_dict(d)


def _x1_prediction(gb):
    """The AMM's x1 state (2n,) complex and gear 1's (y, z) rows, the shaft frequency."""
    amm = build_amm(gb, 3, fix_motor=motor_held(gb), gyroscopic=False)
    exc = amm_rotor_forces(amm)[0]
    n = amm.n
    system = amm.to_periodic_system(n_harmonics=40)
    state = Outputs.from_rows(tuple(f"s{i}" for i in range(2 * n)), {0: np.eye(2 * n)},
                              np.zeros(2 * n, int), ("",) * (2 * n))
    G = harmonic_transfer(system, np.stack([exc.force.real, exc.force.imag], 1), state,
                          [exc.frequency_hz], [0])
    return amm, G[0, 0][:, 0] + 1j * G[0, 0][:, 1], exc.frequency_hz


def test_exudyn_rotor_loads_listed_on_modal_and_beam():
    """The same excitations listed on the modal and the beam model (the beam and ANCF
    routes are checked in tests/test_rotor_exudyn_beam.py)."""
    from models.exudyn import build_exudyn_gearbox, new_system

    gb = _with(unbalance=[UNBALANCE],
               misalignment=[{"coupling": "motor", "parallel_offset": 1e-4}])
    _, mbs = new_system()
    h = build_exudyn_gearbox(mbs, gb, shafts="modal", sensors=False, graphics=False)
    kinds = [(r["kind"], r["order"]) for r in h.info["rotor_loads"]]
    assert kinds == [("unbalance", 1), ("misalignment", 2)]
    f_in = h.info["rotor_loads"][0]["frequency_hz"]
    assert h.info["rotor_loads"][1]["frequency_hz"] == pytest.approx(2 * f_in, rel=1e-12)
    _, mbs = new_system()
    hb = build_exudyn_gearbox(mbs, gb, shafts="beam", elements_per_shaft=4, sensors=False,
                              graphics=False)
    assert hb.info["rotor_loads"] == h.info["rotor_loads"]


@pytest.mark.slow
def test_exudyn_unbalance_line_against_amm_prediction():
    """Two Exudyn runs from the static deflection, one with the unbalance and started on
    the AMM's predicted x1 state: their difference is the x1 response (the model is linear
    in contact, the mesh lines and their start cancel).  The record, 1 / 5.7 s, holds whole
    periods of 28.5 Hz and of every sideband nu + n f0 (f0 = 182.4 Hz, a 5.7 Hz grid), so
    the DFT at 28.5 Hz leaks nothing of the steady lines; what remains is the start's
    transient (the AMM state's f0 sidebands and the models' difference) and the
    integrator's error.  Limit: the models' difference without the unbalance (the relative
    difference of gear 1's static deflection, 8e-9) + 1e-5, twice the generalized-alpha
    period error (omega h)^2 / 12 = 5e-6 at 28.5 Hz and the step h = 1 / (4 fs) (measured
    1.6e-7; about 20 s).  Negative control: the mass doubled in the AMM only."""
    from models.exudyn import (
        build_exudyn_gearbox,
        new_system,
        simulate_exudyn,
        static_initial_state,
    )

    gb = _with(unbalance=[UNBALANCE])
    amm, Y, nu = _x1_prediction(gb)
    n = amm.n
    rows = amm.gear_translation_rows("gear1")
    pred = np.abs(rows @ Y[:n])

    _, mbs = new_system()
    h = build_exudyn_gearbox(mbs, gb, shafts="modal", modes_per_plane=3, sensors=False,
                             graphics=False)
    mbs.Assemble()
    qs = np.asarray(static_initial_state(h), float)
    idx = [h.modal_index(nm) for nm in amm.dof_names]
    xs_amm = rows @ amm.static_deflection(phase=np.zeros(len(amm.mesh_names)))
    model_diff = float(np.max(np.abs(rows @ qs[idx] / xs_amm - 1)))
    q1, v1 = qs.copy(), np.zeros_like(qs)
    q1[idx] += Y[:n].real
    v1[idx] = Y[n:].real

    fs, T = 5700.0, 1 / 5.7
    runs = [simulate_exudyn(g, "modal", duration=T + 3 / fs, sample_rate_hz=fs,
                            modes_per_plane=3, initial_state=s)
            for g, s in ((gb, (q1, v1)), (testbed(), (qs, np.zeros_like(qs))))]
    t = runs[0].t
    k0 = 1  # the stored samples are uniform from the second one
    m = int(round(T * fs))
    assert np.allclose(np.diff(t[k0:k0 + m + 1]), 1 / fs, rtol=1e-6)
    dx = (runs[0].gear_translation["gear1"] - runs[1].gear_translation["gear1"])[k0:k0 + m]
    amp = 2 * np.abs(np.exp(-2j * np.pi * nu * t[k0:k0 + m]) @ dx) / m
    err = float(np.max(np.abs(amp / pred - 1)))
    tol = model_diff + 1e-5
    print(f"models' static difference {model_diff:.1e}; exudyn / amm x1 line - 1: {err:.2e}")
    assert err < tol, (amp, pred)
    # negative control: twice the mass in the AMM only
    _, Y2, _ = _x1_prediction(_with(unbalance=[{**UNBALANCE, "mass": 4e-3}]))
    assert np.max(np.abs(amp / np.abs(rows @ Y2[:n]) - 1)) > tol
