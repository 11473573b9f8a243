"""Neimark-Sacker points located by the Hill route against the monodromy route.

System: a forced linear oscillator (mass 1, stiffness 1, damping 0.002) with a light
attachment (mass 0.05) coupled by a cubic spring (``g = u^3`` on ``u = x1 - x2``), a weak
linear spring 0.005 and a damper 0.01 (a nonlinear energy sink), force ``0.01 cos(omega t)``.
Two degrees of freedom, so a complex pair can leave the unit circle (for one degree of
freedom the pair's product is ``exp(-int c) < 1``).  On omega 0.85-1.15 at H = 8 the branch
has two folds (1.06117, 1.08599) and two Neimark-Sacker points (0.95098 on the lower branch,
1.06442 past the upper fold), measured with the monodromy at every point.

Reference: the Magnus monodromy of the same H-harmonic orbits at every point
(``stability_method="monodromy"``, ``stability_stride=1``).  The orbits, and so the branch
points, do not depend on the stability route, so the two routes bracket each crossing by the
same two points; the check is that the Hill routes ("hill" at every point, the default
"hill" with the adaptive stride, and "auto") find the same Neimark-Sacker points within one
continuation step (the parameter distance of the bracketing points, 9.4e-4 and 4.6e-4).

Angle: the crossing pair's ``theta = arg mu`` at the two bracketing points by Hill at H
against the monodromy (4000 Magnus steps) of the same orbit, within the Hill truncation
error bound ``2 |theta_H - theta_2H|`` (the H-harmonic orbit kept, the Hill matrix at 2H)
plus the monodromy's own error (twice its change from 1000 to 4000 steps) plus 1e-9.
Measured: Hill against the 4000-step monodromy 1.4e-12 to 1.7e-11 (the orbit is smooth: Hill
converges fast in H); the default 34-step monodromy of the reference itself is off by
2e-6 to 2.2e-5, and the NS points of the two routes differ by 5e-7 in omega (< 0.001 steps).

Negative control (both checks): the linearization's coefficient ``dg/du = 3 u^2`` replaced
by its mean over the period in the stability evaluation only (the orbits untouched): no
Neimark-Sacker point is found (the folds, located by the tangent, remain), and its angle
misses the monodromy's by 0.28-0.85 rad.  (The structural damping with its sign flipped is
no control here: the undamped part is conservative, so the flipped damping maps the
multipliers to about ``1 / conj(mu)``, and the second pair enters the unit circle where the
true pair leaves it: the same two points, 0.3 steps and 0 steps away.)
"""

from __future__ import annotations

import sys

import numpy as np
import pytest

from floquet.nonlinear import NonlinearSystem, continuation, hbm_multipliers
from floquet.nonlinear import stability as stab
from floquet.nonlinear.laws import CallableLaw, cubic_law

H = 8
RANGE = (0.85, 1.15)
OPTS = dict(harmonics=H, max_step=0.05)


def _sink(damping_sign=1.0):
    c1, c2, k2, eps = 0.002, 0.01, 0.005, 0.05
    M = np.diag([1.0, eps])
    K = np.array([[1.0 + k2, -k2], [-k2, k2]])
    C = damping_sign * np.array([[c1 + c2, -c2], [-c2, c2]])
    return NonlinearSystem(M, C, K, [[1.0, -1.0]], [cubic_law(1.0)],
                           forcing=lambda tau: np.column_stack([0.01 * np.cos(tau), 0 * tau]))


@pytest.fixture(scope="module")
def system():
    return _sink()


@pytest.fixture(scope="module")
def reference(system):
    return continuation(system, *RANGE, stability_method="monodromy", stability_stride=1,
                        **OPTS)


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


def test_reference_has_two_neimark_sacker_points(reference):
    assert reference.success, reference.message
    ns = _ns(reference)
    assert [round(b.parameter, 3) for b in ns] == [0.951, 1.064]
    for b in ns:  # a complex pair on the unit circle, away from +-1
        assert abs(abs(b.multiplier) - 1) < 0.02 and 0.5 < abs(np.angle(b.multiplier)) < 1.0


@pytest.mark.parametrize("method, stride", [("hill", 1), ("hill", 8), ("auto", 8)])
def test_hill_neimark_sacker_within_one_step_of_monodromy(system, reference, method, stride):
    br = continuation(system, *RANGE, stability_method=method, stability_stride=stride,
                      **OPTS)
    assert np.array_equal(br.parameter, reference.parameter)  # the same branch points
    if method == "hill":
        assert br.stats["stability_monodromy"] == 0  # Hill answered everywhere
    assert _steps_apart(br, reference) <= 1.0


def _pair_angle(mu):
    """|theta| of the complex pair of largest modulus."""
    mu = np.asarray(mu)
    c = mu[np.abs(mu.imag) > 1e-6]
    return float(abs(np.angle(c[np.argmax(np.abs(c))])))


def test_crossing_angle_within_the_truncation_error(system, reference):
    wrong = NonlinearSystem(system.M, system.C, system.K, system.W, [_mean_coefficient_law()],
                            forcing=system.forcing)
    for b in _ns(reference):
        for i in (b.index, b.index + 1):
            sol = reference.solutions[i]
            th_h = _pair_angle(hbm_multipliers(system, sol, fallback=False).multipliers)
            th_2h = _pair_angle(stab.hill_multipliers(system, sol, 2 * H)[0])
            th_m = _pair_angle(stab.orbit_multipliers(system, sol, 4000))
            th_m1 = _pair_angle(stab.orbit_multipliers(system, sol, 1000))
            lim = 2 * abs(th_h - th_2h) + 2 * abs(th_m - th_m1) + 1e-9
            assert abs(th_h - th_m) <= lim, (i, th_h, th_m, lim)
            # negative control: the linearization without its time variation misses it
            th_w = _pair_angle(hbm_multipliers(wrong, sol).multipliers)
            assert abs(th_w - th_m) > 1e3 * lim, (i, th_w, th_m, lim)


def _mean_coefficient_law():
    """The cubic law with its linearization ``dg/du = 3 u^2`` replaced by its mean over the
    samples of the orbit's period (the time variation left out)."""
    def jac(tau, u, du):
        a = 3.0 * np.asarray(u, float) ** 2
        return np.full_like(a, a.mean()), 0.0

    return CallableLaw(lambda tau, u, du: np.asarray(u) ** 3, jac)


def _mean_coefficient_route(system, hb, method, tol, steps):
    """The Hill route (monodromy fallback) of the linearization without its time variation
    (negative control: the orbits untouched)."""
    wrong = NonlinearSystem(system.M, system.C, system.K, system.W, [_mean_coefficient_law()],
                            forcing=system.forcing)

    def route(sol):
        r = stab.hbm_multipliers(wrong, sol, tol=tol, monodromy_steps=steps)
        return r.multipliers, r.route

    return route


def test_control_constant_linearization_loses_the_points(system, reference, monkeypatch):
    cont = sys.modules["floquet.nonlinear.continuation"]
    monkeypatch.setattr(cont, "_multiplier_route", _mean_coefficient_route)
    wrong = continuation(system, *RANGE, stability_stride=1, **OPTS)
    assert _steps_apart(wrong, reference) > 1.0
