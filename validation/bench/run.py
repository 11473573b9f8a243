"""Performance figures of the hot paths, each a ratio measured side by side in one run.

:func:`run_bench` (CLI ``gearbox-floquet bench [--quick] [--json]``) measures on the default
testbed (AMM: 24 DOF, 46 elastic states, fundamental 182.4 Hz at 1710 rpm):

``exudyn.*``
    Wall time of a fixed-step Exudyn simulation of the testbed at 1710 rpm (modal shafts) with
    the Python and the symbolic (C++) mesh functions over the same model with constant linear
    mesh springs (the engine's floor), and the beam over the modal model, from
    :func:`validation.bench.exudyn.exudyn_timings` when that module exists, else measured here.
    ``exudyn.vs_standalone``: Exudyn modal (symbolic mesh function, default step of a quarter
    output period) over :func:`validation.amm.simulate.simulate` on the same simulated time and
    20 kHz output grid, at matched accuracy: each reproduces its own converged reference (Exudyn
    at a quarter of the step, the standalone at ``rtol=1e-10``) and the standalone runs at the
    loosest ``rtol`` whose relative RMS error of the dynamic mesh deflection is not above
    Exudyn's.
``floquet.*``
    The converged dense Hill solve (H = 25, N = 2346; the basis converges to 1e-8 at H = 23)
    vs :func:`floquet.analyze` (the default route of ``floquet_data``), and the largest
    multiplier difference between them.
``campbell.*``
    :func:`floquet.campbell` (``route="auto"``: Hill with ``H0 + w D`` reused at low speeds,
    the batched monodromy where it is cheaper) over 300 speeds 10-3000 rpm (H = 8), time per
    speed, over one isolated :func:`floquet.hill` solve with the same truncation (mean over a
    uniform sub-sample of the speeds).
``batch.parallel_efficiency``
    :func:`validation.sweep.batch.parallel_efficiency`: the same sweep on 2 worker processes vs 1.
``memory.peak_mb``
    Peak resident set size (``resource.getrusage``) of a fresh process running the largest case
    (the dense Hill reference), which also yields ``floquet.dense_hill_s``.

Timings are the minimum over interleaved repeats; the machine may be shared, so ratios are the
figures to read, not absolute times.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import time

import numpy as np

__all__ = ["run_bench"]

#: Target of each figure, ``(key, relation, bound)``.
TARGETS = (
    ("exudyn.symbolic_over_floor", "<=", 2.0),
    ("exudyn.python_over_floor", "<=", 5.0),
    ("floquet.speedup", ">=", 20.0),
    ("floquet.max_multiplier_error", "<=", 1e-8),
    ("campbell.over_single", "<=", 1.0),
    ("batch.parallel_efficiency", ">=", 0.8),
    ("floquet.long_period_s", "<=", 10.0),  # issue 12 (validation.bench.faults)
    ("floquet.long_period_error", "<=", 1e-8),
    ("dataset.parallel_efficiency", ">=", 0.8),
    ("nonlinear.over_brute_force", "<=", 1 / 30),
    ("identify.frequencies_s", "<=", 30.0),
    ("compare.per_minute_of_signal_s", "<=", 10.0),
    ("spectrum.steady_state_over_integration", "<=", 0.01),
    ("spectrum.psd_over_montecarlo", "<=", 0.01),
    ("hill.default_model_s", "<=", 30.0),  # issue 9 (validation.bench.hill)
    ("hill.modes8_s", "<=", 60.0),
    ("floquet.beam_model_s", "<=", 60.0),
)


def _min_time(fn, repeat: int):
    """Minimum wall time of ``repeat`` calls and the last return value."""
    best, out = math.inf, None
    for _ in range(max(1, repeat)):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def _testbed_system():
    """The periodic system the default Floquet route solves: the default AMM testbed model
    reduced at the default cutoff (:data:`validation.analyses.FLOQUET_CUTOFF_HZ`)."""
    from floquet.reduction import reduce_modal
    from models import testbed
    from validation.amm.model import build_amm
    from validation.analyses import FLOQUET_CUTOFF_HZ

    return reduce_modal(build_amm(testbed()).to_periodic_system(), FLOQUET_CUTOFF_HZ).system


def _default_route(system):
    """:func:`floquet.analyze` with the default route's tolerances (as ``floquet_data``)."""
    from floquet import analyze
    from validation.analyses import MONODROMY_CHECK_RTOL, MONODROMY_RTOL

    return analyze(system, rtol=MONODROMY_RTOL, check_rtol=MONODROMY_CHECK_RTOL)


