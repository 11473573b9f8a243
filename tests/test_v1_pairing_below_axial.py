"""V1 pairs the AMM's and the beam model's frequencies by order, and that is like with like:
every list V1 compares (the lowest 12 for the converged band, 14 for the ANCF rows, 16 in
the figure) ends below the beam's first axial (shaft-extension) mode, which the AMM cannot
have.  Measured on the testbed's free drive train: the 20th elastic mode at 8 elements
(2854.3 Hz), the 21st at 16 and 32.  Control: the same criterion finds that axial mode.
"""

import numpy as np
import pytest

pytest.importorskip("exudyn")

from models.exudyn.build import exudyn_periodic_system  # noqa: E402
from models.testbed import testbed  # noqa: E402
from validation.suite.cases.mode_pairing import AXIAL_ENERGY_MIN, axial_fractions  # noqa: E402

#: The most modes any V1 comparison takes by order (_frequency_figure's 16).
V1_MODES = 16


@pytest.mark.parametrize("elements", [8, 16])
def test_v1_lists_end_below_the_first_axial_mode(elements):
    sysb, h, samples = exudyn_periodic_system(testbed(), model="beam", n_samples=2,
                                              fix_motor=False, return_handle=True,
                                              elements_per_shaft=elements)
    keep = np.asarray(samples.coordinates, int)
    axial = np.isin(keep, [h.coordinate(nd, 0) for nds in h.shaft_nodes.values()
                           for nd in nds])
    e = axial_fractions(np.real(sysb.K_harmonics[0]), sysb.M, axial, 3500.0)
    first = int(np.flatnonzero(e > AXIAL_ENERGY_MIN)[0])  # control: it is found
    assert e[first] > 0.99
    assert first >= V1_MODES, (first, e[:first + 1])
    assert np.all(e[:V1_MODES] < 0.01), e[:V1_MODES]
