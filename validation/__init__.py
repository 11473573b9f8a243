"""validation."""

from importlib.metadata import PackageNotFoundError, version

try:  # the distribution's version (pyproject.toml) is the single source
    __version__ = version("gearbox-floquet")
except PackageNotFoundError:  # a source tree that was never installed
    __version__ = "0+unknown"
del PackageNotFoundError, version
