"""The public names of the gearbox description, kept importable from this module's path.

The description was one module of this name; it is now split by role in
:mod:`models.description` (schema, parse, checks, loading, writing).  New code imports from
:mod:`models.description`.
"""

from models.description.errors import DescriptionError, DescriptionWarning
from models.description.loading import (
    field_units,
    gearbox_from_dict,
    load_gearbox,
    loads_gearbox,
    with_value,
)
from models.description.schema import (
    Bearing,
    Gear,
    Gearbox,
    Load,
    Mesh,
    MeshStiffness,
    Motor,
    Operating,
    Shaft,
    SpeedProfile,
    gearbox_to_dict,
)
from models.description.writing import dumps_gearbox

__all__ = [
    "DescriptionError",
    "DescriptionWarning",
    "Shaft",
    "Bearing",
    "Gear",
    "MeshStiffness",
    "Mesh",
    "Motor",
    "Load",
    "SpeedProfile",
    "Operating",
    "Gearbox",
    "load_gearbox",
    "loads_gearbox",
    "gearbox_from_dict",
    "gearbox_to_dict",
    "dumps_gearbox",
    "with_value",
    "field_units",
]
