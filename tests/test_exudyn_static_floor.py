"""Exudyn's static solve of the beam model above its round-off floor.

After one Newton step the beam model's static residual stalls at a round-off floor of the
elements' internal forces (strains formed from node positions), which grows with the number
of elements: relative to the initial residual 3.6e-10, 1.3e-9, 2.9e-9 and 0.7-1.2e-8 at 8,
16, 32 and 64 elements per shaft on the loaded testbed without backlash and mesh damping
(V3's linear setting; with the testbed's backlash the initial residual is larger and 1e-10
relative is met).  A fixed relative tolerance of
1e-10 therefore fails from 16 elements (the converged beam reference V3 needs); the default
is 1e-9 per element (:data:`models.exudyn.static.STATIC_RELATIVE_TOLERANCE_PER_ELEMENT`).
"""

import numpy as np
import pytest

pytest.importorskip("exudyn")

from models.exudyn.build import (  # noqa: E402
    build_exudyn_gearbox,
    new_system,
    solve_static_state,
    static_initial_state,
)
from models.testbed import testbed  # noqa: E402
from validation.suite.cases.v3_spectra import linear_variant  # noqa: E402


def _beam(elements):
    SC, mbs = new_system()
    h = build_exudyn_gearbox(mbs, linear_variant(testbed()), shafts="beam",
                             mesh_function="symbolic", elements_per_shaft=elements,
                             sensors=False)
    h.info["system_container"] = SC
    mbs.Assemble()
    return h


def test_static_solve_at_16_elements_reaches_the_equilibrium():
    """At 16 elements the default tolerance converges, and to the equilibrium: a second
    solve from the result moves no coordinate by more than 1e-9 of the largest static
    tilt (the Newton update at the floor), while the solve itself moves the tilts of the
    linear start by second-order amounts.  Negative control: the former fixed relative
    tolerance 1e-10 lies below the floor and the solver reports failure."""
    h = _beam(16)
    q0 = static_initial_state(h)
    h.set_initial_state(q0)
    q1 = solve_static_state(h)
    tilt = [h.coordinate(n, c) for ns in h.shaft_nodes.values() for n in ns for c in (4, 5)]
    scale = np.abs(q1[tilt]).max()
    assert 0 < np.abs(q1 - q0)[tilt].max() < 0.02 * scale  # second order in the tilts
    h.set_initial_state(q1)
    q2 = solve_static_state(h)
    assert np.abs(q2 - q1)[tilt].max() < 1e-9 * scale
    h.set_initial_state(q0)
    with pytest.raises(RuntimeError, match="static solver"):
        solve_static_state(h, relative_tolerance=1e-10)
