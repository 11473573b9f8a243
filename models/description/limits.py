"""Magnitudes and name rules of a gearbox description, shared by the loader and its checks."""

from __future__ import annotations

import re

__all__ = [
    "MAX_LENGTH",
    "MAX_DIAMETER",
    "YOUNGS_RANGE",
    "DENSITY_RANGE",
    "MAX_MESH_STIFFNESS",
    "MAX_INERTIA",
    "MIN_INERTIA",
    "MIN_SPRING",
    "MAX_TORQUE",
    "MAX_SPEED_RPM",
    "MAX_TIME_S",
    "MAX_TEETH",
    "MIN_TEETH",
    "MAX_LOAD_PER_FACE",
    "NAME_PATTERN",
    "RESERVED_GEAR_NAMES",
]

# Magnitudes beyond which a value cannot describe a gearbox (refused).  Loose on purpose:
# tests and studies use 1e-6 N/m bearings for free ends and E = 2e17 Pa for rigid shafts.
MAX_LENGTH = 100.0  # m: shafts, positions
MAX_DIAMETER = 10.0  # m: shaft diameters, face widths, modules, base radii
YOUNGS_RANGE = (1e5, 1e20)  # Pa (rubber to "rigid" idealisations)
DENSITY_RANGE = (10.0, 1e5)  # kg/m^3 (foam to beyond osmium)
MAX_MESH_STIFFNESS = 1e12  # N/m (the ISO 6336 value is ~1e10 per m of face width)
MAX_INERTIA = 1e9  # kg m^2, and kg for masses
MIN_INERTIA = 1e-9  # kg m^2 and kg (tests use 1e-9 kg gears as "negligible"; 1e-300 is noise)
MIN_SPRING = 1e-9  # N/m, N m/rad (1e-6 N/m bearings emulate free ends; 1e-300 divides by 0)
MAX_TORQUE = 1e9  # N m
MAX_SPEED_RPM = 1e6
MAX_TIME_S = 1e7
MAX_TEETH = 10000
MIN_TEETH = 5
MAX_LOAD_PER_FACE = 1e8  # N/m (1e5 N/mm: no tooth carries that; ~1e5-1e6 N/m is usual)
NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]{0,63}")
RESERVED_GEAR_NAMES = ("motor", "load")  # torsional DOFs theta.motor, theta.load
