"""Neimark-Sacker points located by the Hill route against the monodromy route.

Systems: a forced linear oscillator (mass 1, stiffness 1, damping 0.002, force
``0.01 cos(omega t)``) with a light attachment (mass 0.05) coupled by a weak linear spring
0.005, a damper 0.01 and a nonlinear law on ``u = x1 - x2`` (a nonlinear energy sink): a
cubic spring ``g = u^3`` (smooth; H = 8, omega 0.85-1.15: Neimark-Sacker points at 0.95098
and 1.06442, folds at 1.06117 / 1.08599) or a backlash spring (stiffness 0.05, half
backlash 0.1, no stiffness in the dead zone: contact loss at every orbit; H = 16, omega
0.9-1.02: Neimark-Sacker points at 0.95653 and 0.99308).  Two degrees of freedom, so a
complex pair can leave the unit circle (for one degree of freedom the pair's product is
``exp(-int c) < 1``).

Reference: the Magnus monodromy of the same H-harmonic orbits at every point
(``stability_method="monodromy"``, ``stability_stride=1``).  The orbits, and so the branch
points, do not depend on the stability route, so both routes bracket each crossing by the
same two points; the check is that the Hill routes ("hill" at every point, the default
"hill" with the adaptive stride 8, and "auto") find the same Neimark-Sacker points within
one continuation step (the parameter distance of the bracketing points: 9.4e-4 / 4.6e-4
cubic, 1.03e-3 / 8.7e-4 backlash).  Measured: 5e-4 steps and 0 (the second cubic point is
placed halfway, its largest real multiplier staying outside), 1e-8 and 5e-7 steps with
backlash, where the Hill multipliers differ from the monodromy's by ~5e-5.

Angle: the crossing pair's ``theta = arg mu`` at the two bracketing points by Hill at H
against the monodromy (4000 Magnus steps) of the same orbit, within the Hill truncation
error bound ``2 |theta_H - theta_2H|`` (the H-harmonic orbit kept, the Hill matrix at 2H)
plus the monodromy's own error (twice its change from 1000 to 4000 steps) plus 1e-9.
Measured: cubic 1.4e-12 to 1.7e-11 (smooth: Hill converges fast in H), backlash 4e-7 to
5.1e-6 against limits 1.6e-5 to 4.3e-5.

Negative control (both checks): the linearization ``(dg/du, dg/du')`` replaced by its mean
over the period in the stability evaluation only (the orbits untouched): no
Neimark-Sacker point is found (the folds, located by the tangent, remain), and its angle
misses the monodromy's by 0.28-0.85 rad.  (The structural damping with its sign flipped is
no control here: the undamped part is conservative, so the flipped damping maps the
multipliers to about ``1 / conj(mu)``, and the other pair enters the unit circle near where
the true pair leaves it: 0.3 and 0 steps away (cubic), 0.48 steps (backlash).)
"""

from __future__ import annotations

import sys

import numpy as np
import pytest

from floquet.nonlinear import NonlinearSystem, continuation, hbm_multipliers
from floquet.nonlinear import stability as stab
from floquet.nonlinear.laws import BacklashLaw, CallableLaw, cubic_law

# case: (coupling law, harmonics H, omega range, expected NS points to 3 digits)
CASES = {
    "cubic": (cubic_law(1.0), 8, (0.85, 1.15), [0.951, 1.064]),
    "backlash": (BacklashLaw(0.05, 0.0, 0.1), 16, (0.9, 1.02), [0.957, 0.993]),
}
_BRANCHES = {}


def _sink(law, damping_sign=1.0):
    c1, c2, k2, eps = 0.002, 0.01, 0.005, 0.05
    M = np.diag([1.0, eps])
    K = np.array([[1.0 + k2, -k2], [-k2, k2]])
    C = damping_sign * np.array([[c1 + c2, -c2], [-c2, c2]])
    return NonlinearSystem(M, C, K, [[1.0, -1.0]], [law],
                           forcing=lambda tau: np.column_stack([0.01 * np.cos(tau), 0 * tau]))


def _run(case, **kw):
    law, H, rng, _ = CASES[case]
    return continuation(_sink(law), *rng, harmonics=H, max_step=0.05, **kw)


def _reference(case):
    if case not in _BRANCHES:
        _BRANCHES[case] = _run(case, stability_method="monodromy", stability_stride=1)
    return _BRANCHES[case]


