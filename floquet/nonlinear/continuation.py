"""Pseudo-arclength continuation of harmonic-balance orbits over a parameter.

Parameters: ``"omega"`` (the excitation fundamental, rad/s: speed) or ``"force_scale"``
(the forcing factor ``s``: load).  Unknowns ``y = [U / L, p / p_ref]`` (L the length scale of
the first point, p_ref the range); predictor along the tangent, corrector by Newton on
``[R(U, p); t . (y - y_pred)] = 0`` with the analytic Jacobian in U.  Step control by the
corrector's iteration count and the angle between successive tangents; a corrector that fails
halves the step down to ``min_step``, and then the continuation stops with
``success = False`` and a message naming the parameter value and the reason: never a silent
gap.  Folds (sign change of ``dp/ds``) are located on the cubic Hermite interpolant.  With
``stability=True`` the points get their Floquet multipliers (by default Hill's method on the
HBM Jacobian, :func:`~floquet.nonlinear.stability.hbm_multipliers`, with the monodromy
:func:`~floquet.nonlinear.stability.orbit_multipliers` as reference and fallback) at every
8th point, both ends and wherever the bisection of
:func:`~floquet.nonlinear.adaptive.adaptive_multipliers` needs them (the others' stability
inferred, ``Branch.stability_source``); changes of the number of multipliers outside the
unit circle between computed neighbours are bifurcations, classified and located by
interpolation of ``|mu_crit| - 1``.

:func:`switch_period_doubling` starts the branch of period ``2 m`` at a period-doubling
point (the null vector of the ``2 m`` Jacobian in the new sub-harmonics).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from floquet.nonlinear.adaptive import (
    adaptive_multipliers,
    crossing_multiplier,
    refine_crossing,
    unstable_count,
)
from floquet.nonlinear.hbm import HarmonicBalance, HBMSolution
from floquet.nonlinear.stability import (
    SMALL_STATE_HILL_ROWS,
    classify,
    hbm_multipliers,
    orbit_multipliers,
)
from floquet.nonlinear.system import NonlinearSystem
from floquet.resultstyle import ResultFields

__all__ = ["Bifurcation", "Branch", "continuation", "subharmonic_fraction",
           "switch_period_doubling"]

PARAMETERS = ("omega", "force_scale")
CORNER_STEP = 1e-4  # a turn of the tangent that persists below this arclength step is a corner
TURN_DEG = 20.0  # step control: target turn of the tangent per step (rejected at 26 deg)


@dataclass(frozen=True)
class Bifurcation:
    """A bifurcation or fold on a branch.

    ``type``: ``"fold"``, ``"period_doubling"`` or ``"neimark_sacker"``; ``parameter`` its
    located value; ``index`` the branch point after which it lies; ``multiplier`` the
    critical multiplier at the point after it.  For a fold ``turn`` is ``"max"`` when the
    parameter increased before it (a jump when the parameter is swept up) or ``"min"``
    (swept down).
    """

    type: str
    parameter: float
    index: int
    multiplier: complex
    detected_by: str
    turn: str = ""


@dataclass(frozen=True, eq=False, repr=False)
class Branch(ResultFields):
    """A continued branch of periodic orbits.

    Attributes
    ----------
    parameter_name : str
    parameter : (n_p,) array
    solutions : list of HBMSolution
    stable : (n_p,) bool array (all False-or-True only if stability was computed, else None)
    multipliers : list of arrays (by descending modulus) or None
    bifurcations : list of Bifurcation
    success : bool
        The whole requested range was covered with converged points whose harmonic
        truncation meets ``harmonic_tol``.
    message : str
    truncation_ok : (n_p,) bool array
    stability_source : (n_p,) str array or None
        ``"computed"`` (multipliers at the point) or ``"inferred"`` (stability of the
        computed ends of an interval proved free of crossings; NaN multipliers).
    """

    parameter_name: str
    parameter: np.ndarray
    solutions: list
    stable: np.ndarray | None
    multipliers: list | None
    bifurcations: list
    success: bool
    message: str
    truncation_ok: np.ndarray
    period_multiple: int = 1
    harmonics: int = 0
    arclength: np.ndarray = field(default=None, repr=False)
    stats: dict = field(default_factory=dict, repr=False)
    stability_source: np.ndarray | None = field(default=None, repr=False)

    UNITS = {"stable": "-", "stability_source": "-", "truncation_ok": "-",
             "period_multiple": "-", "harmonics": "-", "arclength": "-"}
    DESCRIPTIONS = {"parameter": "continuation parameter (unit of parameter_name)",
                    "arclength": "scaled arclength of the points"}

    def _summary(self) -> str:
        p = np.asarray(self.parameter, float)
        span = f" {p[0]:.4g}..{p[-1]:.4g}" if p.size else ""
        return (f"{len(self)} points, {self.parameter_name}{span}, H={self.harmonics}, "
                f"{len(self.folds)} folds, {len(self.bifurcations)} bifurcations")

    def __len__(self) -> int:
        return len(self.solutions)

    @property
    def rms(self) -> np.ndarray:
        return np.array([s.rms for s in self.solutions])

    @property
    def folds(self) -> list:
        return [b for b in self.bifurcations if b.type == "fold"]

    def metric(self, name: str = "rms") -> np.ndarray:
        if name == "rms":
            return self.rms
        if name == "peak_to_peak":
            return np.array([s.peak_to_peak() for s in self.solutions])
        if name == "contact_loss_fraction":
            return np.array([s.contact_loss_fraction() for s in self.solutions])
        raise ValueError(f"metric = {name!r}: expected rms, peak_to_peak or contact_loss_fraction")


class _Problem:
    """R(y) and its Jacobian in the scaled variables y = [U/L, p/p_ref]."""

    def __init__(self, hb: HarmonicBalance, name: str, fixed: float, L, p_ref: float):
        self.hb, self.name, self.fixed, self.p_ref = hb, name, fixed, p_ref
        self.L = np.broadcast_to(np.asarray(L, float), (hb.S * hb.ng,)).copy()

    def params(self, p):
        return (p, self.fixed) if self.name == "omega" else (self.fixed, p)

    def split(self, y):
        return y[:-1] * self.L, y[-1] * self.p_ref

    def R(self, y):
        U, p = self.split(y)
        w, s = self.params(p)
        return self.hb.residual(U, w, s) / self.L

    def J(self, y):
        U, p = self.split(y)
        w, s = self.params(p)
        JU = self.hb.jacobian(U, w, switch_terms=True)
        if self.name == "omega":
            Jp = self.hb.d_omega(U, w, s)
        else:
            Jp = self.hb.d_scale(U, w)
        return np.column_stack([JU * self.L[None, :] / self.L[:, None],
                                Jp * self.p_ref / self.L])

    def RJ(self, y):
        """``(R(y), J(y))`` from one evaluation of the nonlinear force."""
        U, p = self.split(y)
        w, s = self.params(p)
        R, JU, Jw = self.hb.evaluate(U, w, s)
        Jp = Jw if self.name == "omega" else self.hb.d_scale(U, w)
        return R / self.L, np.column_stack([JU * self.L[None, :] / self.L[:, None],
                                            Jp * self.p_ref / self.L])


def _scales(hb: HarmonicBalance, U0, L: float):
    """Unknown scales: ``L`` for the means, the RMS of the first orbit's fluctuation (at
    least 1e-3 L) for the harmonics, so steps resolve the fluctuation, not just the mean."""
    Ug = np.asarray(U0).reshape(hb.S, hb.ng)
    ac = np.sqrt(2 * np.sum(Ug[1:] ** 2, axis=0))
    sc = np.empty((hb.S, hb.ng))
    sc[0] = L
    sc[1:] = np.maximum(ac, 1e-3 * L)[None, :]
    return sc.reshape(-1)


def _tangent(J, t_prev):
    A = np.vstack([J, t_prev])
    rhs = np.zeros(A.shape[0])
    rhs[-1] = 1.0
    t = np.linalg.solve(A, rhs)
    t /= np.linalg.norm(t)
    return t if t @ t_prev >= 0 else -t


def _hermite_fold(p0, p1, dp0, dp1, h):
    """Extremum of the cubic Hermite p(s) on [0, h] with slopes dp0, dp1 of opposite sign."""
    # p(s) = p0 + dp0 s + c2 s^2 + c3 s^3
    c2 = (3 * (p1 - p0) / h - 2 * dp0 - dp1) / h
    c3 = (dp0 + dp1 - 2 * (p1 - p0) / h) / h**2
    roots = np.roots([3 * c3, 2 * c2, dp0]) if abs(c3) > 0 else np.array([-dp0 / (2 * c2)])
    roots = [r.real for r in np.atleast_1d(roots)
             if abs(r.imag) < 1e-12 and -1e-9 <= r.real <= h * (1 + 1e-9)]
    if not roots:
        s = h * dp0 / (dp0 - dp1)
    else:
        s = roots[0]
    return p0 + dp0 * s + c2 * s**2 + c3 * s**3


_unstable_signature = unstable_count
_crossing_multiplier = crossing_multiplier


def continuation(system: NonlinearSystem, start: float, stop: float, *,
                 parameter: str = "omega", omega: float | None = None,
                 force_scale: float = 1.0, harmonics: int = 10, period_multiple: int = 1,
                 n_samples: int | None = None, step: float | None = None,
                 max_step: float | None = None, min_step: float | None = None,
                 max_points: int = 2000, tol: float = 1e-9, harmonic_tol: float = 1e-3,
                 stability: bool = True, monodromy_steps: int | None = None,
                 stability_method: str = "hill", stability_tol: float = 1e-3,
                 stability_stride: int = 8, stability_safety: float = 3.0,
                 initial: HBMSolution | None = None, max_iter: int = 8,
                 scales=None, bounds=None, max_parameter_step: float | None = None,
                 predictor: str = "quadratic", orientation=None, callback=None) -> Branch:
    """Continue periodic orbits from ``parameter = start`` to ``stop``.

    Parameters
    ----------
    system : NonlinearSystem
    start, stop : float
        Parameter range (omega in rad/s, or the force scale); both > 0 for omega.
    parameter : {"omega", "force_scale"}
    omega, force_scale : float
        The value of the other parameter (``omega`` required for ``"force_scale"``).
    harmonics, period_multiple, n_samples
        Harmonic-balance discretization (:class:`~floquet.nonlinear.hbm.HarmonicBalance`).
    step, max_step, min_step : float, optional
        Arclength steps in the scaled variables (defaults 0.01, 0.2, 1e-6).
    tol : float
        Corrector tolerance on ``|R|/L``.
    harmonic_tol : float
        Truncation indicator limit; points above it are flagged (``truncation_ok``) and the
        branch's ``success`` is False with a message.
    stability : bool
        Multipliers, stability and bifurcations along the branch.
    stability_stride, stability_safety
        Multipliers at every ``stability_stride``-th point, both ends and, by bisection,
        wherever the classification changes or the bound with factor ``stability_safety``
        does not prove that no multiplier crosses the unit circle in between
        (:func:`~floquet.nonlinear.adaptive.adaptive_multipliers`); the other points'
        stability is inferred (``Branch.stability_source``, NaN multipliers).
        ``stability_stride=1``: every point computed.
    stability_method : {"hill", "monodromy", "auto"}
        ``"hill"`` (default): Hill's method on the HBM Jacobian with the monodromy as the
        fallback where its selection or convergence in H is not determined
        (:func:`~floquet.nonlinear.stability.hbm_multipliers`); ``"monodromy"``: the Magnus
        monodromy (the reference); ``"auto"``: ``"hill"``, except at orbits with contact
        loss of a small state whose Hill matrix has more than
        :data:`~floquet.nonlinear.stability.SMALL_STATE_HILL_ROWS` rows, where the
        monodromy is cheaper (and more accurate) and answers directly.  ``stats`` counts
        the points of each route (``stability_hill``, ``stability_monodromy``) and the time
        spent (``stability_s``).
    stability_tol : float
        Error estimate accepted from the Hill route's convergence in H (absolute, on the
        multipliers); above it the monodromy answers.
    initial : HBMSolution, optional
        A converged orbit at ``start`` (else solved from the linear response).
    max_parameter_step : float, optional
        Largest parameter increment per step (resolves the curve at least that finely).
    bounds : (float, float), optional
        The continuation stops when the parameter leaves them (default the range
        ``start..stop``); a branch that turns back may leave through the start side.
    predictor : {"quadratic", "tangent"}
        Predictor: along the tangent, or (default) along the tangent plus the curvature
        estimated from the last turn of the tangent (fewer corrector iterations).
    orientation : (S n_g,) array, optional
        Orient the first tangent along this direction of the unknowns (default: towards
        ``stop``); the branch then runs until it leaves ``bounds``.
    scales : (S n_g,) array, optional
        Scales of the unknowns (default: the length scale for the means, the RMS of the
        first orbit's fluctuation for the harmonics).

    Returns
    -------
    Branch
    """
    fixed = _checked_range(parameter, start, stop, omega, force_scale, predictor)
    if stability_method not in ("hill", "monodromy", "auto"):
        raise ValueError(f"stability_method = {stability_method!r}: expected 'hill', "
                         "'monodromy' or 'auto'")
    direction = 1.0 if stop > start else -1.0
    hb = HarmonicBalance(system, harmonics, period_multiple, n_samples)
    w0, s0 = (start, fixed) if parameter == "omega" else (fixed, start)
    if initial is not None:
        U0 = hb.embed(initial.coefficients, initial.harmonics, initial.period_multiple)
    else:
        U0 = hb.initial_guess(w0, s0)
    L = hb.length_scale(w0, s0)
    U0, ok, it, r = hb.newton(U0, w0, s0, tol, 40, L)
    p_ref = abs(stop - start)
    prob = _Problem(hb, parameter, fixed, _scales(hb, U0, L) if scales is None else scales,
                    p_ref)
    if not ok:
        msg = (f"no converged orbit at the start {parameter} = {start:.6g} "
               f"(|R|/L = {r:.2e} after {it} Newton iterations)")
        return Branch(parameter, np.array([]), [], None, None, [], False, msg,
                      np.array([], bool), period_multiple, harmonics, np.array([]))
    lo, hi = (min(start, stop), max(start, stop)) if bounds is None else \
        (min(bounds), max(bounds))
    if stability:  # checked before the march (the multipliers are computed after it)
        adaptive_multipliers(0, [], None, stride=stability_stride, safety=stability_safety)
    run = _Continuation(
        system, hb, prob, step=0.01 if step is None else step,
        max_step=0.2 if max_step is None else max_step,
        min_step=1e-6 if min_step is None else min_step, max_points=max_points, tol=tol,
        harmonic_tol=harmonic_tol, stability=stability, monodromy_steps=monodromy_steps,
        max_iter=max_iter, bounds=(lo, hi), max_parameter_step=max_parameter_step,
        predictor=predictor, callback=callback, adaptive=(stability_stride, stability_safety),
        multipliers=_multiplier_route(system, hb, stability_method, stability_tol,
                                      monodromy_steps))
    y = np.concatenate([U0 / prob.L, [start / p_ref]])
    t = _tangent(prob.J(y), np.concatenate([np.zeros(y.size - 1), [direction]]))
    if orientation is not None:
        o = np.asarray(orientation, float).reshape(-1) / prob.L
        if t[:-1] @ o < 0:
            t = -t
    run.march(y, t)
    return run.branch(harmonics, period_multiple)


def _checked_range(parameter, start, stop, omega, force_scale, predictor) -> float:
    """The arguments of :func:`continuation` checked; returns the fixed parameter's value."""
    if predictor not in ("quadratic", "tangent"):
        raise ValueError(f"predictor = {predictor!r}: expected 'quadratic' or 'tangent'")
    if parameter not in PARAMETERS:
        raise ValueError(f"parameter = {parameter!r}: expected one of {', '.join(PARAMETERS)}")
    for nm, v in (("start", start), ("stop", stop)):
        if not np.isfinite(v):
            raise ValueError(f"{nm} = {v!r}: expected a finite number")
    if parameter == "omega":
        if start <= 0 or stop <= 0:
            raise ValueError(f"omega range {start:g}..{stop:g} rad/s: expected both > 0 "
                             "(a range through zero has no periodic orbit at omega = 0)")
        fixed = force_scale
    else:
        if omega is None or not omega > 0:
            raise ValueError(f"omega = {omega!r}: required (> 0) for parameter = 'force_scale'")
        fixed = omega
    if start == stop:
        raise ValueError(f"start = stop = {start:g}: expected a range")
    return fixed


class _Continuation:
    """The march of :func:`continuation` along a branch: the points, their multipliers, the
    folds, bifurcations and corners found, the step control and the final message."""

    def __init__(self, system, hb, prob, *, step, max_step, min_step, max_points, tol,
                 harmonic_tol, stability, monodromy_steps, max_iter, bounds,
                 max_parameter_step, predictor, callback, multipliers, adaptive=(1, 2.0)):
        self.system, self.hb, self.prob = system, hb, prob
        self.adaptive, self.source = adaptive, None
        self.multipliers = multipliers
        self.step, self.max_step, self.min_step = step, max_step, min_step
        self.max_points, self.tol, self.harmonic_tol = max_points, tol, harmonic_tol
        self.stability, self.monodromy_steps = stability, monodromy_steps
        self.max_iter, self.bounds = max_iter, bounds
        self.max_parameter_step, self.predictor, self.callback = (max_parameter_step,
                                                                  predictor, callback)
        self.sols, self.params, self.mults, self.stab, self.trunc_ok, self.arc = (
            [], [], [], [], [], [])
        self.stats = {"corrector_iterations": 0, "rejected_angle": 0, "rejected_newton": 0,
                      "stability_hill": 0, "stability_monodromy": 0, "stability_inferred": 0,
                      "stability_s": 0.0}
        self.corners = []
        self.bifs: list[Bifurcation] = []
        self.success, self.stop_msg, self.end_msg = True, "", ""

    def record(self, y, s_arc, r=None):
        """Store the converged point ``y`` at arclength ``s_arc`` (residual ``r``)."""
        prob = self.prob
        U, p = prob.split(y)
        w, s = prob.params(p)
        r = float(np.linalg.norm(prob.R(y), np.inf)) if r is None else float(r)
        sol = self.hb.solution(U, w, s, True, 0, r)
        self.sols.append(sol)
        self.params.append(p)
        self.arc.append(s_arc)
        self.trunc_ok.append(sol.truncation_error <= self.harmonic_tol)
        if self.callback is not None:
            self.callback(sol)

    def march(self, y, t):
        """Points from the converged ``y`` with tangent ``t`` until the parameter leaves the
        bounds, ``max_points`` is reached or the step falls below ``min_step``."""
        name = self.prob.name
        self.record(y, 0.0)
        h, s_arc = self.step, 0.0
        curv = None
        while True:
            if len(self.sols) >= self.max_points:
                self.success = False
                self.stop_msg = (f"max_points = {self.max_points} reached at {name} = "
                                 f"{self.params[-1]:.6g}")
                break
            found = self._step(y, t, h, curv)
            if found is None:
                break
            yc, tn, Rv, k, h = found
            self._fold(y, yc, t, tn, h)
            cos_turn = float(np.clip(tn @ t, -1.0, 1.0))
            curv = (tn - t) / h if self.predictor == "quadratic" else None
            y, t = yc, tn
            s_arc += h
            self.record(y, s_arc, np.linalg.norm(Rv, np.inf))
            h = self._next_step(h, k + 1, cos_turn)
            if self._left_bounds():
                break
        if self.stability:
            self._stability()

    def _point_multipliers(self, i):
        tic = time.perf_counter()
        mu, route = self.multipliers(self.sols[i])
        self.stats["stability_s"] += time.perf_counter() - tic
        self.stats["stability_" + route] += 1
        return mu

    def _stability(self):
        """Multipliers along the branch (adaptive), then the bifurcations between
        neighbours whose count outside the unit circle differs."""
        stride, safety = self.adaptive
        self.mults, self.source, stab = adaptive_multipliers(
            len(self.sols), self.arc, self._point_multipliers, stride=stride, safety=safety)
        self.stab = list(stab)
        self.stats["stability_inferred"] = int(np.sum(self.source == "inferred"))
        for i in range(len(self.sols) - 1):
            self._multiplier_crossing(i)

    def _step(self, y, t, h, curv):
        """One accepted step, halving ``h`` after each rejected corrector: ``(y, tangent,
        residual, last iteration index, h)``, or None (stop message set) below
        ``min_step``."""
        while True:
            if self.max_parameter_step and t[-1] != 0:
                h = min(h, self.max_parameter_step / (abs(t[-1]) * self.prob.p_ref))
            conv, yc, Rv, tn, k, reason = self._correct(y, t, h, curv)
            self.stats["corrector_iterations"] += k + 1
            if conv:
                return yc, tn, Rv, k, h
            self.stats["rejected_" + ("angle" if reason.startswith("tangent")
                                      else "newton")] += 1
            h *= 0.5
            if h < self.min_step:
                self.success = False
                self.stop_msg = (f"continuation stopped at {self.prob.name} = "
                                 f"{self.params[-1]:.6g}: {reason} down to the minimum step "
                                 f"{self.min_step:g}")
                return None

    def _correct(self, y, t, h, curv):
        """Predictor and Newton corrector of one step of length ``h``: ``(converged, y,
        residual, tangent, last iteration index, reason of a rejection)``."""
        prob, tol, max_iter = self.prob, self.tol, self.max_iter
        yp = y + h * t
        if curv is not None:  # second-order predictor along the last turn of the tangent
            yp = yp + 0.5 * h * h * curv
        yc = yp.copy()
        conv = False
        Rv, Jc = prob.RJ(yc)
        for k in range(max_iter):  # noqa: B007 (k counts the iterations after)
            res = np.concatenate([Rv, [t @ (yc - yp)]])
            dy = np.linalg.solve(np.vstack([Jc, t]), -res)
            yc = yc + dy
            small = np.linalg.norm(dy, np.inf) < 1e2 * tol
            # the Jacobian at the new iterate is needed for the next step or, once
            # converged, for the tangent (exact at the accepted point)
            Rv, Jc = prob.RJ(yc)
            if small and np.linalg.norm(Rv, np.inf) < tol:
                conv = True
                break
        reason, tn = "", None
        if conv:
            tn = _tangent(Jc, t)
            if tn @ t < 0.9:
                ang = math.degrees(math.acos(max(-1.0, min(1.0, float(tn @ t)))))
                if h <= CORNER_STEP:
                    # the turn persists down to a tiny step: a corner of the branch
                    # (a non-smooth system: grazing contact), accepted and noted
                    self.corners.append((float(yc[-1] * prob.p_ref), ang))
                else:
                    conv, reason = False, f"tangent turned by {ang:.0f} deg"
        else:
            rn = np.linalg.norm(Rv, np.inf)
            reason = (f"corrector did not converge in {max_iter} iterations "
                      f"(|R|/L = {rn:.1e})")
        return conv, yc, Rv, tn, k, reason

    def _fold(self, y, yc, t, tn, h):
        """A fold between ``y`` and ``yc``: sign change of dp/ds."""
        if np.sign(tn[-1]) != np.sign(t[-1]) and min(abs(t[-1]), abs(tn[-1])) > 1e-9:
            pf = _hermite_fold(y[-1], yc[-1], t[-1], tn[-1], h) * self.prob.p_ref
            self.bifs.append(Bifurcation("fold", float(pf), len(self.sols) - 1, complex(1.0),
                                         "tangent", "max" if t[-1] > 0 else "min"))

    def _multiplier_crossing(self, i):
        """A bifurcation between points ``i`` and ``i + 1``: a change of the number of
        multipliers outside the unit circle, classified and located."""
        mults, sols, params, bifs = self.mults, self.sols, self.params, self.bifs
        if "inferred" in (self.source[i], self.source[i + 1]) or \
                _unstable_signature(mults[i]) == _unstable_signature(mults[i + 1]):
            return  # (an inferred point has the count of the computed ends of its interval)
        m0, m1 = mults[i], mults[i + 1]
        cross = _crossing_multiplier(m0, m1)
        if cross is None or abs(abs(cross) - abs(m0[0])) < 1e-12 or \
                abs(abs(cross) - abs(m1[0])) < 1e-12:
            # the largest multiplier crossed: located by regula falsi, unless it is a real
            # multiplier through +1 next to a fold the tangent located (the entry would be
            # merged into that fold: the regula falsi's solves would be thrown away)
            out = m1[0] if abs(m1[0]) > 1 else m0[0]
            if abs(np.angle(out)) < 1e-6 and any(
                    b.type == "fold" and b.detected_by == "tangent" and abs(b.index - i) <= 3
                    for b in bifs):
                return
            # located by regula falsi
            tic = time.perf_counter()
            pb, crit = refine_crossing(self.hb, self.prob, sols[i], sols[i + 1], m0, m1,
                                        self.multipliers, self.tol)
            self.stats["stability_s"] += time.perf_counter() - tic
        else:
            # another one crossed (the largest stays outside): classified by it,
            # located halfway
            pb, crit = 0.5 * (params[i] + params[i + 1]), cross
        kind = classify(crit)
        if kind == "fold" and any(b.type == "fold" and b.index == i for b in bifs):
            return  # already located by the tangent
        bifs.append(Bifurcation(kind, float(pb), i, complex(crit), "multipliers"))

    def _next_step(self, h, k_used, cos_turn):
        """Step control by the corrector's iteration count and the turn of the tangent."""
        f_iter = 1.5 if k_used <= 3 else (0.7 if k_used >= 6 else 1.0)
        # the turn of the tangent over the step (rejected beyond 26 deg) aimed at TURN_DEG
        turn = math.degrees(math.acos(cos_turn))
        f_turn = min(2.0, max(0.5, TURN_DEG / turn)) if turn > 0 else 2.0
        return min(max(h * min(f_iter, f_turn), self.min_step), self.max_step)

    def _left_bounds(self) -> bool:
        lo, hi = self.bounds
        p_now = self.params[-1]
        if p_now > hi or p_now < lo:
            side = "upper" if p_now > hi else "lower"
            self.end_msg = (f"left the range through its {side} end ({self.prob.name} = "
                            f"{p_now:.6g}) after {len(self.sols)} points")
            return True
        return False

    def branch(self, harmonics: int, period_multiple: int) -> Branch:
        """The :class:`Branch` of the points found, with its success and message."""
        name, stats, corners = self.prob.name, self.stats, self.corners
        bifs = _merge_folds(self.bifs)
        par = np.array(self.params)
        success = self.success
        messages = []
        # keep the first point past the end too (it closes the curve), but say so
        tok = np.array(self.trunc_ok, bool)
        if not np.all(tok):
            bad = par[~tok]
            success = False
            messages.append(f"harmonic count H = {harmonics} too small for harmonic_tol = "
                            f"{self.harmonic_tol:g} at {int((~tok).sum())} point(s), "
                            f"{name} = {bad.min():.6g}..{bad.max():.6g}")
        if corners:
            stats["corners"] = corners
            messages.append(f"{len(corners)} corner(s) of the branch (the tangent turned by "
                            f"{max(a for _, a in corners):.0f} deg or less over an arclength "
                            f"<= {CORNER_STEP:g}) at {name} = "
                            + ", ".join(f"{p:.6g}" for p, _ in corners[:3]))
        if self.stop_msg:
            messages.insert(0, self.stop_msg)
        if not messages:
            messages.append(self.end_msg or f"{len(self.sols)} points")
        stability = self.stability
        return Branch(name, par, self.sols, np.array(self.stab) if stability else None,
                      self.mults if stability else None, bifs, success, "; ".join(messages),
                      tok, period_multiple, harmonics, np.array(self.arc), stats,
                      self.source if stability else None)


def _multiplier_route(system, hb, method: str, tol: float, steps):
    """``sol -> (multipliers by descending modulus, route name)`` of the chosen method."""
    if method == "monodromy":
        return lambda sol: (orbit_multipliers(system, sol, steps), "monodromy")

    rows = SMALL_STATE_HILL_ROWS if method == "auto" else None

    def by_hill(sol):
        r = hbm_multipliers(system, sol, hb, tol=tol, monodromy_steps=steps,
                            small_state_rows=rows)
        return r.multipliers, r.route

    return by_hill


def _merge_folds(bifs):
    """One entry per fold: a multiplier-detected fold within one point of a tangent-detected
    one (three points or 0.1 % of the parameter) is the same fold (the tangent's location
    is kept)."""
    tangent = [b for b in bifs if b.type == "fold" and b.detected_by == "tangent"]
    out = []
    for b in bifs:
        if b.type == "fold" and b.detected_by == "multipliers" and any(
                abs(b.index - t.index) <= 3 or abs(b.parameter - t.parameter)
                <= 1e-3 * abs(t.parameter) for t in tangent):
            continue
        out.append(b)
    return sorted(out, key=lambda b: b.index)


def subharmonic_fraction(sol: HBMSolution, base_multiple: int = 1) -> float:
    """RMS of the harmonics of ``sol`` that a period ``base_multiple 2 pi / omega`` orbit
    cannot have (the odd ones of a doubled orbit) over the RMS of its whole fluctuation
    (all elements together): 0 for an orbit of the base period, > 0 for a genuine
    ``sol.period_multiple`` orbit."""
    r = sol.period_multiple // base_multiple
    c = np.asarray(sol.coefficients)
    k = np.concatenate([[0], np.repeat(np.arange(1, (c.shape[0] - 1) // 2 + 1), 2)])
    new = (k % r) != 0
    tot = float(np.sum(c[1:] ** 2))
    return math.sqrt(float(np.sum(c[new] ** 2)) / tot) if tot > 0 else 0.0


def _truncated(br: Branch, n: int, note: str, success: bool) -> Branch:
    """The first ``n`` points of a branch, with a note."""
    return Branch(br.parameter_name, br.parameter[:n], br.solutions[:n],
                  None if br.stable is None else br.stable[:n],
                  None if br.multipliers is None else br.multipliers[:n],
                  [b for b in br.bifurcations if b.index < n - 1], success,
                  f"{note}; {br.message}" if note else br.message, br.truncation_ok[:n],
                  br.period_multiple, br.harmonics,
                  None if br.arclength is None else br.arclength[:n], dict(br.stats),
                  None if br.stability_source is None else br.stability_source[:n])


def _switch_point(prob, y_b, phi, target, iters=40, tol=1e-9):
    """Damped Newton (least squares, backtracking on the residual norm) on ``R = 0``,
    ``phi . (y - y_b) = target`` (parameter free)."""
    y = y_b.copy()
    y[:-1] += target * phi

    def bordered(Rv, y):
        return np.concatenate([Rv, [phi @ (y[:-1] - y_b[:-1]) - target]])

    Rv, Jm = prob.RJ(y)
    res = bordered(Rv, y)
    r = np.linalg.norm(res)
    for _ in range(iters):
        Jv = np.vstack([Jm, np.concatenate([phi, [0.0]])])
        dy = np.linalg.lstsq(Jv, -res, rcond=None)[0]
        lam = 1.0
        while True:
            yn = y + lam * dy
            rn_vec = bordered(prob.R(yn), yn) if np.all(np.isfinite(yn)) else None
            rn = np.inf if rn_vec is None else np.linalg.norm(rn_vec)
            if rn < r or lam < 1.0 / 64:
                break
            lam *= 0.5
        if not np.isfinite(rn):
            return None
        y = yn
        Rv, Jm = prob.RJ(y)
        res = bordered(Rv, y)
        r = np.linalg.norm(res)
        if np.linalg.norm(lam * dy, np.inf) < tol and np.linalg.norm(Rv, np.inf) < tol:
            return y
    return None


def switch_period_doubling(system: NonlinearSystem, branch: Branch, bifurcation: Bifurcation,
                           stop: float, *, amplitude: float = 2e-2, attempts=None,
                           **options) -> Branch:
    """Continue the period-doubled branch born at ``bifurcation`` of ``branch`` towards
    ``stop``.

    The orbit at the bifurcation (interpolated between the two bracketing points) is
    embedded in the harmonics of twice its period; the singular vector of the doubled
    Jacobian restricted to the new odd sub-harmonics with the smallest singular value is
    the critical direction.  A first point at ``amplitude`` (relative to the length scale)
    along it, the parameter free, is solved by Newton; it cannot be the old orbit (whose
    odd sub-harmonics vanish).  The branch is continued from there away from the old
    orbit (the first tangent oriented along the switch) with a first step of a fraction of
    the amplitude, and it must stay genuinely period-doubled: a continuation whose
    sub-harmonic content (:func:`subharmonic_fraction`) falls below a quarter of the first
    point's within its first three points has slid back through the bifurcation and is
    rejected; a later fall below 1e-6 means the branch has joined orbits of the old period
    (at another period doubling) and it is cut there, with a note.  Rejected tries are
    retried with the other sign and with the ``attempts`` (default amplitudes ``a, a/4,
    a/20, 3a, a`` with first steps of ``0.25, 0.25, 0.25, 0.25, 0.05`` of the amplitude:
    with contact loss Newton's basin around a supercritical 2T orbit can be small); if none
    works the returned branch is empty with ``success = False`` and a message listing the
    tries.  ``bounds`` (default: ``p0..stop`` widened by 5 %) end the branch.
    ``branch.stats["subharmonic_fraction"]`` of the result has the content per point.
    """
    if bifurcation.type != "period_doubling":
        raise ValueError(f"bifurcation.type = {bifurcation.type!r}: expected 'period_doubling'")
    name = branch.parameter_name
    i = bifurcation.index
    sa, sb = branch.solutions[i], branch.solutions[i + 1]
    pa, pb = branch.parameter[i], branch.parameter[i + 1]
    f = (bifurcation.parameter - pa) / (pb - pa) if pb != pa else 0.0
    m1 = sa.period_multiple
    m2 = 2 * m1
    H2 = options.pop("harmonics", 2 * sa.harmonics)
    hb = HarmonicBalance(system, H2, m2, options.get("n_samples"))
    Ua = hb.embed(sa.coefficients, sa.harmonics, sa.period_multiple)
    Ub = hb.embed(sb.coefficients, sb.harmonics, sb.period_multiple)
    U0 = (1 - f) * Ua + f * Ub
    p0 = float(bifurcation.parameter)
    fixed = sa.force_scale if name == "omega" else sa.omega
    w0, s0 = (p0, fixed) if name == "omega" else (fixed, p0)
    L = hb.length_scale(w0, s0)
    J = hb.jacobian(U0, w0, switch_terms=True)
    # the doubled orbit's new coefficients: odd harmonics of the doubled fundamental; at
    # the old orbit the Jacobian does not couple them to the even ones
    k_of_slot = np.repeat(np.concatenate([[0], np.repeat(np.arange(1, hb.H + 1), 2)]), hb.ng)
    odd = (k_of_slot % 2) == 1
    _, sv, Vt = np.linalg.svd(J[np.ix_(odd, odd)])
    phi = np.zeros(J.shape[0])
    phi[odd] = Vt[-1]
    p_ref = abs(stop - p0)
    sc = _scales(hb, U0, L)
    sc[odd] = L  # the new sub-harmonics grow to the size of the switch points
    prob = _Problem(hb, name, fixed, sc, p_ref)
    y_b = np.concatenate([U0 / prob.L, [p0 / p_ref]])
    phi = phi / prob.L
    phi /= np.linalg.norm(phi)
    bounds = options.pop("bounds", None) or (min(p0, stop) - 0.05 * p_ref,
                                             max(p0, stop) + 0.05 * p_ref)
    user_step = options.pop("step", None)
    attempts = attempts or ((amplitude, 0.25), (amplitude / 4, 0.25), (amplitude / 20, 0.25),
                            (3 * amplitude, 0.25), (amplitude, 0.05))
    log = []
    for amp, step_frac in attempts:
        for sgn in (1.0, -1.0):
            tag = f"amplitude {sgn * amp:+g}, first step {step_frac:g} of it"
            y1 = _switch_point(prob, y_b, phi, sgn * amp)
            if y1 is None:
                log.append(f"{tag}: no period-{m2} orbit converged")
                continue
            U1, p1 = prob.split(y1)
            w1, s1 = prob.params(p1)
            sol1 = hb.solution(U1, w1, s1, True, 0, 0.0)
            f1 = subharmonic_fraction(sol1, m1)
            b2 = continuation(system, p1, stop, parameter=name,
                              omega=None if name == "omega" else fixed,
                              force_scale=s1 if name == "omega" else 1.0,
                              harmonics=H2, period_multiple=m2, initial=sol1, scales=sc,
                              orientation=U1 - U0, bounds=bounds,
                              step=user_step or step_frac * amp, **options)
            fr = np.array([subharmonic_fraction(s, m1) for s in b2.solutions])
            if len(fr) < 2:
                log.append(f"{tag}: continuation failed ({b2.message})")
                continue
            head = fr[1:4]
            if np.any(head < 0.25 * f1):
                log.append(f"{tag}: slid back to the period-{m1} orbit (sub-harmonic content "
                           f"{head.min():.1e} after {f1:.1e})")
                continue
            low = np.flatnonzero(fr[4:] < 1e-6)
            if low.size:
                n = int(low[0]) + 4
                b2 = _truncated(b2, n, f"joined the period-{m1} orbits at {name} = "
                                f"{b2.parameter[n]:.6g} (cut there)", b2.success)
                fr = fr[:n]
            note = f"switched at {name} = {p0:.6g} with {tag}"
            if log:
                note += f" (after {len(log)} rejected tries: {'; '.join(log)})"
            out = _truncated(b2, len(b2), note, b2.success)
            out.stats["subharmonic_fraction"] = fr
            out.stats["switch_tries"] = len(log) + 1
            return out
    return Branch(name, np.array([]), [], None, None, [], False,
                  f"branch switching at {name} = {p0:.6g} failed: " + "; ".join(log),
                  np.array([], bool), m2, H2, np.array([]),
                  {"switch_tries": len(log)})

