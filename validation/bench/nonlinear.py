"""Benchmark ``nonlinear.over_brute_force``: continuation vs a time-integration sweep.

The testbed's DTE frequency-response curve over ``n`` speeds (300-3000 rpm, 50 N m): wall
time of :func:`validation.nonlinear.gearbox.nonlinear_data` (continuation at least every
``(3000 - 300) / (n - 1)`` rpm, amplitudes only like the brute force; the run with
stability is timed beside it) over the wall time of a brute-force
sweep, :func:`validation.amm.simulate.simulate` (odeint, the project's fastest integrator) at
each speed from the static deflection until the DTE RMS over the last 10 fundamental
periods is within 1 % of the converged orbit's (its harmonic-balance value, so the sweep is
credited with stopping at the earliest moment it is that accurate: a lower bound of its
cost).  The brute force is timed on a uniform sub-sample of the speeds and scaled to ``n``
(its cost per speed is the simulated time to settle, which varies smoothly with speed).

Both sides at 1 % amplitude accuracy, neither over-resolved:

* continuation: H = 10 (the least the gearbox command allows: two harmonics of the
  stage-1 mesh), truncation indicator (RMS of the estimated neglected harmonics over the
  RMS) <= 2e-2 at every point; the neglected harmonics are orthogonal to the kept ones, so
  they change the RMS by ~ indicator^2 / 2 <= 2e-4, plus their back-coupling through the
  nonlinearity, which the comparison with H = 30 measures (``continuation_max_rel_error``,
  ~2e-4).
* brute force: the settled windowed RMS agrees with harmonic balance (H = 30) to ~5e-4;
  the number of odeint steps is set by the mesh-stiffness switches, not by the tolerance
  (at 750 rpm over 400 periods 2.94e6 steps at rtol 1e-4 and at 1e-5, the same RMS), so
  a looser tolerance would not make it cheaper; and its transient is credited with ending
  at the first window within 1 % (the record length is the least that shows 1 %).

Measured side by side in one run (2 cores, load ~1.5; the issue-13 code and this one,
each run twice, interleaved): continuation 8.2 / 8.1 s before, 1.6 / 1.7 / 1.6 s now
(420 points, 1234 corrector iterations); brute force 271 s estimated (10 periods at every
sampled speed); ratio 0.030 before, 0.0063 now.  With the Floquet multipliers at every
point 18.2 / 19.0 s before, 12.1-12.9 s now (ratio 0.047: the Magnus monodromy, ~25 ms a
point, is now most of it).  The adaptive stability route with each order statistic of the
moduli bounded by its own rate (:mod:`floquet.nonlinear.adaptive`) computes the monodromy at
101 of the 420 points instead of 258, with the same stability at every point; the gearbox
``nonlinear --json`` command (defaults: H = 30, 449 points) alternating with the tree before
(d49f2b4), load 9-10: 230 / 223 s before, 129 / 125 s now (monodromy at 120 points instead of
260), the same speeds, stable flags and DTE.

The gear pair's stability (:func:`bench_nonlinear_stability`, 9 rotated rounds, load 9-11 on
2 cores: wall ratios spread 0.8-1.55, so the process-time ratios are quoted too): the tree
before (cf65fef) and this one, 9 alternating rounds each in its own process: with / without
1.24 / 1.25 (process time; without 1.37 -> 1.09 s, with 1.69 -> 1.34 s: the HBM Jacobian
from the harmonics of a, b makes the march ~20 % faster, the stability ~20 % cheaper: the
same ratio); ``stability_method="auto"`` (the monodromy at the orbits with contact loss)
1.15 wall / 1.20 process time in the same rounds as 1.27 / 1.26 for the default.  The
testbed continuation of ``over_brute_force`` (200 speeds, 420 points) 3.24 -> 3.03 s
process time, the same points and DTE to 12 digits.
"""

from __future__ import annotations

import math
import time

import numpy as np

from floquet.nonlinear import continuation, harmonic_balance
from models.gears.geometry import fundamental_hz
from models.testbed import testbed
from validation.amm.model import build_amm
from validation.amm.simulate import simulate
from validation.nonlinear.gearbox import gearbox_system, nonlinear_data

__all__ = ["bench_nonlinear", "bench_nonlinear_stability", "gear_pair_case"]


def _settle_cost(gb, speed_rpm, ref_rms, max_periods=4000, chunk_periods=200):
    """Wall time of simulate() to the first 10-period window within 1 % of ``ref_rms`` on
    every mesh; returns (seconds, periods needed)."""

    am = build_amm(gb, fix_motor=True)
    T = 1.0 / fundamental_hz(gb, speed_rpm)
    x0 = v0 = None
    wall = 0.0
    done = 0
    n_per = 64
    while done < max_periods:
        tic = time.perf_counter()
        r = simulate(am, chunk_periods * T, speed_rpm=speed_rpm, t0=done * T,
                     n_out=chunk_periods * n_per + 1, x0=x0, v0=v0)
        dt = time.perf_counter() - tic
        u = r.u_mesh
        for j in range(10, chunk_periods + 1):
            w = u[(j - 10) * n_per:j * n_per + 1]
            rms = np.std(w, axis=0)
            if np.all(np.abs(rms - ref_rms) <= 0.01 * ref_rms):
                return wall + dt * j / chunk_periods, done + j
        wall += dt
        done += chunk_periods
        x0, v0 = r.x[-1], r.v[-1]
    return math.inf, done


