"""Where a sweep's time went: CPU accounting of a run and its parallel efficiency.

:func:`run_accounting` gathers the parent's and the workers' CPU times of a run
(:attr:`validation.sweep.batch.SweepResult.accounting`), :func:`cpu_efficiency` estimates
the efficiency on idle cores from them by Amdahl's law, :func:`host_parallel_efficiency`
measures what the host itself allows.
"""

from __future__ import annotations

import multiprocessing
import time
from concurrent.futures import ProcessPoolExecutor

from floquet.resultstyle import ResultBunch

__all__ = ["CpuEfficiency", "cpu_usage", "run_accounting", "cpu_efficiency",
           "host_parallel_efficiency"]


def cpu_usage() -> tuple[float, float]:
    """CPU seconds (user + system) of this process and of its waited-for children."""
    try:
        import resource
    except ImportError:  # not POSIX: this process only
        return time.process_time(), float("nan")
    me = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime, kids.ru_utime + kids.ru_stime


def run_accounting(usage0, usage1, serial_cpu, rows, t_stream, wall, local,
                in_process=False, start_method=None) -> dict:
    """The :attr:`validation.sweep.batch.SweepResult.accounting` of a run (see there)."""
    workers: dict[str, dict] = {}
    for r in rows:
        w = workers.setdefault(str(r["pid"]), {"cases": 0, "case_cpu_s": 0.0,
                                               "startup_cpu_s": r["cpu_at_start_s"],
                                               "first_start_s": r["start"] - t_stream,
                                               "last_end": r["end"]})
        w["cases"] += 1
        w["case_cpu_s"] += r["cpu_s"]
        w["startup_cpu_s"] = min(w["startup_cpu_s"], r["cpu_at_start_s"])
        w["first_start_s"] = min(w["first_start_s"], r["start"] - t_stream)
        w["last_end"] = max(w["last_end"], r["end"])
    last_end = max((w.pop("last_end") for w in workers.values()), default=None)
    case_cpu = sum(r["cpu_s"] for r in rows)
    parent = usage1[0] - usage0[0]
    if in_process:  # the cases ran on the main thread: not the parent's own part
        serial_cpu = max(0.0, serial_cpu - case_cpu)
        parent = max(0.0, parent - case_cpu)
    children = usage1[1] - usage0[1] if local else float("nan")
    startup = (sum(w["startup_cpu_s"] for w in workers.values()) / len(workers)
               if local and workers else 0.0)
    exit_cpu = (max(0.0, children - case_cpu - startup * len(workers)) / len(workers)
                if local and workers else 0.0)
    return {"wall_s": wall, "parent_cpu_s": parent,
            "parent_serial_cpu_s": serial_cpu, "children_cpu_s": children,
            "case_cpu_s": case_cpu, "n_cases": len(rows), "workers": workers,
            "startup_cpu_s": startup, "exit_cpu_s": exit_cpu,
            "tail_s": (time.time() - last_end) if last_end is not None else 0.0,
            "start_method": start_method}


class CpuEfficiency(ResultBunch):
    """The Amdahl estimate of :func:`cpu_efficiency` (times in CPU seconds)."""

    UNITS = {"serial_s": "s", "parallel_s": "s", "serial_fraction": "-", "t1_est_s": "s",
             "tN_est_s": "s", "imbalance": "-", "efficiency": "-", "efficiency_balanced": "-"}


def cpu_efficiency(accounting: dict, workers: int) -> CpuEfficiency:
    """Parallel efficiency on ``workers`` idle cores estimated from a run's CPU times
    (:attr:`SweepResult.accounting`), by Amdahl's law: independent of other load on the
    host, unlike the wall-clock ratio.

    The serial part ``S`` is what does not shrink with more workers: one worker's start-up
    and exit (every worker pays them, at the same time) and the parent's CPU (set-up,
    receiving the results, writing the files; counted as serial although on a machine
    with a core to spare it overlaps the workers).  The parallel part ``P`` is the cases' CPU.
    ``t1 = S + P``; ``tN = S + max_i P_i`` with the run's own split of the cases over its
    workers when it had ``workers`` of them (load imbalance included), else ``P / workers``.

    Returns
    -------
    CpuEfficiency
        A dict with attribute access: ``serial_s``, ``parallel_s``, ``serial_fraction`` =
        S / (S + P), ``t1_est_s``, ``tN_est_s``, ``imbalance`` = max_i P_i / (P / workers),
        ``efficiency`` = t1 / (workers tN), ``efficiency_balanced`` (the same with
        P / workers).
    """
    a = accounting
    serial = a["startup_cpu_s"] + a["exit_cpu_s"] + a["parent_cpu_s"]
    par = a["case_cpu_s"]
    split = [w["case_cpu_s"] for w in a["workers"].values()]
    biggest = max(split) if len(split) == workers else par / workers
    t1, tn = serial + par, serial + biggest
    balanced = serial + par / workers
    nan = float("nan")
    return CpuEfficiency({
        "serial_s": serial, "parallel_s": par,
        "serial_fraction": serial / t1 if t1 > 0 else nan,
        "t1_est_s": t1, "tN_est_s": tn,
        "imbalance": biggest / (par / workers) if par > 0 else nan,
        "efficiency": t1 / (workers * tn) if tn > 0 else nan,
        "efficiency_balanced": t1 / (workers * balanced) if balanced > 0 else nan})


def _spin(n: int) -> int:
    s = 0
    for i in range(n):
        s += i * i
    return s


def host_parallel_efficiency(workers: int = 2, seconds: float = 1.0) -> float:
    """Efficiency of ``workers`` processes running a pure-Python busy loop vs one.

    A control for :func:`parallel_efficiency`: on a host whose cores are busy with
    other work it is well below 1, and no executor can do better than it.  (With Linux
    scheduler autogroups, ``/proc/sys/kernel/sched_autogroup_enabled``, CPU time is shared
    per session: while another session keeps the cores busy, a sweep gets its share and
    extra worker processes do not add to it; the control then reads about 0.5.)
    """
    t = time.perf_counter()
    _spin(200_000)
    n = max(100_000, int(200_000 * seconds / max(time.perf_counter() - t, 1e-6) / 2))
    ctx = multiprocessing.get_context("spawn")
    times = {}
    for w in (1, workers):
        with ProcessPoolExecutor(max_workers=w, mp_context=ctx) as ex:
            list(ex.map(_spin, [1000] * w))  # start the processes first
            t = time.perf_counter()
            list(ex.map(_spin, [n] * (2 * workers)))
            times[w] = time.perf_counter() - t
    return times[1] / (workers * times[workers])
