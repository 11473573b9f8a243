"""Exudyn cross-check of the nonlinear branches: steady states after transients.

At chosen speeds the Exudyn gearbox (:func:`models.exudyn.build.simulate_exudyn`, modal
shafts, Python backlash mesh law) is integrated at constant speed from the static
deflection until the transients have decayed; the DTE RMS of each mesh over the last
``periods`` fundamental periods must lie on the predicted stable branch within ``tol``
(2 %).  Inside a hysteresis region the speed is reached by a ramp from below and by a ramp
from above (the description's speed profile) and held: the steady state must be the lower
branch's orbit from below and the upper one's from above.

The prediction is the harmonic-balance orbit of the full AMM model (not the reduced one) at
exactly that speed, re-solved by Newton from the continued branch: from below, the first
stable orbit met walking the branch from its low-speed end; from above, from its high-speed
end.  Exudyn's model is the independent implementation (its own assembly, generalized-alpha
integration, its own mesh law); both share the description.

Measured on the testbed at 50 N m (Exudyn modal, generalized-alpha, fixed step a quarter of
the output period): 1000 and 2780 rpm at 50 kHz output (5 us step), DTE RMS within 0.04 %
and 1.4 %; at 13000 rpm from below 0.3 % / 0.5 % (100 kHz); inside the hysteresis region
at 14100 rpm (stage-1 mesh resonance, contact loss 43 % on the upper branch) from below and
from above 1.1 % (stage 1) and 0.2 % (stage 2) at 200 kHz (1.25 us step), 4.3 % at 100 kHz:
the step error converges at second order, so near a mesh resonance the step must be small.

Not run by the tests (minutes per speed); ``python -m validation.nonlinear.exudyn_check``.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from floquet.nonlinear import HarmonicBalance, continuation, harmonic_balance
from floquet.resultstyle import ResultBunch
from models.description.gearbox import SpeedProfile
from models.exudyn.build import simulate_exudyn
from models.gears.geometry import fundamental_hz
from validation.nonlinear.gearbox import gearbox_system, with_load

__all__ = ["SteadyDTE", "CrossCheck", "exudyn_steady_dte", "predicted_orbit", "cross_check"]


class SteadyDTE(ResultBunch):
    """DTE statistics of an Exudyn run per mesh (:func:`exudyn_steady_dte`): ``speed_rpm``,
    ``wall_s``, and {mesh: value} maps ``dte_rms`` (m), ``dte_peak_to_peak`` (m),
    ``contact_loss_fraction``, ``drift`` (relative RMS change over the window)."""

    UNITS = {"speed_rpm": "rpm", "wall_s": "s"}


class CrossCheck(ResultBunch):
    """Exudyn steady states against the predicted branch (:func:`cross_check`): ``rows``
    (per speed and side), ``tol``, ``passed``, ``folds_rpm``."""

    def _summary(self) -> str:
        rows = self.get("rows", [])
        ok = sum(bool(r.get("passed")) for r in rows)
        return (f"{'passed' if self.get('passed') else 'FAILED'}: {ok} of {len(rows)} rows "
                f"within {self.get('tol', float('nan')):.3g}, folds at "
                f"{self.get('folds_rpm', [])} rpm")


def exudyn_steady_dte(gb, speed_rpm: float, duration: float, periods: int = 20,
                      ramp_from: float | None = None, ramp_time: float = 0.0,
                      sample_rate_hz: float = 50000.0) -> SteadyDTE:
    """DTE RMS, peak-to-peak and contact-loss fraction per mesh over the last ``periods``
    fundamental periods of an Exudyn run ending at ``speed_rpm`` (held after a linear ramp
    from ``ramp_from`` over ``ramp_time`` when given)."""
    if ramp_from is not None:
        prof = SpeedProfile((0.0, float(ramp_time), float(duration)),
                            (float(ramp_from), float(speed_rpm), float(speed_rpm)))
        gb = dataclasses.replace(gb, operating=dataclasses.replace(
            gb.operating, speed_rpm=float(speed_rpm), profile=prof))
    t0 = time.perf_counter()
    out = simulate_exudyn(gb, model="modal", duration=duration, sample_rate_hz=sample_rate_hz,
                          speed_rpm=float(speed_rpm) if ramp_from is None else float(ramp_from))
    wall = time.perf_counter() - t0
    T = 1.0 / fundamental_hz(gb, speed_rpm)
    t = np.asarray(out["t"])
    t1 = t[-1]
    t0w = t1 - periods * T
    if t0w < (ramp_time if ramp_from is not None else 0.0):
        raise ValueError(f"duration = {duration:g} s: too short for {periods} periods of "
                         "steady state after the ramp")
    res = {"speed_rpm": float(speed_rpm), "wall_s": wall, "dte_rms": {}, "dte_peak_to_peak": {},
           "contact_loss_fraction": {}, "drift": {}}
    uc = {m.name: m.backlash / 2 for m in gb.meshes}
    for name, u in out["mesh_deflection"].items():
        u = np.asarray(u)
        ts = np.linspace(t0w, t1, periods * 256 + 1)
        us = np.interp(ts, t, u)
        m = np.trapezoid(us, ts) / (t1 - t0w)
        res["dte_rms"][name] = float(math.sqrt(np.trapezoid((us - m) ** 2, ts) / (t1 - t0w)))
        res["dte_peak_to_peak"][name] = float(np.ptp(us))
        res["contact_loss_fraction"][name] = float(np.mean(np.abs(us) <= uc[name]))
        # transients left: the RMS of the first and second half of the window
        h = len(us) // 2
        r1, r2 = np.std(us[:h]), np.std(us[h:])
        res["drift"][name] = float(abs(r1 - r2) / max(r2, 1e-300))
    return SteadyDTE(res)


def predicted_orbit(system, branch, omega: float, side: str):
    """The stable orbit at ``omega`` met first walking ``branch`` from its low (``"below"``)
    or high (``"above"``) parameter end, re-solved at ``omega``; None if there is none."""
    p = branch.parameter
    order = range(len(p) - 1)
    lo_end = p[0] <= p[-1]
    if (side == "above") == lo_end:
        order = reversed(list(order))
    hb = HarmonicBalance(system, branch.harmonics, branch.period_multiple)
    for i in order:
        if (p[i] - omega) * (p[i + 1] - omega) > 0 or p[i] == p[i + 1]:
            continue
        if not (branch.stable[i] and branch.stable[i + 1]):
            continue
        f = (omega - p[i]) / (p[i + 1] - p[i])
        U0 = (1 - f) * branch.solutions[i].coefficients + f * branch.solutions[i + 1].coefficients
        sa = branch.solutions[i]
        U, ok, it, r = hb.newton(U0.reshape(-1), omega, sa.force_scale, 1e-10, 30)
        if ok:
            return hb.solution(U, omega, sa.force_scale, True, it, r)
    return None


def cross_check(gb, speeds_rpm, hysteresis_rpm=None, load: float | None = None,
                harmonics: int = 30, tol: float = 0.02, settle_s: float = 0.1,
                periods: int = 20, ramp_rpm: float = 1000.0, ramp_s: float = 0.1,
                sample_rate_hz: float = 50000.0, branch_speeds=None) -> CrossCheck:
    """Exudyn steady states against the predicted stable branch (see the module docstring).

    Parameters
    ----------
    speeds_rpm : sequence of float
        Constant-speed checks (from the static start).
    hysteresis_rpm : float, optional
        A speed inside a hysteresis region: reached by ramps from ``speed - ramp_rpm`` and
        ``speed + ramp_rpm`` over ``ramp_s``, then held for ``settle_s``.
    branch_speeds : (start, stop, n), optional
        Continuation range for the predictions (default around the checked speeds).
    """
    gb = with_load(gb, load)
    allsp = list(speeds_rpm) + ([hysteresis_rpm] if hysteresis_rpm else [])
    lo, hi = (min(allsp) * 0.9, max(allsp) * 1.1) if branch_speeds is None else branch_speeds[:2]
    n = 100 if branch_speeds is None else branch_speeds[2]
    full, red, info = gearbox_system(gb, top_speed_rpm=hi)
    to = info["rpm_to_omega"]
    br = continuation(red, lo * to, hi * to, harmonics=harmonics, max_step=0.05,
                      max_parameter_step=(hi - lo) * to / n)
    br_above = br
    if "lower end" in br.message:  # turned back: the high-speed side from the other end
        br_above = continuation(red, hi * to, lo * to, harmonics=harmonics, max_step=0.05,
                                max_parameter_step=(hi - lo) * to / n)
    rows = []

    def compare(sp, ex, side):
        sol = predicted_orbit(red, br if side == "below" else br_above, sp * to, side)
        if sol is None:
            return {"speed_rpm": sp, "side": side, "passed": False,
                    "message": "no stable predicted orbit at this speed"}
        ref = harmonic_balance(full, sp * to, harmonics, initial=sol, harmonic_tol=np.inf)
        row = {"speed_rpm": sp, "side": side, "exudyn": ex, "predicted_dte_rms": {},
               "rel_error": {}, "predicted_contact_loss_fraction": {}}
        for i, m in enumerate(info["amm"].mesh_names):
            pr = float(ref.rms[i])
            row["predicted_dte_rms"][m] = pr
            row["predicted_contact_loss_fraction"][m] = float(ref.contact_loss_fraction()[i])
            row["rel_error"][m] = abs(ex["dte_rms"][m] - pr) / pr
        row["passed"] = bool(ref.success and max(row["rel_error"].values()) <= tol)
        return row

    for sp in speeds_rpm:
        f0 = info["rpm_to_omega"] * sp / (2 * np.pi)
        ex = exudyn_steady_dte(gb, sp, settle_s + periods / f0, periods,
                               sample_rate_hz=sample_rate_hz)
        rows.append(compare(sp, ex, "below"))
    if hysteresis_rpm:
        Tf = 2 * np.pi / (to * hysteresis_rpm)
        dur = ramp_s + settle_s + periods * Tf
        for side, start in (("below", hysteresis_rpm - ramp_rpm),
                            ("above", hysteresis_rpm + ramp_rpm)):
            ex = exudyn_steady_dte(gb, hysteresis_rpm, dur, periods, ramp_from=start,
                                   ramp_time=ramp_s, sample_rate_hz=sample_rate_hz)
            rows.append(compare(hysteresis_rpm, ex, side))
    return CrossCheck({"rows": rows, "tol": tol, "passed": all(r["passed"] for r in rows),
                       "folds_rpm": sorted({b.parameter / to for x in (br, br_above)
                                            for b in x.folds})})


if __name__ == "__main__":  # pragma: no cover - long run
    import json
    import sys

    from models.testbed import testbed

    args = [float(x) for x in sys.argv[1:]]
    hyst = args[-1] if len(args) > 1 else None
    res = cross_check(testbed(), args[:-1] if hyst else args, hysteresis_rpm=hyst)
    print(json.dumps(res, indent=1, default=float))