#: The side-by-side case of the pyHarm comparison: V7's gear pair (zeta 0.05, stiffness
#: variation 0.2, half backlash 1, load 0.1) over Omega 0.5-2.3, H = 16, resolved every
#: 0.01 in Omega (about 250 points, as the peer's 226).
GEAR_PAIR = {"c": 0.1, "eps": 0.2, "load": 0.1, "start": 0.5, "stop": 2.3, "harmonics": 16,
             "max_parameter_step": 0.01}


def gear_pair_case():
    """``(system, continuation options)`` of :data:`GEAR_PAIR`."""
    from validation.suite.cases.v7_nonlinear import GearPair

    g = GEAR_PAIR
    sysm = GearPair(c=g["c"], eps=g["eps"], load=g["load"]).system()
    return sysm, {"harmonics": g["harmonics"], "max_parameter_step": g["max_parameter_step"]}


def bench_nonlinear_stability(rounds: int = 9, reference_rounds: int = 1) -> dict:
    """Continuation with stability (the default: Hill on the HBM Jacobian with the monodromy
    fallback, at every 8th point and where the bisection of
    :func:`floquet.nonlinear.adaptive.adaptive_multipliers` needs them) against the same
    without stability on :data:`GEAR_PAIR`, and ``stability_method="auto"`` (the monodromy
    at the orbits with contact loss, Hill elsewhere): ``rounds`` alternating rounds in this
    process (the order of the three runs rotated every round, so that a drift of the
    machine's load does not favour one), medians and the spread of the per-round ratios;
    then, for the
    references, the Hill route at every point (``stability_stride=1``) and the monodromy at
    every point, ``reference_rounds`` each.

    Returns
    -------
    dict
        ``without_s``, ``hill_s`` (the default, with stability: absolute seconds),
        ``every_point_s``, ``monodromy_s`` (medians), ``points``, ``stability_share``
        (stability time over the total of the default run, median over the rounds of its
        ``stats``), ``points_per_s`` (with stability), ``with_over_without`` (median of the
        rounds' ratios, each with / without of the same round), ``with_over_without_rounds``
        (each round's), ``ratio_spread`` (their min, max), ``ratio_of_medians``,
        ``cpu_with_over_without``, ``cpu_auto_over_without`` (the same from the process
        time: less disturbed by other processes on a loaded machine),
        ``auto_s``, ``auto_over_without``, ``auto_ratio_spread``, ``auto_points_per_s``,
        ``auto_stable_as_every_point``, ``bifurcations_auto`` (the same for the auto
        route), ``every_point_over_without``, ``monodromy_over_without``, the
        default run's point counts by route (``hill_points``, ``monodromy_points``,
        ``inferred_points``), ``stable_as_every_point`` (its stability equals the
        every-point run's at every point) and the bifurcations of the runs
        (``bifurcations_hill``, ``bifurcations_every_point``, ``bifurcations_monodromy``).
    """
    sysm, opts = gear_pair_case()
    a, b = GEAR_PAIR["start"], GEAR_PAIR["stop"]
    runs = {"without": dict(stability=False), "hill": dict(stability=True),
            "auto": dict(stability=True, stability_method="auto"),
            "every_point": dict(stability=True, stability_stride=1),
            "monodromy": dict(stability=True, stability_method="monodromy",
                              stability_stride=1)}
    times = {k: [] for k in runs}
    cpu = {k: [] for k in runs}
    last, shares = {}, []

    def timed(k):
        tic, cic = time.perf_counter(), time.process_time()
        last[k] = continuation(sysm, a, b, **opts, **runs[k])
        times[k].append(time.perf_counter() - tic)
        cpu[k].append(time.process_time() - cic)

    continuation(sysm, a, b, stability=True, **opts)  # warm-up (imports, caches)
    cycle = ("without", "hill", "auto")
    for r in range(rounds):
        for k in cycle[r % 3:] + cycle[:r % 3]:
            timed(k)
        shares.append(float(last["hill"].stats["stability_s"]) / times["hill"][-1])
    for _ in range(reference_rounds):
        timed("every_point")
        timed("monodromy")
    med = {k: float(np.median(v)) for k, v in times.items()}
    ratios = [h / w for h, w in zip(times["hill"], times["without"], strict=True)]
    auto = [h / w for h, w in zip(times["auto"], times["without"], strict=True)]

    def cpu_ratio(k):
        return float(np.median([h / w for h, w in zip(cpu[k], cpu["without"], strict=True)]))

    st = last["hill"].stats

    def bifs(k):
        return [(x.type, x.parameter) for x in last[k].bifurcations]

    return {"without_s": med["without"], "hill_s": med["hill"],
            "every_point_s": med["every_point"], "monodromy_s": med["monodromy"],
            "points": len(last["hill"]), "stability_share": float(np.median(shares)),
            "points_per_s": len(last["hill"]) / med["hill"],
            "with_over_without": float(np.median(ratios)),
            "with_over_without_rounds": ratios,
            "ratio_spread": (float(min(ratios)), float(max(ratios))),
            "ratio_of_medians": med["hill"] / med["without"],
            "cpu_with_over_without": cpu_ratio("hill"),
            "cpu_auto_over_without": cpu_ratio("auto"),
            "auto_s": med["auto"], "auto_over_without": float(np.median(auto)),
            "auto_ratio_spread": (float(min(auto)), float(max(auto))),
            "auto_points_per_s": len(last["auto"]) / med["auto"],
            "auto_stable_as_every_point": bool(np.array_equal(last["auto"].stable,
                                                              last["every_point"].stable)),
            "bifurcations_auto": bifs("auto"),
            "every_point_over_without": med["every_point"] / med["without"],
            "monodromy_over_without": med["monodromy"] / med["without"],
            "hill_points": int(st["stability_hill"]),
            "monodromy_points": int(st["stability_monodromy"]),
            "inferred_points": int(st["stability_inferred"]),
            "stable_as_every_point": bool(np.array_equal(last["hill"].stable,
                                                         last["every_point"].stable)),
            "bifurcations_hill": bifs("hill"), "bifurcations_every_point": bifs("every_point"),
            "bifurcations_monodromy": bifs("monodromy"), "rounds": rounds}


