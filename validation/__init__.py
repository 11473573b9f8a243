"""validation."""

import os as _os

# One BLAS thread unless the user chose otherwise, set before numpy is first imported (the
# command line always enters here): multithreaded BLAS was up to 70x slower on the shared
# 2-core machines, and V7's period-doubling branch switch misses the stable 2T branch with
# multithreaded round-off (found running the README's main job on a fresh machine).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    _os.environ.setdefault(_var, "1")
del _var, _os

from importlib.metadata import PackageNotFoundError, version  # noqa: E402

try:  # the distribution's version (pyproject.toml) is the single source
    __version__ = version("gearbox-floquet")
except PackageNotFoundError:  # a source tree that was never installed
    __version__ = "0+unknown"
del PackageNotFoundError, version
