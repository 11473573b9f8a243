"""Test-session setup: single-threaded BLAS/OpenMP before numpy is imported.

On a shared machine a multi-threaded BLAS oversubscribes the cores (the floquet tests took
176 s with the default threads vs 32-50 s with one thread).  ``setdefault`` keeps an explicit
choice made in the environment.  pytest imports this file before any test module, so the
variables are set before numpy loads its BLAS.
"""

import os

import pytest

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")


@pytest.fixture(scope="module")
def faulted_toml(tmp_path_factory):
    """The testbed description with a 1 mm root crack on tooth 0 of gear 1, as a file."""
    from models import testbed
    from models.description.gearbox import dumps_gearbox

    path = tmp_path_factory.mktemp("faulted") / "g.toml"
    path.write_text(dumps_gearbox(testbed()) + '\n[[faults]]\ngear = "gear1"\n'
                    'type = "crack"\ntooth = 0\ndepth = 1.0e-3\n')
    return path
