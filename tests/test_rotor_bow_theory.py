"""The bent shaft's force on the AMM follows the model's shaft theory: a Timoshenko model
(``build_amm(shaft_theory="timoshenko")``) builds with a ``[[bow]]`` and the bowed shaft on
stiff bearings rests in the bow minus its straight line through the bearings (closed form:
the stress-free shape of a shaft bent ``delta sin(pi x / L)``), for both theories."""

from __future__ import annotations

import numpy as np
import pytest

from models.core.ritz import shaft_bases, shaft_bending_matrices
from models.core.rotor_loads import bow_coefficients
from models.description.loading import gearbox_from_dict
from models.description.schema import gearbox_to_dict
from models.testbed import testbed
from validation.amm.model import build_amm
from validation.spectrum.rotor_lines import amm_rotor_forces

#: the enriched 3-per-plane basis' error on the bowed shape: measured 2.2e-3 (Rayleigh) and
#: 3.7e-3 (Timoshenko) of the bow; 6 per plane 7e-4 / 3.2e-3
BASIS_ERROR = 1e-2


def _bowed():
    d = gearbox_to_dict(testbed())
    d["bow"] = [{"shaft": "input", "amplitude": 1e-5, "phase_deg": 0.0}]
    return gearbox_from_dict(d)


@pytest.mark.parametrize("theory", ["rayleigh", "timoshenko"])
def test_bow_force_builds_on_the_models_theory(theory):
    (exc,) = amm_rotor_forces(build_amm(_bowed(), shaft_theory=theory))
    assert exc.kind == "bow" and np.all(np.isfinite(exc.force)) and exc.magnitude > 0


def _rest_shape_error(theory, scale=1.0):
    gb = testbed()
    sh = gb.shaft("input")
    brg = [b.position for b in gb.bearings if b.shaft == "input"]
    bases = shaft_bases(gb, 3, "enriched", theory)
    b = bases["input"]

    class Layout:  # the one attribute bow_coefficients reads
        pass

    lay = Layout()
    lay.bases = bases
    _, Ks = shaft_bending_matrices(sh, b, theory)
    f = scale * Ks @ bow_coefficients(lay, sh, 1.0)
    K = Ks.copy()
    for xb in brg:
        p = b.evaluate(np.array([xb]), 0)[0]
        K += 1e13 * np.outer(p, p)
    xs = np.linspace(0.0, sh.length, 201)
    s0, s1 = np.sin(np.pi * np.array(brg) / sh.length)
    target = np.sin(np.pi * xs / sh.length) - (s0 + (s1 - s0) * (xs - brg[0])
                                                / (brg[1] - brg[0]))
    w = b.evaluate(xs, 0) @ np.linalg.solve(K, f)
    return float(np.abs(w - target).max() / np.abs(target).max())


@pytest.mark.parametrize("theory", ["rayleigh", "timoshenko"])
def test_bowed_shaft_rests_in_its_bow(theory):
    assert _rest_shape_error(theory) < BASIS_ERROR
    # control: the force of half the bow leaves half of it
    assert _rest_shape_error(theory, scale=0.5) > 0.4