def bench_nonlinear(quick: bool = False, n: int | None = None,
                    samples: int | None = None) -> dict:
    """``ratio`` = continuation wall time / estimated brute-force sweep wall time.

    ``quick``: 40 speeds, one brute-force sample (a rough figure for CI); full: 200 speeds,
    5 samples, and the continuation with stability timed too (``with_stability_ratio``).
    The stability figures (``stability_share``, ``points_per_s``, ``with_over_without``)
    come from :func:`bench_nonlinear_stability` on the gear pair.  The
    continuation's DTE is compared with a converged one (H = 30, every 20th speed) to show
    the 1 % accuracy (``continuation_max_rel_error``).
    """

    gb = testbed()
    a, b = 300.0, 3000.0
    n = n or (40 if quick else 200)
    # the discretization for 1 % amplitude accuracy: H = 10 (two harmonics of the stage-1
    # mesh; the truncation indicator, the neglected harmonics' RMS over the RMS, is held
    # below 2e-2 at every point: they change the RMS by ~2e-4), steps as large as the
    # speed resolution allows; the error is measured against H = 30 below.  The key
    # compares like with like: amplitudes only (the brute force gives no stability); the
    # run with stability (the Floquet multipliers where the adaptive route needs them,
    # 32 Magnus steps per period) is reported beside it.
    stab = bench_nonlinear_stability(1 if quick else 9)
    tic = time.perf_counter()
    opts = dict(harmonics=10, harmonic_tol=2e-2, period_doubling=False,
                check_reduction=False, max_step=1.0)
    d = nonlinear_data(gb, (a, b, n), stability=False, **opts)
    t_cont = time.perf_counter() - tic
    t_stab = float("nan")
    if not quick:
        tic = time.perf_counter()
        nonlinear_data(gb, (a, b, n), stability=True, monodromy_steps=32, **opts)
        t_stab = time.perf_counter() - tic
    br = d["branches"][0]

    full, red, info = gearbox_system(gb, top_speed_rpm=b)
    errs = []
    for j in range(0, len(br["speed_rpm"]), 20):
        s = br["speed_rpm"][j]
        ref = harmonic_balance(red, s * info["rpm_to_omega"], 30, harmonic_tol=np.inf)
        got = np.array([br["dte_rms"][m][j] for m in d["meshes"]])
        # an unconverged reference leaves the error undetermined (NaN), not a number
        errs.append(float(np.max(np.abs(got - ref.rms) / ref.rms)) if ref.success
                    else float("nan"))
    sp = np.asarray(br["speed_rpm"])
    k = samples or (1 if quick else 5)
    test = np.linspace(a, b, k + 2)[1:-1]
    per = []
    for s in test:
        ref = np.array([np.interp(s, sp, br["dte_rms"][m]) for m in d["meshes"]])
        sec, periods = _settle_cost(gb, s, ref)
        per.append({"speed_rpm": float(s), "seconds": sec, "periods": periods})
    brute = float(np.mean([p["seconds"] for p in per])) * n
    return {"continuation_s": t_cont, "continuation_points": len(sp),
            "continuation_stats": br.get("continuation_stats", {}),
            "brute_force_s_estimated": brute, "brute_force_samples": per,
            "ratio": t_cont / brute, "success": bool(d["success"]), "n_speeds": n,
            "with_stability_s": t_stab, "with_stability_ratio": t_stab / brute,
            "continuation_max_rel_error": float(np.max(errs)) if errs else float("nan"),
            "stability": stab, "stability_share": stab["stability_share"],
            "points_per_s": stab["points_per_s"],
            "with_over_without": stab["with_over_without"],
            }
