"""Sensor names a measured channel may name (those of ``gearbox-floquet spectrum``,
:mod:`models.sensors`), the quantity each measures, and its rows in the AMM model.

:func:`sensor_row` gives rows ``(c_x, c_v)`` (n,) and the derivative order ``d`` such that
the sensor's signal in the linear model at mean mesh stiffness is
``c_x @ x^(d) + c_v @ x^(d+1)`` (the same rows as :func:`models.sensors.amm_outputs`, with
the mesh force at its mean stiffness).
"""

from __future__ import annotations

import numpy as np

from models.sensors import HOUSING_MASS_KG, Sensor, resolve, sensors
from validation.measure.description import UNITS, Measurement, MeasurementError

__all__ = ["QUANTITY", "sensor_catalogue", "sensor_quantity", "sensor_row", "check_sensors"]

#: Quantity (a key of :data:`validation.measure.description.UNITS`) of each sensor kind.
QUANTITY = {
    "angular_velocity": "angular_velocity",
    "displacement": "displacement",
    "velocity": "velocity",
    "acceleration": "acceleration",
    "mesh_deflection": "displacement",
    "mesh_force": "force",
    "bearing_force": "force",
    "housing_acceleration": "acceleration",
}


def sensor_catalogue(gb) -> dict[str, Sensor]:
    """All sensors of a gearbox description by name (:func:`models.sensors.sensors`)."""
    return {s.name: s for s in sensors(gb)}


def sensor_quantity(sensor: Sensor) -> str:
    """The measured quantity of a sensor: a key of
    :data:`validation.measure.description.UNITS` (``"force"`` for a mesh force, ...)."""
    return QUANTITY[sensor.kind]


def sensor_row(amm, name: str, housing_mass_kg: float | None = None):
    """Rows ``(c_x, c_v)`` (n,) and derivative order ``d`` of a sensor (see the module
    docstring)."""
    s = resolve(amm.gearbox, [name])[0]
    n = amm.n
    cx, cv = np.zeros(n), np.zeros(n)
    d = "yz".index(s.direction) if s.direction else 0
    if s.kind == "angular_velocity":
        cx[amm.index(f"theta.{s.target}")] = 1.0
        return cx, cv, 1
    if s.kind in ("displacement", "velocity", "acceleration"):
        cx[:] = amm.gear_translation_rows(s.target)[d]
        return cx, cv, {"displacement": 0, "velocity": 1, "acceleration": 2}[s.kind]
    if s.kind == "mesh_deflection":
        return amm.W[s.index].copy(), cv, 0
    if s.kind == "mesh_force":
        w = amm.W[s.index]
        return amm.mesh_models[s.index].mean * w, amm.mesh_damping[s.index] * w, 0
    kr, cr = amm.bearing_force_rows(s.index)
    scale = 1.0
    if s.kind == "housing_acceleration":
        scale = 1.0 / (HOUSING_MASS_KG if housing_mass_kg is None else housing_mass_kg)
    return scale * kr[d], scale * cr[d], 0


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
        quantity = sensor_quantity(s)
        if UNITS[ch.unit][0] != quantity:
            fits = [u for u, (q, _) in UNITS.items() if q == quantity]
            raise MeasurementError(f"{ch.where}.unit", ch.unit,
                                   f"a unit of {quantity.replace('_', ' ')} for sensor "
                                   f"{s.name!r} ({', '.join(fits)})")