# ---------------------------------------------------------------------- dense Hill child
_CHILD = r"""
import json, resource, sys, time
import numpy as np
from floquet import hill
from validation.bench.run import _testbed_system
H = int(sys.argv[1])
system = _testbed_system()
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
t = time.perf_counter()
res = hill(system, harmonics=H, method="dense")
dt = time.perf_counter() - t
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
mu = np.asarray(res.multipliers)
mu = [[float(z.real), float(z.imag)] for z in mu]
print(json.dumps({"seconds": dt, "peak_mb": peak, "base_mb": base, "hill_size": res.hill_size,
                  "success": bool(res.success), "mu": mu}))
"""


def _dense_hill_child(H: int) -> dict:
    """Dense Hill solve at ``H`` in a fresh process: time, peak RSS, multipliers."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env = dict(os.environ)
    env["PYTHONPATH"] = root + os.pathsep + env.get("PYTHONPATH", "")
    out = subprocess.run([sys.executable, "-c", _CHILD, str(H)], capture_output=True,
                         text=True, env=env, check=False, timeout=3600)
    if out.returncode != 0:
        raise RuntimeError(f"dense Hill benchmark process failed: {out.stderr.strip()[-400:]}")
    d = json.loads(out.stdout.strip().splitlines()[-1])
    d["mu"] = np.array([complex(a, b) for a, b in d["mu"]])
    return d


def bench_floquet(quick: bool = False) -> dict:
    """Converged dense Hill (fresh process) vs :func:`floquet.analyze`, interleaved.

    Returns
    -------
    dict
        ``dense_hill_s``, ``default_s``, ``speedup``, ``max_multiplier_error``,
        ``hill_harmonics``, ``hill_size``, ``peak_mb`` (dense process), ``base_mb``,
        ``default_error_estimate``, ``default_success``.
    """
    from floquet import match_exponents

    H = 10 if quick else 31  # the default model converges in H at 31 (hill "auto")
    system = _testbed_system()
    _default_route(system)  # warm-up (imports, caches)
    t_def = []
    t_dense = []
    dense = None
    res = None
    for _ in range(1 if quick else 2):
        t, res = _min_time(lambda: _default_route(system), 1)
        t_def.append(t)
        dense = _dense_hill_child(H)
        t_dense.append(dense["seconds"])
    t, res = _min_time(lambda: _default_route(system), 2)
    t_def.append(t)
    ia, ib = match_exponents(res.multipliers, dense["mu"])
    err = float(np.abs(res.multipliers[ia] - dense["mu"][ib]).max())
    td, tf = min(t_dense), min(t_def)
    return {"dense_hill_s": td, "default_s": tf, "speedup": td / tf,
            "max_multiplier_error": err, "hill_harmonics": H, "hill_size": dense["hill_size"],
            "peak_mb": dense["peak_mb"], "base_mb": dense["base_mb"],
            "default_error_estimate": float(res["error_estimate"]),
            "default_success": bool(res.success), "dense_success": bool(dense["success"])}


def bench_campbell(quick: bool = False) -> dict:
    """Campbell sweep 10-3000 rpm vs isolated Hill solves (same truncation), interleaved.

    The sweep is :func:`floquet.campbell` with ``route="auto"``: per speed the cheaper of the
    Hill solve (``H0 + w D`` reused) and the batched monodromy (exact; its cost scales with
    the period, so it wins above ~700 rpm on the testbed; below ~400 rpm strongly damped
    multipliers would underflow).  The isolated solve is :func:`floquet.hill` at the same
    truncation on the system at that speed (rigid-body split, assembly, eigen-solve,
    selection), timed at a uniform sub-sample of the sweep's speeds before and after the
    sweep (minimum per speed, then the mean).

    Returns
    -------
    dict
        ``per_speed_s`` (full sweep, set-up included), ``single_s`` (mean isolated Hill
        solve), ``over_single`` (their ratio), ``n_speeds``, ``harmonics``, ``hill_size``,
        ``identified`` (fraction of speeds whose basis was identified), ``monodromy_share``
        (fraction of speeds done by the monodromy), ``subsample``, ``same_point_ratio``
        (the sweep's Hill-point work over the isolated Hill solve at the same speeds:
        what reusing ``H0 + w D`` alone saves).
    """
    from floquet import campbell, hill

    system = _testbed_system()
    f0 = system.fundamental_hz  # at the testbed's 1710 rpm
    rpm0 = 1710.0
    ns = 6 if quick else 300
    Hc = 8
    rpm = np.linspace(10.0, 3000.0, ns)
    fund = f0 * rpm / rpm0
    isub = np.linspace(0, ns - 1, 3 if quick else 6).round().astype(int)
    t_iso = np.full(isub.size, np.inf)

    def isolated():
        for k, i in enumerate(isub):
            t = time.perf_counter()
            hill(system.with_period(1.0 / fund[i]), harmonics=Hc)
            t_iso[k] = min(t_iso[k], time.perf_counter() - t)

    isolated()
    sweep = campbell(system, fund, harmonics=Hc, route="auto")
    isolated()
    per = sweep["seconds"] / ns
    single = float(t_iso.mean())
    hp = np.asarray(sweep["routes"])[isub] == "hill"
    same = (float(sweep["point_seconds"][isub][hp].sum() / t_iso[hp].sum()) if hp.any()
            else math.nan)
    return {"per_speed_s": per, "single_s": single, "over_single": per / single,
            "n_speeds": ns, "harmonics": Hc, "hill_size": int(sweep["hill_size"]),
            "identified": float(np.mean(sweep["success"])),
            "monodromy_share": float(np.mean(np.asarray(sweep["routes"]) == "monodromy")),
            "subsample": int(isub.size), "same_point_ratio": same,
            "setup_s": float(sweep["seconds"] - sweep["point_seconds"].sum())}


# ---------------------------------------------------------------------- Exudyn
def _rel_rms(a: np.ndarray, ref: np.ndarray) -> float:
    a = np.asarray(a, float)
    ref = np.asarray(ref, float)
    dyn = ref - ref.mean(axis=0)
    return float(np.sqrt(np.mean((a - ref) ** 2)) / max(np.sqrt(np.mean(dyn ** 2)), 1e-300))


def _exudyn_own(duration: float, repeat: int) -> dict:
    """Exudyn modal (linear / python / symbolic mesh) and beam wall times, interleaved."""
    from models import testbed
    from models.exudyn.build import simulate_exudyn

    gb = testbed()
    walls = {"linear": [], "python": [], "symbolic": [], "beam": []}
    for _ in range(repeat):
        for mf in ("linear", "python", "symbolic"):
            o = simulate_exudyn(gb, model="modal", duration=duration, mesh_function=mf)
            walls[mf].append(o["wall_time_s"])
        o = simulate_exudyn(gb, model="beam", duration=duration, mesh_function="symbolic")
        walls["beam"].append(o["wall_time_s"])
    w = {k: min(v) for k, v in walls.items()}
    return {"python_over_floor": w["python"] / w["linear"],
            "symbolic_over_floor": w["symbolic"] / w["linear"],
            "beam_over_modal": w["beam"] / w["symbolic"],
            "wall_s": w, "duration_s": duration, "source": "validation.bench.run (own)"}


def bench_exudyn(quick: bool = False) -> dict:
    """The engine ratios, from :func:`validation.bench.exudyn.exudyn_timings` when present.

    Fixed step 12.5 us (a quarter of the 20 kHz output period), testbed at 1710 rpm; the
    fastest of ``repeat`` runs per route.
    """
    duration = 0.01 if quick else 0.1
    step = 0.25 / 20000.0
    repeat = 1 if quick else 2
    try:
        from validation.bench.exudyn import exudyn_timings
    except ImportError:
        return _exudyn_own(duration, repeat)
    try:
        d = dict(exudyn_timings(duration=duration, step=step, repeat=repeat))
    except (TypeError, ValueError, RuntimeError) as exc:
        d = _exudyn_own(duration, repeat)
        d["source"] += f" (validation.bench.exudyn failed: {exc})"
        return d
    d.setdefault("source", "validation.bench.exudyn")
    return d


def bench_vs_standalone(quick: bool = False) -> dict:
    """Exudyn modal vs :func:`validation.amm.simulate.simulate` at matched accuracy.

    Both simulate the testbed at 1710 rpm for the same time on the same 20 kHz output grid
    from the static start.  Accuracy of each: relative RMS error of the dynamic part of the
    mesh deflections against its own converged reference (Exudyn at a quarter of its step,
    the standalone at ``rtol = 1e-10``).  The standalone runs at the loosest ``rtol`` of a
    ladder whose error does not exceed Exudyn's (the tightest if none does).

    Returns
    -------
    dict
        ``ratio`` (Exudyn wall / standalone wall), ``exudyn_s``, ``standalone_s``,
        ``exudyn_error``, ``standalone_error``, ``standalone_rtol``, ``duration_s``.
    """
    from models import testbed
    from models.exudyn.build import simulate_exudyn
    from validation.amm.model import build_amm
    from validation.amm.simulate import simulate

    gb = testbed()
    duration = 0.01 if quick else 0.05
    fs = 20000.0
    step = 0.25 / fs
    amm = build_amm(gb, 3, fix_motor=gb.motor.drive == "speed")

    def exu(h):
        return simulate_exudyn(gb, model="modal", duration=duration, step=h,
                               sample_rate_hz=fs, mesh_function="symbolic")

    def mesh_ex(o):
        return np.column_stack([np.asarray(v) for v in o["mesh_deflection"].values()])

    def sa(rtol):
        return simulate(amm, duration, dt_out=1.0 / fs, rtol=rtol)

    ref_x = mesh_ex(exu(step / 4))
    o = exu(step)
    e_x = _rel_rms(mesh_ex(o)[: len(ref_x)], ref_x[: len(mesh_ex(o))])
    ref_s = sa(1e-10).u_mesh
    ladder = (1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9)
    chosen, e_s = ladder[-1], math.nan
    for rt in ladder:
        e = _rel_rms(sa(rt).u_mesh, ref_s)
        chosen, e_s = rt, e
        if e <= e_x:
            break
    t_x, t_s = [], []
    for _ in range(1 if quick else 3):
        t_x.append(exu(step)["wall_time_s"])
        t_s.append(sa(chosen).wall_time)
    tx, ts = min(t_x), min(t_s)
    return {"ratio": tx / ts, "exudyn_s": tx, "standalone_s": ts, "exudyn_error": e_x,
            "standalone_error": e_s, "standalone_rtol": chosen, "duration_s": duration,
            "exudyn_step_s": step}


def bench_batch(quick: bool = False) -> dict:
    """:func:`validation.sweep.batch.parallel_efficiency` (2 workers vs 1)."""
    from validation.sweep.batch import parallel_efficiency

    if quick:
        return parallel_efficiency(n_cases=4, harmonics=4, workers=2)
    return parallel_efficiency(n_cases=8, harmonics=10, workers=2)


# ---------------------------------------------------------------------- all
def _table(fig: dict, details: dict) -> str:
    rows = [("figure", "value", "target")]
    tgt = {k: f"{rel} {b:g}" for k, rel, b in TARGETS}
    for k, v in fig.items():
        rows.append((k, f"{v:.4g}", tgt.get(k, "")))
    w0 = max(len(r[0]) for r in rows)
    w1 = max(len(r[1]) for r in rows)
    lines = [f"{a:<{w0}}  {b:>{w1}}  {c}" for a, b, c in rows]
    lines.insert(1, "-" * len(lines[0]))
    fl = details["floquet"]
    cb = details["campbell"]
    vs = details["vs_standalone"]
    lines += [
        "",
        f"floquet: dense Hill H={fl['hill_harmonics']} (N={fl['hill_size']}) vs analyze() "
        f"(batched monodromy, error estimate {fl['default_error_estimate']:.1e})",
        f"campbell: {cb['n_speeds']} speeds 10-3000 rpm, Hill H={cb['harmonics']} "
        f"(N={cb['hill_size']}) or monodromy ({100 * cb['monodromy_share']:.0f}% of speeds), "
        f"basis identified at {100 * cb['identified']:.0f}% of speeds",
        f"vs_standalone: {vs['duration_s']:g} s simulated, 20 kHz output; Exudyn step "
        f"{vs['exudyn_step_s']:.3g} s error {vs['exudyn_error']:.1e}, standalone rtol "
        f"{vs['standalone_rtol']:g} error {vs['standalone_error']:.1e}",
        f"exudyn source: {details['exudyn'].get('source', '?')}; "
        f"BLAS threads: {os.environ.get('OPENBLAS_NUM_THREADS', 'default')}",
    ]
    return "\n".join(lines)


def run_bench(quick: bool = False) -> dict:
    """Measure every figure of issue 6.

    Parameters
    ----------
    quick : bool
        Short runs (under two minutes in all); every key is still filled, but the Floquet
        reference is not converged (H = 10) and the sweeps are short.

    Returns
    -------
    dict
        ``figures``: flat ``{key: float}`` (``exudyn.python_over_floor``,
        ``exudyn.symbolic_over_floor``, ``exudyn.beam_over_modal``, ``exudyn.vs_standalone``,
        ``floquet.dense_hill_s``, ``floquet.default_s``, ``floquet.speedup``,
        ``floquet.max_multiplier_error``, ``campbell.per_speed_s``, ``campbell.over_single``,
        ``batch.parallel_efficiency``, ``memory.peak_mb``); ``details``: the dict of each
        part; ``targets``: ``{key: bool}``; ``table``: printable text; ``quick``;
        ``seconds``.
    """
    t0 = time.perf_counter()
    details = {}
    details["floquet"] = bench_floquet(quick)
    details["campbell"] = bench_campbell(quick)
    details["exudyn"] = bench_exudyn(quick)
    details["vs_standalone"] = bench_vs_standalone(quick)
    details["batch"] = bench_batch(quick)
    from validation.bench.faults import bench_faults  # issue 12

    details["faults"] = bench_faults(quick)
    from validation.bench.nonlinear import bench_nonlinear  # issue 13

    details["nonlinear"] = bench_nonlinear(quick)
    details["measure"] = __import__("validation.bench.measure",
                                    fromlist=["bench_measure"]).bench_measure(quick)  # issue 11
    details["spectrum"] = __import__("validation.bench.spectrum",
                                     fromlist=["bench_spectrum"]).bench_spectrum(quick)  # issue 10
    from validation.bench.hill import bench_hill  # issue 9

    details["hill"] = bench_hill(quick)
    ex, fl, cb = details["exudyn"], details["floquet"], details["campbell"]
    fig = {
        "exudyn.python_over_floor": float(ex["python_over_floor"]),
        "exudyn.symbolic_over_floor": float(ex["symbolic_over_floor"]),
        "exudyn.beam_over_modal": float(ex["beam_over_modal"]),
        "exudyn.ancf_over_modal": float(ex.get("ancf_over_modal", math.nan)),  # issue 16
        "exudyn.ancf_realtime_factor": float(ex.get("realtime_factor", {}).get(
            "ancf_python", math.nan)),  # simulated s per wall s, ANCF shafts (issue 16)
        "exudyn.vs_standalone": float(details["vs_standalone"]["ratio"]),
        "floquet.dense_hill_s": float(fl["dense_hill_s"]),
        "floquet.default_s": float(fl["default_s"]),
        "floquet.speedup": float(fl["speedup"]),
        "floquet.max_multiplier_error": float(fl["max_multiplier_error"]),
        "campbell.per_speed_s": float(cb["per_speed_s"]),
        "campbell.over_single": float(cb["over_single"]),
        "batch.parallel_efficiency": float(details["batch"]["efficiency"]),
        "batch.parallel_efficiency_cpu": float(details["batch"].get("efficiency_cpu", np.nan)),
        "batch.host_ceiling": float(details["batch"].get("host_efficiency", np.nan)),
        "memory.peak_mb": float(fl["peak_mb"]),
        **details["faults"]["figures"],  # floquet.long_period_*, dataset.*
        "nonlinear.over_brute_force": float(details["nonlinear"]["ratio"]),
        "identify.frequencies_s": float(details["measure"]["identify_s"]),
        "compare.per_minute_of_signal_s": float(details["measure"]["compare_s"]),
        "spectrum.steady_state_over_integration":
            float(details["spectrum"]["steady_state_over_integration"]),
        "spectrum.psd_over_montecarlo": float(details["spectrum"]["psd_over_montecarlo"]),
        **details["hill"]["figures"],  # hill.*, floquet.beam_model_s (issue 9)
    }
    ops = {"<=": lambda a, b: a <= b, ">=": lambda a, b: a >= b}
    targets = {k: bool(ops[rel](fig[k], b)) for k, rel, b in TARGETS}
    return {"figures": fig, "details": details, "targets": targets,
            "table": _table(fig, details), "quick": bool(quick),
            "seconds": time.perf_counter() - t0}