def _ns(branch):
    return [b for b in branch.bifurcations if b.type == "neimark_sacker"]


def _steps_apart(branch, ref):
    """Largest distance of the branch's NS points from the reference's, in steps (inf if
    their number differs)."""
    a, b = _ns(branch), _ns(ref)
    if len(a) != len(b) or not b:
        return np.inf
    worst = 0.0
    for x, y in zip(a, b, strict=True):
        step = abs(ref.parameter[y.index + 1] - ref.parameter[y.index])
        worst = max(worst, abs(x.parameter - y.parameter) / step)
    return worst


@pytest.mark.parametrize("case", list(CASES))
def test_reference_has_two_neimark_sacker_points(case):
    ref = _reference(case)
    assert ref.success, ref.message
    ns = _ns(ref)
    assert [round(b.parameter, 3) for b in ns] == CASES[case][3]
    for b in ns:  # a complex pair on the unit circle, away from +-1
        assert abs(abs(b.multiplier) - 1) < 0.02 and 0.5 < abs(np.angle(b.multiplier)) < 1.0


@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize("method, stride", [("hill", 1), ("hill", 8), ("auto", 8)])
def test_hill_neimark_sacker_within_one_step_of_monodromy(case, method, stride):
    ref = _reference(case)
    br = _run(case, stability_method=method, stability_stride=stride)
    assert np.array_equal(br.parameter, ref.parameter)  # the same branch points
    if method == "hill":
        assert br.stats["stability_monodromy"] == 0  # Hill answered everywhere
    assert _steps_apart(br, ref) <= 1.0


def _pair_angle(mu):
    """|theta| of the complex pair of largest modulus."""
    mu = np.asarray(mu)
    c = mu[np.abs(mu.imag) > 1e-6]
    return float(abs(np.angle(c[np.argmax(np.abs(c))])))


def _mean_coefficient_law(law):
    """``law`` with its linearization ``(dg/du, dg/du')`` replaced by its mean over the
    samples of the orbit's period (the time variation left out)."""
    def jac(tau, u, du):
        _, a, b = law.evaluate(tau, u, du)
        return np.full_like(a, a.mean()), np.full_like(b, b.mean())

    return CallableLaw(lambda tau, u, du: law.evaluate(tau, u, du)[0], jac)


@pytest.mark.parametrize("case", list(CASES))
def test_crossing_angle_within_the_truncation_error(case):
    law, H, _, _ = CASES[case]
    system, ref = _sink(law), _reference(case)
    wrong = _sink(_mean_coefficient_law(law))
    for b in _ns(ref):
        for i in (b.index, b.index + 1):
            sol = ref.solutions[i]
            th_h = _pair_angle(hbm_multipliers(system, sol, fallback=False).multipliers)
            th_2h = _pair_angle(stab.hill_multipliers(system, sol, 2 * H)[0])
            th_m = _pair_angle(stab.orbit_multipliers(system, sol, 4000))
            th_m1 = _pair_angle(stab.orbit_multipliers(system, sol, 1000))
            lim = 2 * abs(th_h - th_2h) + 2 * abs(th_m - th_m1) + 1e-9
            assert abs(th_h - th_m) <= lim, (i, th_h, th_m, lim)
            # negative control: the linearization without its time variation misses it
            th_w = _pair_angle(hbm_multipliers(wrong, sol).multipliers)
            assert abs(th_w - th_m) > 100 * lim, (i, th_w, th_m, lim)


def _mean_coefficient_route(system, hb, method, tol, steps):
    """The Hill route (monodromy fallback) of the linearization without its time variation
    (negative control: the orbits untouched)."""
    wrong = NonlinearSystem(system.M, system.C, system.K, system.W,
                            [_mean_coefficient_law(law) for law in system.laws],
                            forcing=system.forcing)

    def route(sol):
        r = stab.hbm_multipliers(wrong, sol, tol=tol, monodromy_steps=steps)
        return r.multipliers, r.route

    return route


@pytest.mark.parametrize("case", list(CASES))
def test_control_constant_linearization_loses_the_points(case, monkeypatch):
    ref = _reference(case)
    cont = sys.modules["floquet.nonlinear.continuation"]
    monkeypatch.setattr(cont, "_multiplier_route", _mean_coefficient_route)
    wrong = _run(case, stability_stride=1)
    assert _steps_apart(wrong, ref) > 1.0
