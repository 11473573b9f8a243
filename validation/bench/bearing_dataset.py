"""Benchmark of bearing-fault dataset generation: the compiled bearing law against the numpy
reference, side by side in one run.

The dataset cases are those of the ``bearing_dataset`` sweep
(:func:`validation.sweep.bearing_dataset.bearing_dataset_case` at its defaults: 0.5 s records
at 12 kHz, integrator ``rtol = 1e-6``) on the description of ``examples/bearing_6205.toml``
(the testbed with an SKF 6205 at ``input-motor-side``), with the example sweep's options (10
deg spalls, 1 % cage slip, 0.05 m/s^2 sensor noise): an outer-race, an inner-race and a
rolling-element spall of 20 um and the healthy bearing. Each is run with the compiled law
(:mod:`validation.amm.rolling_kernel`, the default) and with the numpy law
(``compiled=False``), the same equations.

``bearing.fault_record_s``, ``bearing.fault_record_cpu_s``
    Wall and CPU time (s) of one 0.5 s record (0.05 s with ``quick``) of
    :func:`validation.amm.rolling.simulate_bearing_fault` at its defaults (outer-race spall
    20 um x 10 deg, 20 kHz, ``rtol = 1e-7``), compiled law, in this process.
``bearing.fault_record_numpy_cpu_s``, ``bearing.law_speedup_cpu``
    The same record with the numpy law: its CPU time and numpy over compiled.
``bearing.dataset_cases_per_hour``
    ``4 x 3600 / wall`` of the 4 dataset cases on 2 worker processes, compiled law. The
    issue's target: a 100-case dataset on 2 cores in under 10 minutes, >= 600 cases per hour.
``bearing.dataset_parallel_efficiency``
    ``sum of the 4 cases' own wall times (each measured in its worker) / (2 x dataset
    wall)``: 1 when the two workers never wait nor slow each other (the pool's start-up,
    numba's import and cache load included, and the imbalance of 4 cases over 2 workers;
    other load slows the cases too).
``bearing.dataset_cases_per_hour_dedicated``
    ``2 x 3600 / mean CPU time of a case`` (each case's process CPU time in its worker): the
    rate on two cores with nothing else running, the figure the wall rate tends to on an idle
    machine.
``bearing.dataset_numpy_cases_per_hour``, ``bearing.dataset_speedup``
    The same 4 cases with the numpy law on 2 workers, and the compiled over numpy rate.
``bearing.dataset_unfiltered_cases_per_hour``, ``bearing.antialias_cost_cpu``
    The same 4 cases (compiled law) sampled without the anti-alias filter
    (``oversample=1``: the integrator's output at ``fs``, the records before the filter) on
    2 workers, and the filtered over unfiltered mean CPU time of a case (the filtered path
    integrates ``2 filter_margin`` = 10.8 ms more per record and outputs 4 x the samples).
``bearing.load_average``
    The 1-minute load average of the machine at the end of the measurement (2 cores: above
    2 the cases share their cores with other work).
"""

from __future__ import annotations

import os
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from validation.amm.rolling import simulate_bearing_fault

__all__ = ["bench_bearing_dataset", "TARGETS", "CASES"]

TARGETS = (("bearing.dataset_cases_per_hour", ">=", 600.0),
           ("bearing.dataset_parallel_efficiency", ">=", 0.8))

#: the 4 cases: spall location and depth (m; 0: healthy)
CASES = (("outer", 20e-6), ("inner", 20e-6), ("element", 20e-6), ("outer", 0.0))
#: the example sweep's options (examples/bearing_dataset.toml)
OPTIONS = {"bearing": "input-motor-side", "width_deg": 10.0, "slip_percent": 1.0,
           "noise_rms": 0.05}
_EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "bearing_6205.toml"
_WARM: set = set()  # the laws a worker has run once


