"""AMM testbed at the paper's size (24 DOF, fundamental 182.4 Hz): Hill vs monodromy
multipliers to 1e-8.

The two are independent routes: Hill's truncated hyper-eigenproblem (harmonics of K(t)) and
the DOP853-integrated fundamental matrix over one period (K(t) from the same harmonics).
"""

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from floquet import common_fundamental, hill, monodromy
from models import testbed
from validation.amm.model import build_amm


@pytest.fixture(scope="module")
def testbed_system():
    m = build_amm(testbed(), modes_per_plane=3, basis="modes")
    return m, m.to_periodic_system()


def test_testbed_fundamental(testbed_system):
    m, sysm = testbed_system
    assert sysm.n == 24
    assert common_fundamental(list(m.mesh_frequencies_hz)) == pytest.approx(182.4, rel=1e-12)
    assert sysm.fundamental_hz == pytest.approx(182.4, rel=1e-12)


@pytest.mark.slow
def test_testbed_hill_vs_monodromy(testbed_system):
    _, sysm = testbed_system
    res = hill(sysm, harmonics=25)
    assert res.success, res.message
    assert res.rigid_body == 1  # free drive train: one rigid rotation, kept out of the basis
    assert res.exponents.shape == (46,)
    assert res.hill_size == 51 * 46
    mo = monodromy(sysm, unfold=res)
    assert mo.success, mo.message
    cost = np.abs(res.multipliers[:, None] - mo.multipliers[None, :])
    r, c = linear_sum_assignment(cost)
    assert np.abs(res.multipliers[r] - mo.multipliers[c]).max() < 1e-8
    # unfolded by matching, the monodromy gives Hill's physical basis frequencies
    np.testing.assert_allclose(np.sort(mo.frequencies_hz), np.sort(res.frequencies_hz),
                               rtol=1e-8, atol=1e-6)
    assert res.stable and mo.stable
