"""The continuation's ``stability_method="auto"``: at orbits with contact loss of a small
state (the V7 gear pair: 2 states) the monodromy instead of a Hill matrix of more than
``SMALL_STATE_HILL_ROWS`` rows, Hill elsewhere.

References: the monodromy with 4000 Magnus steps (fourth order: its error is far below the
checked limits) and the monodromy at every point.  Negative controls: the Hill route at the
same contact-loss orbits misses the accuracy limit the auto route meets (Hill converges like
``H^-2.5`` with the jumps of the linearization), and without its switch saltation the
monodromy reference is not met either.
"""

import numpy as np
import pytest

from floquet.hill import match_exponents
from floquet.nonlinear import continuation
from floquet.nonlinear import stability as stab
from floquet.nonlinear.hbm import HarmonicBalance
from floquet.nonlinear.stability import SMALL_STATE_HILL_ROWS, hbm_multipliers, orbit_multipliers
from validation.bench.nonlinear import gear_pair_case


def _err(a, b):
    i, j = match_exponents(np.asarray(a), np.asarray(b))
    return float(np.max(np.abs(np.asarray(a)[i] - np.asarray(b)[j])))


@pytest.fixture(scope="module")
def contact_orbits():
    sysm, opts = gear_pair_case()
    br = continuation(sysm, 0.5, 1.2, stability=False, **opts)
    sols = [s for s in br.solutions if np.max(s.contact_loss_fraction()) > 0]
    assert len(sols) > 20
    return sysm, sols[::8]


def test_auto_route_at_contact_loss_is_the_accurate_monodromy(contact_orbits):
    """Auto: route monodromy at every contact-loss orbit (66 Hill rows > the limit), its
    multipliers within 1e-5 of the 4000-step monodromy (fourth order with 66 steps: ~1e-6
    measured); control: Hill at the same orbits misses 1e-5 (up to ~4e-3)."""
    sysm, sols = contact_orbits
    hb = HarmonicBalance(sysm, sols[0].harmonics, 1, sols[0].n_samples)
    assert (2 * hb.H + 1) * 2 > SMALL_STATE_HILL_ROWS
    auto_err, hill_err = [], []
    for s in sols:
        ref = orbit_multipliers(sysm, s, 4000)
        r = hbm_multipliers(sysm, s, hb, small_state_rows=SMALL_STATE_HILL_ROWS)
        assert r.route == "monodromy" and "cheaper" in r.message
        auto_err.append(_err(r.multipliers, ref))
        hill = hbm_multipliers(sysm, s, hb, fallback=False, tol=1.0)
        assert hill.route == "hill"
        hill_err.append(_err(hill.multipliers, ref))
    assert max(auto_err) < 1e-5
    assert max(hill_err) > 1e-5  # control: the Hill route is not that accurate here


def test_monodromy_reference_needs_its_saltation(contact_orbits, monkeypatch):
    """Control of the reference itself: the monodromy without the saltation matrices of
    the damping jumps at the switches misses the 4000-step reference by far more than
    1e-5."""
    sysm, sols = contact_orbits
    s = sols[len(sols) // 2]
    ref = orbit_multipliers(sysm, s, 4000)
    switches = stab._switches
    # the segments between the switches kept, the jumps' saltation matrices dropped
    monkeypatch.setattr(stab, "_switches", lambda system, sol: ([], switches(system, sol)[1]))
    wrong = orbit_multipliers(sysm, s)
    assert _err(wrong, ref) > 1e-3


def test_auto_continuation_as_the_monodromy_at_every_point():
    """Auto (adaptive) over both folds of the gear pair: the same stability at every point
    and the same folds as the monodromy at every point; Hill answered at the orbits
    without contact loss, the monodromy at those with it."""
    sysm, opts = gear_pair_case()
    auto = continuation(sysm, 0.6, 1.0, stability_method="auto", **opts)
    ref = continuation(sysm, 0.6, 1.0, stability_method="monodromy", stability_stride=1,
                       **opts)
    assert len(auto) == len(ref)
    assert np.array_equal(auto.stable, ref.stable)
    assert [(f.parameter, f.turn) for f in auto.folds] == [(f.parameter, f.turn)
                                                          for f in ref.folds]
    assert len(auto.folds) == 2
    assert auto.stats["stability_hill"] > 0 and auto.stats["stability_monodromy"] > 0
