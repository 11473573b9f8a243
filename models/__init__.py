"""Gearbox description, embedded testbed, mesh stiffness, backlash and Exudyn builders."""

from .description import (
    DescriptionError,
    Gearbox,
    dumps_gearbox,
    gearbox_from_dict,
    gearbox_to_dict,
    load_gearbox,
    loads_gearbox,
    with_value,
)
from .testbed import testbed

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
