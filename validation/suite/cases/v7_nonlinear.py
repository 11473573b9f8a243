"""V7: nonlinear backlash, continuation branches and their stability against time integration.

A single-DOF gear pair with backlash and time-varying mesh stiffness (nondimensional,
half backlash 1, natural frequency 1 at the mean stiffness)::

    u'' + c s(u) u' + (1 + eps cos(w t)) f(u) = F,   f, s of Eqs. 10-11 (lambda = 0)

* Primary mesh resonance (``w ~ 1``): the harmonic-balance branch continued over ``w``
  (:func:`floquet.nonlinear.continuation`) against brute-force time integration of the same
  equation (scipy ``odeint``, its own right-hand side, not the floquet law) swept slowly up
  and down.  The sweeps jump at the folds of the branch (the softening curve of contact
  loss), and between the jumps they follow the stable branches: the windowed RMS of the
  sweep on the lower branch (sweep up) and on the upper branch (sweep down) against the
  continued RMS at the window's frequency, within 1 %, away from the folds.
* Principal parametric resonance (``w ~ 2``): the T-periodic orbit is unstable between two
  period-doubling points (a multiplier through -1, located by the continuation); the
  period-2T branch switched onto at the upper one is stable inside the tongue, and time
  integration from the unstable T-orbit settles on it (RMS within 1 %, and period 2T: the
  response one excitation period later differs by the size of the orbit).  The switch is
  checked to land on a genuine 2T orbit (odd sub-harmonics >= 10 % of the RMS, not the
  T orbit again; :func:`floquet.nonlinear.switch_period_doubling` retries other
  amplitudes, signs and first steps and says so), and it is insensitive to round-off
  (tests/test_nonlinear_v7.py perturbs the model by 1e-12).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.integrate import odeint

from floquet.nonlinear import (
    BacklashLaw,
    HarmonicBalance,
    NonlinearSystem,
    continuation,
    harmonic_balance,
    orbit_multipliers,
    switch_period_doubling,
)
from validation.figures import pyplot, save
from validation.suite.cases.base import CaseResult, Check

TITLE = "V7 Nonlinear backlash: continuation branches and stability vs time integration"


@dataclass(frozen=True)
class GearPair:
    """Nondimensional gear pair: damping c (= 2 zeta), stiffness variation eps, load F,
    half backlash u_c, stiffness ratio lam, mean stiffness k."""

    c: float = 0.1
    eps: float = 0.2
    load: float = 0.1
    uc: float = 1.0
    lam: float = 0.0
    k: float = 1.0

    def system(self) -> NonlinearSystem:
        def kt(tau, k=self.k, e=self.eps):
            return k * (1 + e * np.cos(tau))

        law = BacklashLaw(kt, damping=self.c, half_backlash=self.uc, stiffness_ratio=self.lam,
                          mean=self.k)
        return NonlinearSystem([[1.0]], [[0.0]], [[0.0]], [[1.0]], [law],
                               forcing=np.array([self.load]))


PRIMARY = GearPair(c=0.1, eps=0.2, load=0.1)
PARAMETRIC = GearPair(c=0.04, eps=0.2, load=0.1)


def integrate(gp: GearPair, omega, duration: float, y0, n_out: int, rtol: float = 1e-9,
              phase: bool = False):
    """Brute-force time integration; ``omega`` a number or ``(w0, w1)`` for a linear sweep.

    Returns ``t`` (n_out,), ``u`` (n_out,), ``omega(t)`` (n_out,), and the final state
    ``[u, u', tau]``.  The right-hand side is written out here (independent of the law
    objects of :mod:`floquet.nonlinear`)."""
    w0, w1 = (float(omega), float(omega)) if np.isscalar(omega) else map(float, omega)
    uc, lam, c, k, e, F = gp.uc, gp.lam, gp.c, gp.k, gp.eps, gp.load
    D = float(duration)

    def rhs(y, t):
        u, v, tau = y
        if u > uc:
            f, s = u - (1 - lam) * uc, 1.0
        elif u < -uc:
            f, s = u + (1 - lam) * uc, 1.0
        else:
            f, s = lam * u, lam
        return [v, F - c * s * v - k * (1 + e * math.cos(tau)) * f, w0 + (w1 - w0) * t / D]

    t = np.linspace(0.0, D, n_out)
    y = odeint(rhs, list(y0), t, rtol=rtol, atol=1e-11, hmax=0.2, mxstep=10**7)
    out = (t, y[:, 0], w0 + (w1 - w0) * t / D, y[-1])
    return out + (y[:, 2],) if phase else out


def sweep(gp: GearPair, w0: float, w1: float, periods: int = 3000, window: int = 10,
          samples_per_period: int = 40) -> dict:
    """Slow linear sweep from the static state; windowed RMS of u - mean over ``window``
    excitation periods (at the mean frequency)."""
    wm = 0.5 * (w0 + w1)
    D = 2 * math.pi * periods / wm
    n = periods * samples_per_period
    t, u, w, _, tau = integrate(gp, (w0, w1), D, [gp.uc * (1 - gp.lam) + gp.load / gp.k, 0, 0],
                                n, phase=True)
    # consecutive windows of exactly ``window`` excitation periods (from the integrated
    # phase); RMS by the trapezoidal rule over the window
    edges = np.arange(0.0, tau[-1] - 2 * np.pi * window, 2 * np.pi * window)
    rms, wc = [], []
    for e0 in edges:
        tq = np.interp([e0, e0 + 2 * np.pi * window], tau, t)
        sel = (t >= tq[0]) & (t <= tq[1])
        ts = np.concatenate([[tq[0]], t[sel], [tq[1]]])
        us = np.interp(ts, t, u)
        m = np.trapezoid(us, ts) / (ts[-1] - ts[0])
        rms.append(math.sqrt(np.trapezoid((us - m) ** 2, ts) / (ts[-1] - ts[0])))
        wc.append(float(np.interp(0.5 * (tq[0] + tq[1]), t, w)))
    rms, wc = np.array(rms), np.array(wc)
    jumps = np.abs(np.diff(rms))
    j = int(np.argmax(jumps))
    return {"omega": wc, "rms": rms, "jump_omega": 0.5 * (wc[j] + wc[j + 1]),
            "jump_size": float(jumps[j]), "w0": w0, "w1": w1, "periods": periods}


SWEEP = (0.6, 1.4)  # the primary resonance, clear of the superharmonic one at w = 1/2


def primary_branch(gp: GearPair = PRIMARY, w0: float = SWEEP[0], w1: float = SWEEP[1]):
    return continuation(gp.system(), w0, w1, harmonics=12, harmonic_tol=1e-3, max_step=0.1)


def _stable_values(branch, w, system=None):
    """RMS of the stable segments of a branch at frequency w (all of them): the orbit
    re-solved at w (Newton from the interpolated bracketing orbits) when ``system`` is
    given, else interpolated linearly."""
    p, r, st = branch.parameter, branch.rms[:, 0], branch.stable
    out = []
    hb = None if system is None else HarmonicBalance(system, branch.harmonics,
                                                     branch.period_multiple)
    for i in range(len(p) - 1):
        if st[i] and st[i + 1] and (p[i] - w) * (p[i + 1] - w) <= 0 and p[i] != p[i + 1]:
            f = (w - p[i]) / (p[i + 1] - p[i])
            if hb is None:
                out.append(r[i] + f * (r[i + 1] - r[i]))
                continue
            U0 = ((1 - f) * branch.solutions[i].coefficients
                  + f * branch.solutions[i + 1].coefficients)
            U, ok, _, _ = hb.newton(U0.reshape(-1), w, 1.0, 1e-10, 20)
            if ok:
                out.append(float(np.sqrt(2 * np.sum(U.reshape(hb.S, -1)[1:] ** 2))))
    return out


def _subharmonic_at(branch, w):
    """Smallest sub-harmonic fraction of the stable points bracketing ``w`` (0 if none)."""
    fr = branch.stats.get("subharmonic_fraction")
    if fr is None or not len(branch):
        return 0.0
    p, st = branch.parameter, branch.stable
    vals = [min(fr[i], fr[i + 1]) for i in range(len(p) - 1)
            if st[i] and st[i + 1] and (p[i] - w) * (p[i + 1] - w) <= 0]
    return float(max(vals)) if vals else 0.0


def sweep_checks(branch, up: dict, down: dict, system=None, rms_tol: float = 0.01,
                 jump_tol: float = 0.015, fold_margin: float = 0.03,
                 settle: float = 0.08) -> list[Check]:
    """Jumps of the sweeps at the folds; windowed sweep RMS on the stable branches (away
    from the folds by ``fold_margin`` and from the sweep's start by ``settle`` of its range:
    the start-up transient)."""
    folds = branch.folds
    p = branch.parameter
    f_up = [b.parameter for b in folds if b.turn == "max"]
    f_down = [b.parameter for b in folds if b.turn == "min"]
    checks = []
    for name, sw, ref in (("jump_up", up, f_up), ("jump_down", down, f_down)):
        if not ref:
            checks.append(Check(name, False, "a fold to compare with",
                                {"folds": [b.parameter for b in folds]}))
            continue
        fw = min(ref, key=lambda x: abs(x - sw["jump_omega"]))
        err = abs(sw["jump_omega"] - fw) / fw
        checks.append(Check(name, bool(err <= jump_tol),
                            f"|jump frequency of the sweep - fold| / fold <= {jump_tol:g} "
                            "(the sweep passes the fold late by its finite rate)",
                            {"sweep_jump": sw["jump_omega"], "fold": fw, "rel_error": err}))
    all_folds = [b.parameter for b in folds]
    lo = min(all_folds) if all_folds else np.inf
    hi = max(all_folds) if all_folds else -np.inf
    for name, sw, region in (("rms_lower_branch_sweep_up", up, "lower"),
                             ("rms_upper_branch_sweep_down", down, "upper")):
        errs, ws = [], []
        for w, r in zip(sw["omega"], sw["rms"], strict=True):
            if any(abs(w - f) < fold_margin * f for f in all_folds):
                continue
            if w < min(p) or w > max(p):
                continue
            if abs(w - sw["w0"]) < settle * abs(sw["w1"] - sw["w0"]):
                continue
            vals = _stable_values(branch, w, system)
            if not vals:
                continue
            v = min(vals, key=lambda x: abs(x - r))
            errs.append(abs(r - v) / v)
            ws.append(w)
        errs, ws = np.array(errs), np.array(ws)
        inside = (ws > lo) & (ws < hi)
        worst = float(errs.max()) if errs.size else float("nan")
        ok = bool(errs.size and np.all(errs <= rms_tol) and inside.sum() >= 3)
        checks.append(Check(name, ok, f"|windowed sweep RMS - stable-branch RMS| / RMS <= "
                            f"{rms_tol:g} (away from the folds by {fold_margin:.0%}); "
                            f">= 3 windows inside the hysteresis region ({region} branch)",
                            {"max_rel_error": worst, "windows": int(errs.size),
                             "windows_in_hysteresis": int(inside.sum()),
                             "max_rel_error_in_hysteresis":
                                 float(errs[inside].max()) if inside.any() else float("nan")}))
    return checks


def parametric_checks(gp: GearPair = PARAMETRIC, w_test: float = 2.03, rms_tol: float = 0.01,
                      periods: int = 600):
    """Period doubling in the principal parametric resonance; returns (checks, data)."""
    sysm = gp.system()
    br = continuation(sysm, 1.7, 2.3, harmonics=12, max_step=0.1)
    pds = [b for b in br.bifurcations if b.type == "period_doubling"]
    checks = []
    data = {"branch": br, "pd": pds}
    ok_pd = len(pds) == 2 and all(abs(b.multiplier + 1) < 0.05 for b in pds)
    checks.append(Check("period_doubling_points", bool(ok_pd),
                        "two period-doubling points bound the tongue, critical multiplier "
                        "within 0.05 of -1 at the located points",
                        {"omega": [b.parameter for b in pds],
                         "multiplier": [[b.multiplier.real, b.multiplier.imag] for b in pds]}))
    if not ok_pd:
        return checks, data
    # the T-orbit at w_test: unstable through a multiplier near -1 (real, < -1)
    solT = harmonic_balance(sysm, w_test, 12)
    muT = orbit_multipliers(sysm, solT)
    crit = muT[0]
    checks.append(Check("T_orbit_unstable_multiplier_minus_one",
                        bool(abs(crit.imag) < 1e-9 and crit.real < -1),
                        "the T-periodic orbit inside the tongue has a real multiplier < -1",
                        {"omega": w_test, "multiplier": [crit.real, crit.imag]}))
    b2 = switch_period_doubling(sysm, br, max(pds, key=lambda b: b.parameter), 1.5,
                                harmonics=24, max_step=0.2, bounds=(1.5, 2.5))
    data["branch2"] = b2
    frac = _subharmonic_at(b2, w_test)
    checks.append(Check("period_2T_branch_switch",
                        bool(b2.success and len(b2) and frac >= 0.1),
                        "the branch switched onto at the upper period doubling converges and "
                        "is genuinely 2T: its odd sub-harmonics carry >= 10 % of the RMS at "
                        "the test frequency (not the T orbit again)",
                        {"success": bool(b2.success), "points": len(b2),
                         "subharmonic_fraction": frac, "message": b2.message,
                         "tries": int(b2.stats.get("switch_tries", 0))}))
    vals = _stable_values(b2, w_test)
    # brute force from the T-orbit with a small perturbation
    T = 2 * math.pi / w_test
    y0 = [float(solT.x([0.0])[0][0]) + 1e-3, float(solT.v([0.0])[0][0]), 0.0]
    n_per = 64
    t, u, _, _ = integrate(gp, w_test, periods * T, y0, periods * n_per + 1)
    tail = u[-40 * n_per:]  # the last 40 periods
    rms_ti = float(np.std(tail))
    lag = float(np.max(np.abs(tail[n_per:] - tail[:-n_per])))
    lag2 = float(np.max(np.abs(tail[2 * n_per:] - tail[:-2 * n_per])))
    data.update(t=t, u=u, rms_time=rms_ti, omega=w_test)
    if not vals:
        checks.append(Check("period_2T_orbit_vs_time_integration", False,
                            "a stable 2T orbit at the test frequency", {"omega": w_test}))
        return checks, data
    v = min(vals, key=lambda x: abs(x - rms_ti))
    err = abs(rms_ti - v) / v
    checks.append(Check("period_2T_orbit_vs_time_integration",
                        bool(err <= rms_tol and lag2 < 1e-3 * np.ptp(tail) and
                             lag > 0.05 * np.ptp(tail)),
                        f"time integration from the unstable T-orbit settles on the stable "
                        f"2T orbit: |RMS - RMS_2T| / RMS_2T <= {rms_tol:g}; 2T-periodic "
                        "(|u(t + 2T) - u(t)| < 1e-3 of the range), not T-periodic "
                        "(|u(t + T) - u(t)| > 5 % of the range)",
                        {"omega": w_test, "rms_time": rms_ti, "rms_2T": v, "rel_error": err,
                         "max_dev_T": lag, "max_dev_2T": lag2}))
    return checks, data


def run(gb=None, quick: bool = False, out: Path | None = None, progress=None) -> CaseResult:
    """Run V7.  ``gb`` (the suite's gearbox description) is not used: the case is the
    nondimensional gear pair above; ``quick`` runs the same (it is ~30 s either way)."""
    t0 = time.perf_counter()
    periods = 3000
    br = primary_branch()
    up = sweep(PRIMARY, SWEEP[0], SWEEP[1], periods)
    down = sweep(PRIMARY, SWEEP[1], SWEEP[0], periods)
    checks = sweep_checks(br, up, down, PRIMARY.system())
    pchecks, pdata = parametric_checks()
    checks += pchecks
    figs = []
    if out is not None:
        figs.append(_figure(Path(out), br, up, down, pdata))
        checks = [Check(c.name, c.passed, c.criterion, c.values, tuple(figs)) for c in checks]
    rows = [[f"{b.type}", f"{b.parameter:.5f}"] for b in br.bifurcations]
    rows += [[f"{b.type} (parametric)", f"{b.parameter:.5f}"] for b in pdata["pd"]]
    return CaseResult("V7", TITLE, tuple(checks), tuple(figs),
                      notes=__doc__.split("\n", 1)[1].strip(),
                      tables=(("Folds and bifurcations (nondimensional frequency)",
                               ["type", "omega"], rows),),
                      wall_time_s=time.perf_counter() - t0)


def _figure(out: Path, br, up, down, pdata) -> str:
    plt = pyplot()
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    for b in (br,):
        r, st = b.rms[:, 0], b.stable
        ax[0].plot(b.parameter, r, "-", color="0.7", lw=0.6,
                   label="continued branch (change of stability between points)")
        ax[0].plot(b.parameter, np.where(st, r, np.nan), "k-", lw=1.5, label="HBM stable")
        ax[0].plot(b.parameter, np.where(~st, r, np.nan), "k--", lw=1.0, label="HBM unstable")
    ax[0].plot(up["omega"], up["rms"], "-", color="C0", lw=0.8, label="time integration, sweep up")
    ax[0].plot(down["omega"], down["rms"], "-", color="C3", lw=0.8,
               label="time integration, sweep down")
    for i, f in enumerate(br.folds):
        ax[0].axvline(f.parameter, color="0.6", ls=":", lw=0.8,
                      label="fold (located)" if i == 0 else None)
    ax[0].set_xlabel("excitation frequency w / w_n (-)")
    ax[0].set_ylabel("RMS of u - mean (u / u_c)")
    ax[0].set_title("Gear pair with backlash: primary resonance")
    ax[0].legend(fontsize=7)
    b = pdata["branch"]
    ax[1].plot(b.parameter, b.rms[:, 0], "-", color="0.7", lw=0.6,
               label="continued T branch (change of stability between points)")
    ax[1].plot(b.parameter, np.where(b.stable, b.rms[:, 0], np.nan), "k-", label="T orbit stable")
    ax[1].plot(b.parameter, np.where(~b.stable, b.rms[:, 0], np.nan), "r--",
               label="T orbit unstable")
    if "branch2" in pdata and len(pdata["branch2"]):
        b2 = pdata["branch2"]
        ax[1].plot(b2.parameter, np.where(b2.stable, b2.rms[:, 0], np.nan), "b-",
                   label="2T orbit stable")
        ax[1].plot(b2.parameter, np.where(~b2.stable, b2.rms[:, 0], np.nan), "b--",
                   label="2T orbit unstable")
    if "rms_time" in pdata:
        ax[1].plot([pdata["omega"]], [pdata["rms_time"]], "go", ms=7,
                   label="time integration (settled)")
    for i, p in enumerate(pdata["pd"]):
        ax[1].axvline(p.parameter, color="0.6", ls=":", lw=0.8,
                      label="period doubling (located)" if i == 0 else None)
    ax[1].set_xlim(1.7, 2.3)
    ax[1].set_xlabel("excitation frequency w / w_n (-)")
    ax[1].set_ylabel("RMS of u - mean (u / u_c)")
    ax[1].set_title("Principal parametric resonance: period doubling")
    ax[1].legend(fontsize=7)
    return save(fig, out / "v7_nonlinear.png")
