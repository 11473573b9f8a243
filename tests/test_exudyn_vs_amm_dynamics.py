"""Exudyn modal gearbox vs the standalone AMM model: Floquet basis frequencies and time response.

* Floquet (Hill) basis frequencies of ``exudyn_periodic_system`` (linearized Exudyn model
  sampled at phases, ``floquet.from_exudyn``) equal those of the AMM model's
  ``to_periodic_system`` with the same Ritz basis: a single gear pair with sinusoidal mesh
  stiffness, and the testbed (23 DOF, motor held) with H = 4 harmonics (a Hill solve took
  1.5-17 s here depending on machine load and floquet/hill.py's version; fewer harmonics
  than a converged Hill result needs, but both models get the same truncation).  Measured
  agreement: ~1e-13 relative.  The Hill results are
  compared as computed; whether the truncation has converged is floquet's concern.
* A 20 ms response at 1710 rpm (backlash, sinusoidal stiffness, static start with backlash):
  the Exudyn modal model (generalized-alpha, fixed step 10 us, symbolic mesh) against
  ``validation.amm.simulate.simulate`` (DOP853) on the same 20 kHz output grid.  Measured with
  10 us: max error 3.4 % of the RMS variation (gear 1 angular velocity) and 0.4 % (mesh
  deflection); 5 us: 0.9 % and 0.09 % (the generalized-alpha step error, O(h^2)).
"""

import numpy as np
import pytest

pytest.importorskip("exudyn")

from gearbox_cases import single_pair_dict  # noqa: E402

from floquet import hill  # noqa: E402
from models import gearbox_from_dict  # noqa: E402
from models.exudyn.build import exudyn_periodic_system, simulate_exudyn  # noqa: E402
from models.testbed import testbed  # noqa: E402
from validation.amm.model import build_amm  # noqa: E402
from validation.amm.simulate import simulate  # noqa: E402


def _pair():
    d = single_pair_dict(load_torque=20.0)
    d["meshes"][0]["stiffness"] = {"model": "sinusoidal", "mean": 2e8, "variation": 0.2}
    return gearbox_from_dict(d)


def _basis_frequencies(gb, harmonics):
    sa = build_amm(gb, 3, fix_motor=True).to_periodic_system()
    se = exudyn_periodic_system(gb, "modal", n_samples=32, modes_per_plane=3)
    assert se.n == sa.n
    fa = np.sort(hill(sa, harmonics=harmonics).frequencies_hz)
    fe = np.sort(hill(se, harmonics=harmonics).frequencies_hz)
    return fa, fe


def test_floquet_basis_frequencies_single_pair():
    fa, fe = _basis_frequencies(_pair(), 4)
    np.testing.assert_allclose(fe, fa, rtol=1e-8, atol=1e-8)


def test_floquet_basis_frequencies_testbed():
    fa, fe = _basis_frequencies(testbed(), 4)
    np.testing.assert_allclose(fe, fa, rtol=1e-8, atol=1e-8)


def test_time_response_at_1710_rpm_vs_standalone():
    gb = testbed()
    amm = build_amm(gb, 3, fix_motor=True)
    ra = simulate(amm, 0.02, dt_out=5e-5)
    re = simulate_exudyn(gb, "modal", duration=0.02, step=1e-5, mesh_function="symbolic")
    np.testing.assert_allclose(re["t"], ra.t, atol=1e-12)
    iv = ra.dof_names.index("theta.gear1")
    pairs = [("gear1 angular velocity", ra.v[:, iv], re["gear_angular_velocity"]["gear1"],
              0.06)]
    for i, m in enumerate(ra.mesh_names):
        pairs.append((f"{m} deflection", ra.u_mesh[:, i], re["mesh_deflection"][m], 0.01))
    for name, a, e, tol in pairs:
        rms = np.sqrt(np.mean((a - a.mean()) ** 2))
        assert rms > 0
        err = np.max(np.abs(a - e)) / rms
        assert err < tol, (name, err)
