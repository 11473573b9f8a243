"""The dense Hill solve of the floquet benchmark, in a process of its own so that its peak
memory is its own: ``python -m validation.bench.dense_hill H`` prints one JSON line
(:func:`dense_hill`)."""

from __future__ import annotations

import json
import resource
import sys
import time

import numpy as np

from floquet import hill
from validation.bench.systems import testbed_system

__all__ = ["dense_hill", "main"]


def dense_hill(harmonics: int) -> dict:
    """Dense Hill solve of :func:`validation.bench.systems.testbed_system` at ``harmonics``.

    Returns
    -------
    dict
        ``seconds`` (the solve's wall time, s), ``peak_mb`` (peak RSS of this process after
        the solve, MiB), ``base_mb`` (before it), ``hill_size``, ``success``, ``mu`` (the
        multipliers as ``[re, im]`` pairs).
    """
    system = testbed_system()
    base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    t = time.perf_counter()
    res = hill(system, harmonics=harmonics, method="dense")
    dt = time.perf_counter() - t
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    mu = [[float(z.real), float(z.imag)] for z in np.asarray(res.multipliers)]
    return {"seconds": dt, "peak_mb": peak, "base_mb": base, "hill_size": res.hill_size,
            "success": bool(res.success), "mu": mu}


def main(argv=None) -> None:
    """Print :func:`dense_hill` of ``argv[0]`` harmonics as one JSON line."""
    argv = sys.argv[1:] if argv is None else argv
    print(json.dumps(dense_hill(int(argv[0]))))


if __name__ == "__main__":
    main()
