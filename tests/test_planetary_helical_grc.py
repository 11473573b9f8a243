"""The GRC 750 kW example with its helix angles: the helical stage joined to the helical
parallel stages (models/examples/grc_750kw_helical.toml), each check with its control."""

import math
from pathlib import Path

import numpy as np
import pytest

from models import load_gearbox
from models.core.planetary_chain import planetary_chain
from models.gears.derived import gear_mass
from validation.amm.planetary_quasi import chain_quasi_floquet

EXAMPLES = Path(__file__).resolve().parents[1] / "models" / "examples"


@pytest.fixture(scope="module")
def helical():
    gb = load_gearbox(EXAMPLES / "grc_750kw_helical.toml")
    return gb, planetary_chain(gb)


@pytest.fixture(scope="module")
def spur():
    gb = load_gearbox(EXAMPLES / "grc_750kw.toml")
    return gb, planetary_chain(gb)


def test_axial_joins_carry_the_members_mass(helical, spur):
    """The sun's and the carrier's axial translations are their shafts' axial DOFs: the
    axial mass of the sun shaft is its own rho A L plus its gear plus the sun (closed form);
    the ring, not on a shaft, keeps its own axial coordinate.  Control: the spur example
    has no axial DOF."""
    gb, chain = helical
    names = chain.dof_names
    assert "planetary.ring.z" in names and "planetary.ring.tx" in names
    assert "planetary.sun.z" not in names and "planetary.carrier.z" not in names
    i = names.index("sun.x")
    shaft = gb.shaft("sun")
    expected = (shaft.density * shaft.area * shaft.length + gear_mass(gb, "ims-gear").mass
                + gb.planetary[0].sun.mass)
    assert abs(chain.M[i, i] - expected) < 1e-12 * expected
    j = names.index("lss.x")
    lss = gb.shaft("lss")
    assert abs(chain.M[j, j] - lss.density * lss.area * lss.length
               - gb.planetary[0].carrier.mass) < 1e-9
    assert "sun.x" not in spur[1].dof_names


def _mean_deviation(chain):
    res = chain_quasi_floquet(chain, cutoff_hz=990.0)
    e, m = np.asarray(res.exponents), np.asarray(res.mean_exponents)
    var = max(abs(law.coefficients(2)[1]) / law.mean for law in chain.mesh_laws)
    return res, float(np.nanmax(np.abs(e - m) / np.abs(m))), float(var)


def test_floquet_exponents_near_the_mean_system_by_the_overlap_averaging(helical, spur):
    """Quasi-periodic Hill on the helical GRC converges, and its exponents differ from the
    constant-coefficient (mean stiffness) eigenvalues by a second-order amount in the
    largest relative mesh harmonic ``eps`` (|c_1| / mean, reduced by the slicing over the
    overlap ratios 0.955 / 2.05 / 2.62): limit 0.1 eps^2 (the spur example's measured
    coefficient, 6.9e-5 / 0.05^2 = 0.028, with a margin of 4).  Control: the spur example
    (eps = 0.05) exceeds the helical limit."""
    res, dev, eps = _mean_deviation(helical[1])
    assert res.success and res.stable
    limit = 0.1 * eps ** 2
    assert eps < 0.01 and dev < limit
    res_s, dev_s, eps_s = _mean_deviation(spur[1])
    assert math.isclose(eps_s, 0.05, rel_tol=1e-12) and dev_s > limit