def _record(location, duration: float, compiled: bool) -> tuple[float, float]:
    """Wall and CPU time (s) of one :func:`simulate_bearing_fault` record."""
    tic, cpu = time.perf_counter(), time.process_time()
    simulate_bearing_fault(location=location, duration=duration, compiled=compiled)
    return time.perf_counter() - tic, time.process_time() - cpu


def _case(case, duration: float, compiled: bool, oversample: int = 4) -> tuple[float, float]:
    """Wall and CPU time (s) of one dataset case (module docstring), run where called."""
    from models.description import load_gearbox
    from validation.sweep.bearing_dataset import bearing_dataset_case

    if compiled not in _WARM:  # imports, numba's compiled cache: the worker's start-up
        simulate_bearing_fault(location="outer", duration=0.002, compiled=compiled)
        _WARM.add(compiled)
    gb = load_gearbox(_EXAMPLE)
    tic, cpu = time.perf_counter(), time.process_time()
    bearing_dataset_case(gb, location=case[0], fault_size=case[1], duration=duration,
                         compiled=compiled, oversample=oversample, **OPTIONS)
    return time.perf_counter() - tic, time.process_time() - cpu


def _dataset(duration: float, compiled: bool, workers: int, oversample: int = 4) -> dict:
    tic = time.perf_counter()
    with ProcessPoolExecutor(max_workers=workers) as pool:
        times = list(pool.map(_case, CASES, [duration] * len(CASES),
                              [compiled] * len(CASES), [oversample] * len(CASES)))
    wall = time.perf_counter() - tic
    cpu = [c for _, c in times]
    return {"wall": wall, "case_wall": [w for w, _ in times], "case_cpu": cpu,
            "per_hour": len(CASES) * 3600.0 / wall,
            "efficiency": sum(w for w, _ in times) / (workers * wall),
            "dedicated": workers * 3600.0 / (sum(cpu) / len(cpu))}


def bench_bearing_dataset(quick: bool = False, workers: int = 2) -> dict:
    """One record compiled and numpy in this process, then the 4-case dataset on ``workers``
    processes: compiled, compiled without the anti-alias filter, and numpy (module
    docstring).

    Returns
    -------
    dict
        ``figures`` (``bearing.*`` of the module docstring), ``compiled``, ``unfiltered``
        and ``numpy`` (per dataset: ``wall``, ``case_wall``, ``case_cpu`` (s),
        ``per_hour``, ``efficiency``, ``dedicated``), ``load_average`` (1, 5, 15 min at the
        start and at the end), ``duration_s``, ``workers``.
    """
    duration = 0.05 if quick else 0.5
    load0 = os.getloadavg()
    simulate_bearing_fault(location="outer", duration=0.002)  # compile / load the cache
    one, one_cpu = _record("outer", duration, True)
    _, ref_cpu = _record("outer", duration, False)
    comp = _dataset(duration, True, workers)
    plain = _dataset(duration, True, workers, oversample=1)
    ref = _dataset(duration, False, workers)
    load1 = os.getloadavg()
    return {"figures": {"bearing.fault_record_s": one, "bearing.fault_record_cpu_s": one_cpu,
                        "bearing.fault_record_numpy_cpu_s": ref_cpu,
                        "bearing.law_speedup_cpu": ref_cpu / one_cpu,
                        "bearing.dataset_cases_per_hour": comp["per_hour"],
                        "bearing.dataset_parallel_efficiency": comp["efficiency"],
                        "bearing.dataset_cases_per_hour_dedicated": comp["dedicated"],
                        "bearing.dataset_numpy_cases_per_hour": ref["per_hour"],
                        "bearing.dataset_speedup": comp["per_hour"] / ref["per_hour"],
                        "bearing.dataset_unfiltered_cases_per_hour": plain["per_hour"],
                        "bearing.antialias_cost_cpu": (sum(comp["case_cpu"])
                                                       / sum(plain["case_cpu"])),
                        "bearing.load_average": load1[0]},
            "compiled": comp, "unfiltered": plain, "numpy": ref,
            "load_average": (load0, load1),
            "duration_s": duration, "workers": workers}
