"""The helical AMM time integration in :mod:`validation.bench.helical` (``bench helical``).

``helical.simulate_over_spur``
    :func:`validation.amm.simulate.simulate` (``gearbox-floquet simulate``'s integrator,
    :data:`DURATION` s simulated) on the helical testbed over its spur twin with the same
    66 DOF.
``helical.simulate_speedup``
    The same helical simulation with the generic evaluation of the sliced mesh law (the
    numpy ``SlicedStiffness.value`` at every right-hand side,
    :func:`validation.amm.mesh_laws.reference_evaluation`) over the reduced law of
    :func:`validation.amm.mesh_laws.law_function` (the default), measured side by side.
``helical.simulate_record_difference``
    max |x_reduced - x_generic| over the largest |x - x(0)| of the generic record (no
    target: the integrator's tolerance, rtol = 1e-7, sets it).
"""

from __future__ import annotations

import math
import time

import numpy as np

from validation.amm.drive import described_amm
from validation.amm.mesh_laws import reference_evaluation
from validation.amm.simulate import simulate

__all__ = ["DURATION", "simulate_figures"]

#: Simulated time (s) of each run.
DURATION = 0.02


def simulate_figures(helical, spur, repeat: int) -> tuple[dict, dict]:
    """``(figures, details)`` of the keys above for the gearboxes ``helical`` and ``spur``
    (minimum wall time over ``repeat`` interleaved runs of each)."""
    models = {"helical": described_amm(helical), "spur": described_amm(spur)}

    def run(key, generic=False):
        if generic:
            with reference_evaluation():
                return simulate(models[key], DURATION, dt_out=5e-5)
        return simulate(models[key], DURATION, dt_out=5e-5)

    cases = (("helical", False), ("spur", False), ("helical", True))
    times = dict.fromkeys(cases, math.inf)
    rec = {}
    for _ in range(repeat):
        for case in cases:
            t0 = time.perf_counter()
            rec[case] = run(*case)
            times[case] = min(times[case], time.perf_counter() - t0)
    x_new, x_old = rec["helical", False].x, rec["helical", True].x
    diff = float(np.max(np.abs(x_new - x_old)) / np.max(np.abs(x_old - x_old[0])))
    figures = {
        "helical.simulate_over_spur": times["helical", False] / times["spur", False],
        "helical.simulate_speedup": times["helical", True] / times["helical", False],
        "helical.simulate_record_difference": diff,
    }
    details = {
        "simulate_seconds": {"helical": times["helical", False], "spur": times["spur", False],
                             "helical_generic_law": times["helical", True]},
        "simulate_nfev": {f"{k}{'_generic_law' if g else ''}": int(r.nfev)
                          for (k, g), r in rec.items()},
        "simulate_duration_s": DURATION,
    }
    return figures, details
