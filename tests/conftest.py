"""Test-session setup: single-threaded BLAS/OpenMP before numpy is imported.

On a shared machine a multi-threaded BLAS oversubscribes the cores (the floquet tests took
176 s with the default threads vs 32-50 s with one thread).  ``setdefault`` keeps an explicit
choice made in the environment.  pytest imports this file before any test module, so the
variables are set before numpy loads its BLAS.
"""

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
