"""Sensor names a measured channel may name, their quantity, and their rows in the AMM model.

The names are those of ``gearbox-floquet simulate`` (:func:`validation.analyses.simulate_data`)
plus accelerations, all built from the gearbox's own gear, bearing and mesh names:

=================================  ==================  =========================================
name                               quantity            what
=================================  ==================  =========================================
``GEAR.angular_velocity``          angular_velocity    gear's torsional vibration rate (rad/s)
``GEAR.y``, ``GEAR.z``             displacement        gear-centre translation (m)
``GEAR.acceleration_y`` / ``_z``   acceleration        gear-centre acceleration (m/s^2)
``BEARING.force_y`` / ``_z``       force               force the bearing transmits (N), spring
``BEARING.acceleration_y`` / _z    acceleration        shaft at the bearing (housing is rigid in
                                                       the model: the journal's acceleration)
``MESH.deflection``                displacement        along the line of action (m)
``MESH.force``                     force               mesh spring force at mean stiffness (N)
=================================  ==================  =========================================

:func:`sensor_row` gives the row ``c`` (n,) and the time-derivative order ``d`` such that the
sensor's signal is ``c @ x^(d)`` in the linear model (bearing and mesh forces: the spring part
at mean stiffness).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .description import UNITS, Measurement, MeasurementError

__all__ = ["Sensor", "sensor_catalogue", "sensor_row", "check_sensors"]


@dataclass(frozen=True)
class Sensor:
    name: str
    quantity: str  # a quantity of validation.measure.description.UNITS
    unit: str  # SI unit


_SI = {"acceleration": "m/s^2", "velocity": "m/s", "displacement": "m", "force": "N",
       "angular_velocity": "rad/s", "angle": "rad"}


def sensor_catalogue(gb) -> dict[str, Sensor]:
    """All sensor names of a gearbox description, in a stable order."""
    out: dict[str, Sensor] = {}

    def add(name, q):
        out[name] = Sensor(name, q, _SI[q])

    for g in gb.gears:
        add(f"{g.name}.angular_velocity", "angular_velocity")
        add(f"{g.name}.y", "displacement")
        add(f"{g.name}.z", "displacement")
        add(f"{g.name}.acceleration_y", "acceleration")
        add(f"{g.name}.acceleration_z", "acceleration")
    for i, b in enumerate(gb.bearings):
        label = b.name or f"bearing{i}"
        add(f"{label}.force_y", "force")
        add(f"{label}.force_z", "force")
        add(f"{label}.acceleration_y", "acceleration")
        add(f"{label}.acceleration_z", "acceleration")
    for m in gb.meshes:
        add(f"{m.name}.deflection", "displacement")
        add(f"{m.name}.force", "force")
    return out


def sensor_row(amm, name: str) -> tuple[np.ndarray, int]:
    """Row ``c`` (n,) and derivative order ``d``: the sensor's signal is ``c @ x^(d)``.

    Parameters
    ----------
    amm : validation.amm.AMMModel
    name : str
        A name of :func:`sensor_catalogue`.
    """
    gb = amm.gearbox
    obj, _, what = name.rpartition(".")
    gears = {g.name for g in gb.gears}
    bearings = {(b.name or f"bearing{i}"): i for i, b in enumerate(gb.bearings)}
    meshes = list(amm.mesh_names)
    plane = {"y": 0, "z": 1, "acceleration_y": 0, "acceleration_z": 1,
             "force_y": 0, "force_z": 1}
    if obj in gears:
        if what == "angular_velocity":
            c = np.zeros(amm.n)
            c[amm.index(f"theta.{obj}")] = 1.0
            return c, 1
        if what in plane:
            return amm.gear_translation_rows(obj)[plane[what]], 2 if "acc" in what else 0
    if obj in bearings and what in plane:
        i = bearings[obj]
        if what.startswith("force"):
            return amm.bearing_force_rows(i)[0][plane[what]], 0
        b = gb.bearings[i]
        return amm._point_rows(b.shaft, b.position)[plane[what]], 2
    if obj in meshes and what in ("deflection", "force"):
        i = meshes.index(obj)
        k = amm.mesh_models[i].mean if what == "force" else 1.0
        return k * amm.W[i], 0
    raise ValueError(f"sensor = {name!r}: expected a sensor of the gearbox "
                     f"(e.g. {', '.join(list(sensor_catalogue(gb))[:4])}, ...)")


def check_sensors(meas: Measurement, gb) -> None:
    """Every vibration channel names a known sensor in a unit of its quantity."""
    cat = sensor_catalogue(gb)
    for ch in meas.vibration_channels:
        s = cat.get(ch.sensor)
        if s is None:
            near = [k for k in cat if k.split(".")[0] == str(ch.sensor).split(".")[0]]
            hint = ", ".join(near[:6] or list(cat)[:6])
            raise MeasurementError(f"{ch.where}.sensor", ch.sensor,
                                   f"a sensor of gearbox {gb.name!r} ({hint}, ...)")
        if UNITS[ch.unit][0] != s.quantity:
            fits = [u for u, (q, _) in UNITS.items() if q == s.quantity]
            raise MeasurementError(f"{ch.where}.unit", ch.unit,
                                   f"a unit of {s.quantity.replace('_', ' ')} for sensor "
                                   f"{s.name!r} ({', '.join(fits)})")
