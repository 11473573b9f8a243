"""Gearbox description, embedded testbed, mesh stiffness, backlash and Exudyn builders."""

from importlib.metadata import PackageNotFoundError, version

from models.description import (
    DescriptionError,
    Gearbox,
    dumps_gearbox,
    gearbox_from_dict,
    gearbox_to_dict,
    load_gearbox,
    loads_gearbox,
    with_value,
)
from models.testbed import testbed

try:  # the distribution's version (pyproject.toml) is the single source
    __version__ = version("gearbox-floquet")
except PackageNotFoundError:  # a source tree that was never installed
    __version__ = "0+unknown"
del PackageNotFoundError, version

__all__ = [
    "DescriptionError",
    "Gearbox",
    "dumps_gearbox",
    "gearbox_from_dict",
    "gearbox_to_dict",
    "load_gearbox",
    "loads_gearbox",
    "testbed",
    "with_value",
]
