"""The gearbox description: schema, loading from TOML or a dict, checks, TOML text.

Modules, from the bottom up (each imports only those above it in this list, and
:mod:`models.gears` imports only the first two):

* :mod:`~models.description.errors`: :class:`DescriptionError`, :class:`DescriptionWarning`;
* :mod:`~models.description.schema`: the frozen dataclasses and their plain-dict form;
* :mod:`~models.description.limits`: magnitudes and name rules;
* :mod:`~models.description.parse`: reading a dict into the schema, field by field;
* :mod:`~models.description.checks`: checks across fields and the gear physics (these use
  :mod:`models.gears`);
* :mod:`~models.description.loading`: TOML and dicts in, :func:`with_value`,
  :func:`field_units`;
* :mod:`~models.description.writing`: :func:`dumps_gearbox`.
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
