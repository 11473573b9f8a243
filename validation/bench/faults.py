"""Benchmarks of the tooth-fault routes: the long-period Floquet solve and the dataset sweep.

``floquet.long_period_s``
    Wall time of :func:`floquet.longperiod.localfault.local_fault_monodromy` on the faulted
    testbed at
    1710 rpm over its full period: a 1 mm root crack on tooth 0 of gear 1 with the
    potential-energy stiffness on every mesh, period 1 / 5.7 Hz (32 periods of the healthy
    gearbox, 182.4 Hz).  The model (:func:`validation.faults.floquet.local_fault_system`)
    is the project's default Floquet model -- the enriched AMM basis (3 per plane, 64 DOF),
    the free drive train's rigid rotation deflated, reduced to the mean system's modes below
    6 kHz plus the static correction (36 DOF) -- with each mesh's stiffness as defined by
    the description: the tabulated potential-energy stiffness of the cracked mesh over the
    gear's revolution and of the healthy mesh over its cycle, piecewise linear between its
    256 samples per mesh cycle, kept exact (no Fourier series) on the knot grid common to
    both meshes (122880 knot intervals over the period).  Equal knot intervals (the same
    phase of the healthy period, the same stiffness) are integrated once (exponential Gauss
    collocation, 3 nodes, order 6); the monodromy is their ordered product.  The time is two
    solves (3 and 5 nodes), not the model assembly (``build_s``).
``floquet.long_period_error``
    Its error estimate: the largest difference of the determined multipliers between the
    two solves (required <= 1e-8).  Multipliers below round-off of the largest (strongly
    damped modes over 0.175 s) are not determined and counted in ``undetermined``.
``floquet.long_period_series_s``, ``floquet.long_period_series_error``
    The route this benchmark measured before, for comparison: the same gearbox with each
    mesh stiffness as its Fourier series in harmonics of 5.7 Hz truncated at 6 kHz (the
    truncation spreads the crack over the whole period, so no stretch repeats), the
    monodromy by DOP853 over 64 sub-intervals of the full period at rtol 1e-9 and 1e-11
    (:func:`floquet.longperiod.harmonic.long_period_monodromy`).  Not the same model (the series is
    truncated): ``series_vs_exact_hz`` is the largest difference of the determined
    frequencies between the two models.  Measured idle before: 58.9 s, estimate 3.1e-9.
``floquet.long_period_modes_basis_s``, ``floquet.long_period_modes_basis_error``
    The same route on the smaller model this benchmark used before (``modes`` basis, 3 per
    plane, motor speed prescribed, 23 DOF, unreduced, stiffness harmonics up to its top
    mode at 6.1 kHz) at rtol 1e-6 / 1e-8 with atol 1e-13: 14 s and 4.8e-10 under the same
    load (the previous implementation: 205 s, same multipliers).  No target: for
    comparison with the earlier figure.
``dataset.cases_per_hour``, ``dataset.parallel_efficiency``
    The same ``dataset`` sweep (crack depths x seeds at 1710 rpm) on 2 worker processes and
    on 1 (process pool both times, fresh directories): cases per hour on 2 workers and
    t1 / (2 t2), with the host's ceiling (:func:`validation.sweep.batch.host_parallel_efficiency`)
    beside it.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from floquet.longperiod.harmonic import long_period_monodromy
from floquet.longperiod.localfault import local_fault_monodromy
from floquet.reduction import reduce_modal
from models import testbed
from validation.amm.model import build_amm
from validation.analyses import FLOQUET_CUTOFF_HZ
from validation.faults.floquet import local_fault_system
from validation.faults.steady import diagnosis_gearbox, long_fundamental_hz, long_period_system
from validation.sweep.batch import cpu_efficiency, host_parallel_efficiency, run_sweep
from validation.sweep.file import sweep_from_dict

__all__ = ["bench_long_period", "bench_long_period_series", "bench_long_period_modes_basis",
           "bench_dataset",
           "bench_faults", "faulted_testbed_system", "TARGETS", "LONG_PERIOD_RTOL"]

TARGETS = (
    ("floquet.long_period_s", "<=", 10.0),
    ("floquet.long_period_error", "<=", 1e-8),
    ("dataset.parallel_efficiency", ">=", 0.8),
)

#: Integration tolerance of the looser of the two long-period solves (the other at 1/100).
LONG_PERIOD_RTOL = 1e-9


def faulted_testbed_system(max_frequency_hz: float | None = None,
                           cutoff_hz: float | None = None):
    """The faulted testbed's AMM model and its reduced PeriodicSystem over the long period.

    Returns ``(model, system, info)``: the default AMM model (enriched basis, free drive
    train), the system reduced at ``cutoff_hz`` (default the Floquet default, 6 kHz; the
    static correction included) with stiffness harmonics of the long fundamental up to
    ``max_frequency_hz`` (default the cutoff), and a dict of sizes.
    """

    cutoff = float(cutoff_hz or FLOQUET_CUTOFF_HZ)
    gb = diagnosis_gearbox(testbed(), [dict(gear="gear1", type="crack", tooth=0, depth=1e-3)])
    model = build_amm(gb)
    f0 = long_fundamental_hz(model)
    top = float(max_frequency_hz or cutoff)
    full = long_period_system(model, n_harmonics=int(np.ceil(top / f0)))
    red = reduce_modal(full, cutoff)
    info = {"full_n_dof": model.n, "n_dof": red.system.n, "modes": red.n_modes,
            "static_correction": red.n_static, "cutoff_hz": cutoff,
            "fundamental_hz": f0, "harmonics": int(full.max_harmonic or 0),
            "healthy_periods": int(round(float(np.gcd.reduce(
                np.rint(model.mesh_frequencies_hz / f0).astype(int)))))}
    return model, red.system, info


def bench_long_period(quick: bool = False) -> dict:
    """``floquet.long_period_s`` / ``floquet.long_period_error`` (see the module doc);
    ``quick``: reduced at 1 kHz (not the benchmark figure)."""

    t = time.perf_counter()
    gb = diagnosis_gearbox(testbed(), [dict(gear="gear1", type="crack", tooth=0, depth=1e-3)])
    system, info = local_fault_system(gb, cutoff_hz=1000.0 if quick else None)
    build = time.perf_counter() - t
    r = local_fault_monodromy(system, tol=1e-8)
    mu = np.asarray(r.result.multipliers)
    integ = r.result.integration
    return {"seconds": r.wall_time_s, "build_s": build, "error_estimate": r.error_estimate,
            "success": r.success, "message": r.message, "period_s": system.period, **info,
            "multipliers": int(mu.size), "undetermined": int(np.sum(~np.isfinite(mu))),
            "max_abs_multiplier": float(np.nanmax(np.abs(mu))),
            "distinct_intervals": int(integ["intervals"]),
            "base_period_kinds": int(integ["base_period_kinds"]),
            "frequencies_hz": np.asarray(r.result.frequencies_hz), "quick": bool(quick)}


def bench_long_period_series(quick: bool = False, rtol: float = LONG_PERIOD_RTOL) -> dict:
    """``floquet.long_period_series_*``: the truncated-series route (see the module doc)."""

    t = time.perf_counter()
    model, system, info = faulted_testbed_system(*((1000.0, 1000.0) if quick else ()))
    build = time.perf_counter() - t
    t = time.perf_counter()
    r = long_period_monodromy(system, tol=1e-8, rtol=rtol, n_steps=64,
                              intervals=info["healthy_periods"])
    wall = time.perf_counter() - t
    mu = np.asarray(r.result.multipliers)
    return {"seconds": wall, "build_s": build, "error_estimate": r.error_estimate,
            "success": r.success, "message": r.message, "rtol": rtol, **info,
            "multipliers": int(mu.size), "undetermined": int(np.sum(~np.isfinite(mu))),
            "frequencies_hz": np.asarray(r.result.frequencies_hz), "quick": bool(quick)}


def _largest_frequency_difference(a, b) -> float:
    """Largest difference (Hz) of two sets of determined frequencies, paired in order."""
    a = np.sort(np.asarray(a)[np.isfinite(a)])
    b = np.sort(np.asarray(b)[np.isfinite(b)])
    return float(np.abs(a - b).max()) if a.size == b.size and a.size else float("nan")


def bench_long_period_modes_basis(quick: bool = False) -> dict:
    """The long-period route on the earlier benchmark model (see the module doc)."""

    gb = diagnosis_gearbox(testbed(), [dict(gear="gear1", type="crack", tooth=0, depth=1e-3)])
    model = build_amm(gb, 3, basis="modes", fix_motor=True)
    f0 = long_fundamental_hz(model)
    top = 1000.0 if quick else float(model.natural_frequencies().frequencies_hz.max())
    system = long_period_system(model, n_harmonics=int(np.ceil(top / f0)))
    t = time.perf_counter()
    r = long_period_monodromy(system, tol=1e-8, rtol=1e-6, atol=1e-13, n_steps=64)
    return {"seconds": time.perf_counter() - t, "error_estimate": r.error_estimate,
            "success": r.success, "message": r.message, "n_dof": model.n,
            "harmonics": int(system.max_harmonic or 0), "quick": bool(quick)}


def _dataset_spec(n_cases: int, speeds=(1710.0,)):

    depths = [0.0, 0.25e-3, 0.5e-3, 1.0e-3]
    per_seed = len(depths) * len(speeds)
    seeds = list(range(max(1, (n_cases + per_seed - 1) // per_seed)))
    return sweep_from_dict({
        "sweep": {"name": "bench-dataset", "analysis": "dataset", "model": "amm",
                  "fault_type": "crack", "gear": "gear1"},
        "grid": {"sweep.fault_size": depths, "sweep.seed": seeds,
                 "operating.speed_rpm": [float(v) for v in speeds]},
    })


def bench_dataset(quick: bool = False, workers: int = 2) -> dict:
    """The dataset sweep on 1 and on ``workers`` worker processes (see the module doc):
    4 crack depths x 3 speeds (1140, 1710, 2280 rpm) x 3 seeds = 36 cases (``quick``: 4
    depths x 2 seeds at 1710 rpm = 8).

    Besides the wall-clock ratio ``efficiency`` = t1 / (workers t2) (load-dependent, with
    the host's ceiling measured before and after), ``efficiency_cpu`` is the efficiency on
    ``workers`` idle cores estimated from CPU times by Amdahl's law
    (:func:`validation.sweep.batch.cpu_efficiency`: serial = one worker's start-up and exit + the
    parent's CPU, parallel = the cases' CPU), robust to other load on the host: t1 from the
    serial run, tN from the parallel run as it split the cases over its workers (so the
    cases' higher CPU time when two run at once counts as a loss);
    ``efficiency_cpu_single_run`` takes both from the parallel run.  ``accounting`` holds
    both runs' :attr:`validation.sweep.batch.SweepResult.accounting`."""
    # the analysis (validation.faults.steady) is imported at module level, before either
    # timed run: a forked pool's parent imports it
    spec = _dataset_spec(8) if quick else _dataset_spec(36, (1140.0, 1710.0, 2280.0))
    host = [host_parallel_efficiency(workers)]
    times, acct = {}, {}
    n = 0
    for w in (1, workers):
        with tempfile.TemporaryDirectory(prefix="gearbox-dataset-bench-") as tmp:
            t = time.perf_counter()
            res = run_sweep(spec, Path(tmp), workers=w, progress=False, pool=True)
            times[w] = time.perf_counter() - t
            if res.n_failed:
                raise RuntimeError(f"dataset benchmark: {res.n_failed} failed case(s)")
            n = res.n_cases
            acct[w] = res.accounting
    host.append(host_parallel_efficiency(workers))
    eff = times[1] / (workers * times[workers])
    est = cpu_efficiency(acct[workers], workers)
    est1 = cpu_efficiency(acct[1], workers)  # the serial run's CPU, split evenly
    # the host's own ceiling (a pure-Python busy loop on the same worker count): on a
    # shared machine the wall-clock efficiency is bounded by it
    return {"n_cases": n, "t1_s": times[1], f"t{workers}_s": times[workers],
            "cases_per_hour": 3600.0 * n / times[workers], "efficiency": eff,
            "host_efficiency": sum(host) / 2, "relative_efficiency": eff / (sum(host) / 2),
            "workers": workers,
            "efficiency_cpu": est1["t1_est_s"] / (workers * est["tN_est_s"]),
            "efficiency_cpu_single_run": est["efficiency"],
            "efficiency_cpu_balanced": est["efficiency_balanced"],
            "efficiency_cpu_from_serial_run": est1["efficiency"],
            "serial_fraction": est["serial_fraction"], "serial_s": est["serial_s"],
            "parallel_s": est["parallel_s"], "imbalance": est["imbalance"],
            "startup_cpu_s": acct[workers]["startup_cpu_s"],
            "exit_cpu_s": acct[workers]["exit_cpu_s"],
            "parent_cpu_s": acct[workers]["parent_cpu_s"],
            "case_cpu_s_1": acct[1]["case_cpu_s"], f"case_cpu_s_{workers}":
                acct[workers]["case_cpu_s"],
            "worker_busy": acct[workers]["case_cpu_s"] / (workers * times[workers]),
            "cases_per_hour_cpu": 3600.0 * n / est["tN_est_s"],
            "accounting": {"1": acct[1], str(workers): acct[workers]}}


def bench_faults(quick: bool = False) -> dict:
    """Both parts; ``figures`` holds the flat keys."""
    lp = bench_long_period(quick)
    lps = bench_long_period_series(quick)
    lps["series_vs_exact_hz"] = _largest_frequency_difference(lp.pop("frequencies_hz"),
                                                              lps.pop("frequencies_hz"))
    lpm = bench_long_period_modes_basis(quick)
    ds = bench_dataset(quick)
    return {"long_period": lp, "long_period_series": lps, "long_period_modes_basis": lpm,
            "dataset": ds, "figures": {
        "floquet.long_period_s": float(lp["seconds"]),
        "floquet.long_period_error": float(lp["error_estimate"]),
        "floquet.long_period_series_s": float(lps["seconds"]),
        "floquet.long_period_series_error": float(lps["error_estimate"]),
        "floquet.long_period_modes_basis_s": float(lpm["seconds"]),
        "floquet.long_period_modes_basis_error": float(lpm["error_estimate"]),
        "dataset.cases_per_hour": float(ds["cases_per_hour"]),
        "dataset.parallel_efficiency": float(ds["efficiency"]),
        "dataset.parallel_efficiency_cpu": float(ds["efficiency_cpu"]),
        "dataset.host_ceiling": float(ds["host_efficiency"]),
    }}


if __name__ == "__main__":  # pragma: no cover - benchmark script
    import json
    import sys

    out = bench_faults(quick="--quick" in sys.argv)
    print(json.dumps(out, indent=2, default=str))
