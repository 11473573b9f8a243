"""validation.amm.ramp: the reduced linear AMM under a speed profile (V4's simulation).

Reference: validation.amm.simulate.simulate (DOP853, rtol 1e-10) on the unreduced 23-DOF model
(T = I) over a ramp with a corner (inertial load switched off there).  The trapezoidal
rule's error is second order: halving the step divides it by >= 2.5 (measured 2.7-3.6,
the high modes' phase error not yet asymptotic), 4e-5 of the peak-to-peak mesh
deflection at the default 8 steps per 50 us sample.
"""

import numpy as np
import pytest

from models.description.gearbox import SpeedProfile
from models.testbed import testbed


@pytest.fixture(scope="module")
def ramp_case():
    from dataclasses import replace

    from validation.amm.model import build_amm
    from validation.amm.simulate import simulate
    from validation.suite.cases.v3_spectra import linear_variant

    lin = linear_variant(testbed())
    prof = SpeedProfile((0.0, 0.03, 0.06), (1026.0, 1300.0, 1300.0))
    lin_p = replace(lin, operating=replace(lin.operating, profile=prof))
    amm = build_amm(lin_p, 3, "modes", fix_motor=True)
    ref = simulate(amm, 0.06, dt_out=5e-5, profile=prof, initial="rest", method="DOP853",
                   rtol=1e-10, atol=1e-16)
    return amm, prof, ref


def test_trapezoidal_ramp_converges_to_the_reference(ramp_case):
    from validation.amm.ramp import reduced_basis, simulate_reduced

    amm, prof, ref = ramp_case
    T, dropped = reduced_basis(amm, None)
    assert T.shape == (amm.n, amm.n) and np.isnan(dropped)
    pp = np.ptp(ref.u_mesh, axis=0)
    err = {}
    for sub in (8, 16):
        r = simulate_reduced(amm, T, prof, 0.06, 5e-5, substeps=sub)
        np.testing.assert_allclose(r.t, ref.t, atol=1e-12)
        err[sub] = float(np.max(np.abs(r.u_mesh - ref.u_mesh) / pp))
    assert err[8] < 1e-4, err
    assert err[8] / err[16] >= 2.5, err
    # negative control: without the ramp's inertial load the response is another one
    flat = SpeedProfile((0.0, 0.06), (1026.0, 1026.0))
    r = simulate_reduced(amm, T, flat, 0.06, 5e-5)
    assert np.max(np.abs(r.u_mesh - ref.u_mesh) / pp) > 100 * err[8]


def test_reduced_basis_is_the_spectrum_reduction():
    """The default model reduced at 6 kHz: modes below the cutoff plus the static
    correction (three vectors: two mesh couplings and the load), as predict_spectrum's."""
    from validation.amm.model import build_amm
    from validation.amm.ramp import reduced_basis
    from validation.spectrum.healthy import predict_spectrum

    gb = testbed()
    amm = build_amm(gb, fix_motor=True)
    T, dropped = reduced_basis(amm, 6000.0)
    res = predict_spectrum(gb, ["stage1.deflection"], excitation="load", fmax_hz=3000.0,
                           cutoff_hz=6000.0)
    red = res.details["reduction"]
    assert T.shape == (amm.n, red["reduced_dof"])
    assert dropped == pytest.approx(red["lowest_dropped_hz"], rel=1e-9)
    # M-orthonormal basis
    np.testing.assert_allclose(T.T @ amm.M @ T, np.eye(T.shape[1]), atol=1e-9)
