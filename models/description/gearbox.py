"""Gearbox description: frozen dataclasses, checked when loaded from TOML or a dict.

Units are SI throughout (m, kg, N, s, rad) except where a field name says otherwise
(``speed_rpm``, ``pressure_angle_deg``, ``center_angle_deg``).

Every field is checked at load time; an invalid value raises :class:`DescriptionError`
(a ``ValueError``) whose one-line message names the field path, the value and what was
expected, e.g. ``shafts[1].length = -0.3: expected a number > 0 (m)``.  Unknown keys are
refused by name.  Besides the types and signs, what cannot be a gearbox is refused
(non-finite or absurd magnitudes, a shaft without two distinct bearings, a contact ratio
below 1, a backlash wider than a tooth, ...) and what is legal but implausible gives a
:class:`DescriptionWarning` with the likely fix (``module = 2 m: ... did you mean
0.002?``); ``docs/reliability.md`` lists them all.  Names of shafts, gears, meshes and
bearings are unique and made of letters, digits, ``_`` and ``-`` (they become column
names and description paths).  Variants are made with :func:`dataclasses.replace` or
:func:`with_value` (dotted paths as written by ``gearbox-floquet config``).
"""

from __future__ import annotations

import contextvars
import dataclasses
import difflib
import math
import re
import tomllib
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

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


class DescriptionError(ValueError):
    """An invalid gearbox description; the message names the field path and value."""

    def __init__(self, path: str, value: Any, expected: str):
        self.path = path
        self.value = value
        self.expected = expected
        super().__init__(f"{path} = {value!r}: expected {expected}")


class DescriptionWarning(UserWarning):
    """A legal but implausible value; the message names the field and the likely fix."""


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
# --------------------------------------------------------------------------- checks
# While :func:`field_units` runs, the checks below record the unit they name for each path:
# the loader's own ``unit=`` arguments are the one table of units ("-": dimensionless).
_UNIT_LOG: contextvars.ContextVar[dict | None] = contextvars.ContextVar("_UNIT_LOG",
                                                                       default=None)


def _record_unit(path, unit):
    log = _UNIT_LOG.get()
    if log is not None:
        log[path] = unit or "-"


def _num(path, v, *, gt=None, ge=None, le=None, lt=None, unit=""):
    _record_unit(path, unit)
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise DescriptionError(path, v, f"a finite number{f' ({unit})' if unit else ''}")
    cond = []
    if gt is not None:
        cond.append(f"> {gt:g}")
    if ge is not None:
        cond.append(f">= {ge:g}")
    if lt is not None:
        cond.append(f"< {lt:g}")
    if le is not None:
        cond.append(f"<= {le:g}")
    ok = (
        (gt is None or v > gt)
        and (ge is None or v >= ge)
        and (lt is None or v < lt)
        and (le is None or v <= le)
    )
    if not ok:
        raise DescriptionError(
            path, v, f"a number {' and '.join(cond)}{f' ({unit})' if unit else ''}"
        )
    return float(v)


def _int(path, v, *, ge=1):
    _record_unit(path, "-")
    if isinstance(v, bool) or not isinstance(v, int) or v < ge:
        raise DescriptionError(path, v, f"an integer >= {ge}")
    return int(v)


def _str(path, v, choices=None):
    if not isinstance(v, str) or not v:
        raise DescriptionError(path, v, "a non-empty string")
    if choices is not None and v not in choices:
        raise DescriptionError(path, v, f"one of {', '.join(repr(c) for c in choices)}")
    return v


def _name(path, v):
    """A name that becomes a column name and a description path: a safe character set."""
    _str(path, v)
    if not NAME_PATTERN.fullmatch(v):
        raise DescriptionError(path, v, "a name of letters, digits, '_' and '-' (starting "
                               "with a letter or digit, at most 64 characters)")
    return v


def _opt(fn, path, v, **kw):
    return None if v is None else fn(path, v, **kw)


def _table(path, d, cls):
    if not isinstance(d, dict):
        raise DescriptionError(path, d, "a table")
    names = {f.name for f in dataclasses.fields(cls)}
    for key in d:
        if key not in names:
            close = difflib.get_close_matches(str(key), sorted(names), n=1)
            hint = f"did you mean {close[0]!r}? " if close else ""
            raise DescriptionError(
                f"{path}.{key}" if path else key,
                d[key],
                f"a known key ({hint}known: {', '.join(sorted(names))})",
            )
    return d


# --------------------------------------------------------------------------- classes
@dataclass(frozen=True)
class Shaft:
    """A solid circular shaft; its axis runs along x from 0 to ``length``.

    Bending in the Y and Z planes is elastic (assumed modes or beam elements); torsion
    between the points where gears, motor or load attach is lumped (``G J / spacing``)
    unless ``torsional_stiffness`` overrides the whole shaft's lumped value.
    """

    name: str
    length: float  # m
    diameter: float  # m
    density: float = 7850.0  # kg/m^3
    youngs_modulus: float = 2.1e11  # Pa
    shear_modulus: float | None = None  # Pa; from Poisson's ratio when None
    poissons_ratio: float = 0.3
    torsional_stiffness: float | None = None  # N m/rad, overrides G J / spacing
    torsional_damping: float = 0.0  # N m s/rad, per lumped torsion spring

    @property
    def area(self) -> float:
        return math.pi * self.diameter**2 / 4

    @property
    def second_moment(self) -> float:
        """Area moment of inertia I (m^4)."""
        return math.pi * self.diameter**4 / 64

    @property
    def polar_moment(self) -> float:
        """Polar area moment J (m^4)."""
        return math.pi * self.diameter**4 / 32

    @property
    def shear_modulus_value(self) -> float:
        if self.shear_modulus is not None:
            return self.shear_modulus
        return self.youngs_modulus / (2 * (1 + self.poissons_ratio))


@dataclass(frozen=True)
class Bearing:
    """Point spring-damper between a shaft and the (rigid) housing, in Y and Z."""

    shaft: str
    position: float  # m along the shaft
    stiffness_y: float  # N/m
    stiffness_z: float  # N/m
    damping_y: float = 0.0  # N s/m
    damping_z: float = 0.0  # N s/m
    name: str = ""


@dataclass(frozen=True)
class Gear:
    """A spur gear, rigid, lumped at ``position`` on its shaft.

    Give ``module`` (m) or ``base_radius`` (m).  Mass and inertias default to a solid
    steel disc of the pitch diameter and the face width with the shaft's bore removed.
    """

    name: str
    shaft: str
    position: float  # m along the shaft
    teeth: int
    face_width: float  # m
    module: float | None = None  # m
    base_radius: float | None = None  # m
    pressure_angle_deg: float = 15.5
    addendum_coefficient: float = 1.0
    profile_shift: float = 0.0
    density: float | None = None  # kg/m^3, shaft's when None
    mass: float | None = None  # kg
    polar_inertia: float | None = None  # kg m^2 about the shaft axis
    diametral_inertia: float | None = None  # kg m^2 about a diameter (tilt)

    @property
    def pressure_angle(self) -> float:
        return math.radians(self.pressure_angle_deg)

    @property
    def module_value(self) -> float:
        if self.module is not None:
            return self.module
        return 2 * self.base_radius / (self.teeth * math.cos(self.pressure_angle))

    @property
    def pitch_radius(self) -> float:
        return self.module_value * self.teeth / 2

    @property
    def base_radius_value(self) -> float:
        if self.base_radius is not None:
            return self.base_radius
        return self.pitch_radius * math.cos(self.pressure_angle)

    @property
    def tip_radius(self) -> float:
        return self.pitch_radius + self.module_value * (
            self.addendum_coefficient + self.profile_shift
        )


@dataclass(frozen=True)
class MeshStiffness:
    """Mesh stiffness model along the line of action (N/m).

    ``model``: ``constant`` (``mean``), ``sinusoidal`` (``mean * (1 + variation cos 2 pi p)``
    at mesh phase p in cycles), ``rectangular`` (the number of tooth pairs in contact
    switches between floor(eps) and floor(eps)+1 with the contact ratio eps; per-pair
    stiffness ``mean / eps`` unless ``low`` and ``high`` are given), ``tabulated``
    (``samples`` over one mesh cycle, periodic linear interpolation).  ``mean = None``
    takes ISO 6336-1 method B (see :mod:`models.gears.iso6336`).
    """

    model: str = "sinusoidal"
    mean: float | None = None  # N/m
    variation: float = 0.0  # relative amplitude, sinusoidal
    low: float | None = None  # N/m, rectangular
    high: float | None = None  # N/m, rectangular
    contact_ratio: float | None = None  # override of the geometric value
    samples: tuple[float, ...] | None = None  # N/m, tabulated, equally spaced in phase


MESH_STIFFNESS_MODELS = ("constant", "sinusoidal", "rectangular", "tabulated", "potential_energy")


@dataclass(frozen=True)
class Mesh:
    """An external spur-gear mesh; ``driver`` drives ``driven``.

    ``center_angle_deg`` is the direction of the line of centres from the driver's shaft
    to the driven shaft in the housing's Y-Z plane, measured from +Y towards +Z.
    Backlash (Eqs. 10-11): total ``backlash`` (m), half of it is u_c; ``stiffness_ratio``
    is lambda, the relative stiffness inside the dead zone.  Damping: ``damping`` (N s/m)
    or ``damping_ratio`` of the gear pair's torsional mode at mean stiffness.
    """

    name: str
    driver: str
    driven: str
    stiffness: MeshStiffness = field(default_factory=MeshStiffness)
    damping: float | None = None  # N s/m
    damping_ratio: float | None = None
    backlash: float = 0.0  # m, total
    stiffness_ratio: float = 0.0  # lambda
    center_angle_deg: float = 0.0


@dataclass(frozen=True)
class Motor:
    """Drive motor: rotor inertia coupled to a shaft point by a torsional coupling.

    ``drive = "speed"`` prescribes the motor speed (the motor's vibration angle is held at
    zero); ``"torque"`` applies the torque that balances the load torque.
    ``rotation`` is the motor shaft's nominal sense about the housing's +x axis (the shaft
    axis, right-hand rule): ``"positive"`` or ``"negative"``; it sets every shaft's sense
    and so the side of each tooth flank in contact (see :mod:`models.gears.geometry`).
    """

    inertia: float  # kg m^2
    shaft: str
    position: float = 0.0  # m along the shaft
    coupling_stiffness: float = 1.0e4  # N m/rad
    coupling_damping: float = 0.0  # N m s/rad
    drive: str = "speed"
    rotation: str = "positive"


@dataclass(frozen=True)
class Load:
    """Load (brake) inertia coupled to a shaft point; ``torque`` resists the rotation."""

    inertia: float  # kg m^2
    shaft: str
    position: float  # m along the shaft
    coupling_stiffness: float = 1.0e4  # N m/rad
    coupling_damping: float = 0.0  # N m s/rad
    torque: float = 0.0  # N m


@dataclass(frozen=True)
class SpeedProfile:
    """Motor speed, piecewise linear in time; constant after the last point."""

    times_s: tuple[float, ...]
    speeds_rpm: tuple[float, ...]

    def speed_rpm(self, t):
        import numpy as np

        return np.interp(t, self.times_s, self.speeds_rpm)

    def angle(self, t):
        """Motor angle (rad) at times ``t``: the exact integral of the piecewise-linear speed."""
        import numpy as np

        ts = np.asarray(self.times_s, float)
        w = np.asarray(self.speeds_rpm, float) * (2 * np.pi / 60)
        seg = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(ts))])
        t = np.asarray(t, float)
        tc = np.clip(t, ts[0], ts[-1])
        i = np.clip(np.searchsorted(ts, tc, side="right") - 1, 0, len(ts) - 2)
        dt = tc - ts[i]
        slope = (w[i + 1] - w[i]) / (ts[i + 1] - ts[i])
        ang = seg[i] + w[i] * dt + 0.5 * slope * dt**2
        ang = ang + w[0] * np.minimum(t - ts[0], 0.0) + w[-1] * np.maximum(t - ts[-1], 0.0)
        return ang


@dataclass(frozen=True)
class Operating:
    """Operating point: constant motor speed, or a speed profile (then ``speed_rpm`` is
    the reference speed used for steady analyses)."""

    speed_rpm: float = 1710.0
    profile: SpeedProfile | None = None


@dataclass(frozen=True)
class Gearbox:
    """A whole gearbox: shafts, bearings, gears, meshes, motor, load and operating point."""

    shafts: tuple[Shaft, ...]
    bearings: tuple[Bearing, ...]
    gears: tuple[Gear, ...]
    meshes: tuple[Mesh, ...]
    motor: Motor
    load: Load
    operating: Operating = field(default_factory=Operating)
    name: str = "gearbox"
    faults: tuple = ()  # models.gears.faults.Fault, checked by models.gears.faults.parse_faults

    def __repr__(self) -> str:
        stages = ", ".join(
            f"{m.name} {self.gear(m.driver).teeth}/{self.gear(m.driven).teeth}"
            for m in self.meshes if m.driver in {g.name for g in self.gears}
            and m.driven in {g.name for g in self.gears})
        faults = f", {len(self.faults)} faults" if self.faults else ""
        return (f"<Gearbox {self.name!r}: {len(self.shafts)} shafts, {len(self.bearings)} "
                f"bearings, {len(self.gears)} gears, meshes {stages}, "
                f"{self.operating.speed_rpm:g} rpm{faults}>")

    def shaft(self, name: str) -> Shaft:
        return next(s for s in self.shafts if s.name == name)

    def gear(self, name: str) -> Gear:
        return next(g for g in self.gears if g.name == name)


# --------------------------------------------------------------------------- loading
def _shaft(path, d):
    d = _table(path, d, Shaft)
    for req in ("name", "length", "diameter"):
        if req not in d:
            raise DescriptionError(f"{path}.{req}", None, "a value (required)")
    return Shaft(
        name=_name(f"{path}.name", d["name"]),
        length=_num(f"{path}.length", d["length"], ge=1e-3, le=MAX_LENGTH, unit="m"),
        diameter=_num(f"{path}.diameter", d["diameter"], ge=1e-4, le=MAX_DIAMETER, unit="m"),
        density=_num(f"{path}.density", d.get("density", 7850.0), ge=DENSITY_RANGE[0],
                     le=DENSITY_RANGE[1], unit="kg/m^3"),
        youngs_modulus=_num(
            f"{path}.youngs_modulus", d.get("youngs_modulus", 2.1e11), ge=YOUNGS_RANGE[0],
            le=YOUNGS_RANGE[1], unit="Pa"
        ),
        shear_modulus=_opt(_num, f"{path}.shear_modulus", d.get("shear_modulus"),
                           ge=YOUNGS_RANGE[0] / 3, le=YOUNGS_RANGE[1], unit="Pa"),
        poissons_ratio=_num(
            f"{path}.poissons_ratio", d.get("poissons_ratio", 0.3), gt=-1, lt=0.5
        ),
        torsional_stiffness=_opt(
            _num, f"{path}.torsional_stiffness", d.get("torsional_stiffness"), ge=MIN_SPRING,
            le=1e15, unit="N m/rad",
        ),
        torsional_damping=_num(
            f"{path}.torsional_damping", d.get("torsional_damping", 0.0), ge=0, le=1e12,
            unit="N m s/rad"
        ),
    )


def _req(path, d, *keys):
    for k in keys:
        if k not in d:
            raise DescriptionError(f"{path}.{k}", None, "a value (required)")


def _bearing(path, d):
    d = _table(path, d, Bearing)
    _req(path, d, "shaft", "position", "stiffness_y", "stiffness_z")
    return Bearing(
        shaft=_str(f"{path}.shaft", d["shaft"]),
        position=_num(f"{path}.position", d["position"], ge=0, le=MAX_LENGTH, unit="m"),
        stiffness_y=_num(f"{path}.stiffness_y", d["stiffness_y"], ge=MIN_SPRING, le=1e18,
                         unit="N/m"),
        stiffness_z=_num(f"{path}.stiffness_z", d["stiffness_z"], ge=MIN_SPRING, le=1e18,
                         unit="N/m"),
        damping_y=_num(f"{path}.damping_y", d.get("damping_y", 0.0), ge=0, le=1e12,
                       unit="N s/m"),
        damping_z=_num(f"{path}.damping_z", d.get("damping_z", 0.0), ge=0, le=1e12,
                       unit="N s/m"),
        name=_name(f"{path}.name", d["name"]) if d.get("name", "") != "" else "",
    )


def _teeth(path, v):
    _record_unit(path, "-")
    if isinstance(v, bool) or not isinstance(v, int) or not MIN_TEETH <= v <= MAX_TEETH:
        raise DescriptionError(path, v, f"an integer from {MIN_TEETH} to {MAX_TEETH}")
    return int(v)


def _gear(path, d):
    d = _table(path, d, Gear)
    _req(path, d, "name", "shaft", "position", "teeth", "face_width")
    g = Gear(
        name=_name(f"{path}.name", d["name"]),
        shaft=_str(f"{path}.shaft", d["shaft"]),
        position=_num(f"{path}.position", d["position"], ge=0, le=MAX_LENGTH, unit="m"),
        teeth=_teeth(f"{path}.teeth", d["teeth"]),
        face_width=_num(f"{path}.face_width", d["face_width"], ge=1e-4, le=MAX_DIAMETER,
                        unit="m"),
        module=_opt(_num, f"{path}.module", d.get("module"), ge=1e-5, le=MAX_DIAMETER,
                    unit="m"),
        base_radius=_opt(_num, f"{path}.base_radius", d.get("base_radius"), ge=1e-5,
                         le=MAX_LENGTH, unit="m"),
        pressure_angle_deg=_num(
            f"{path}.pressure_angle_deg", d.get("pressure_angle_deg", 15.5), ge=5, lt=45,
            unit="deg",
        ),
        addendum_coefficient=_num(
            f"{path}.addendum_coefficient", d.get("addendum_coefficient", 1.0), ge=0.25, le=2
        ),
        profile_shift=_num(f"{path}.profile_shift", d.get("profile_shift", 0.0), ge=-1, le=1),
        density=_opt(_num, f"{path}.density", d.get("density"), ge=DENSITY_RANGE[0],
                     le=DENSITY_RANGE[1], unit="kg/m^3"),
        mass=_opt(_num, f"{path}.mass", d.get("mass"), ge=MIN_INERTIA, le=MAX_INERTIA,
                  unit="kg"),
        polar_inertia=_opt(_num, f"{path}.polar_inertia", d.get("polar_inertia"),
                           ge=MIN_INERTIA, le=MAX_INERTIA, unit="kg m^2"),
        diametral_inertia=_opt(
            _num, f"{path}.diametral_inertia", d.get("diametral_inertia"), ge=0,
            le=MAX_INERTIA, unit="kg m^2"
        ),
    )
    if g.module is None and g.base_radius is None:
        raise DescriptionError(f"{path}.module", None, "module or base_radius (one is required)")
    if g.module is not None and g.base_radius is not None:
        raise DescriptionError(f"{path}.base_radius", g.base_radius,
                               "either module or base_radius, not both")
    return g


def _stiffness(path, d):
    d = _table(path, d, MeshStiffness)
    model = _str(f"{path}.model", d.get("model", "sinusoidal"), MESH_STIFFNESS_MODELS)
    hi = MAX_MESH_STIFFNESS  # no floor: tests decouple meshes with 1e-6 N/m (warned)
    samples = d.get("samples")
    if samples is not None:
        if not isinstance(samples, list | tuple) or len(samples) < 2:
            raise DescriptionError(f"{path}.samples", samples, "a list of >= 2 stiffness values")
        samples = tuple(
            _num(f"{path}.samples[{i}]", s, ge=MIN_SPRING, le=hi, unit="N/m")
            for i, s in enumerate(samples)
        )
    s = MeshStiffness(
        model=model,
        mean=_opt(_num, f"{path}.mean", d.get("mean"), ge=MIN_SPRING, le=hi, unit="N/m"),
        variation=_num(f"{path}.variation", d.get("variation", 0.0), ge=0, lt=1),
        low=_opt(_num, f"{path}.low", d.get("low"), ge=MIN_SPRING, le=hi, unit="N/m"),
        high=_opt(_num, f"{path}.high", d.get("high"), ge=MIN_SPRING, le=hi, unit="N/m"),
        contact_ratio=_opt(_num, f"{path}.contact_ratio", d.get("contact_ratio"), ge=1,
                           le=10),
        samples=samples,
    )
    if model == "tabulated" and samples is None:
        raise DescriptionError(f"{path}.samples", None, "samples for model 'tabulated'")
    if (s.low is None) != (s.high is None):
        raise DescriptionError(f"{path}.{'high' if s.high is None else 'low'}", None,
                               "both low and high, or neither")
    if s.low is not None and s.high < s.low:
        raise DescriptionError(f"{path}.high", s.high, f"a number >= low = {s.low}")
    return s


def _mesh(path, d):
    d = _table(path, d, Mesh)
    _req(path, d, "name", "driver", "driven")
    m = Mesh(
        name=_name(f"{path}.name", d["name"]),
        driver=_str(f"{path}.driver", d["driver"]),
        driven=_str(f"{path}.driven", d["driven"]),
        stiffness=_stiffness(f"{path}.stiffness", d.get("stiffness", {})),
        damping=_opt(_num, f"{path}.damping", d.get("damping"), ge=0, le=1e12, unit="N s/m"),
        damping_ratio=_opt(_num, f"{path}.damping_ratio", d.get("damping_ratio"), ge=0, lt=1),
        backlash=_num(f"{path}.backlash", d.get("backlash", 0.0), ge=0, le=MAX_DIAMETER,
                      unit="m"),
        stiffness_ratio=_num(f"{path}.stiffness_ratio", d.get("stiffness_ratio", 0.0), ge=0,
                             le=1),
        center_angle_deg=_num(f"{path}.center_angle_deg", d.get("center_angle_deg", 0.0),
                              ge=-360, le=360, unit="deg"),
    )
    if m.damping is not None and m.damping_ratio is not None:
        raise DescriptionError(f"{path}.damping_ratio", m.damping_ratio,
                               "either damping or damping_ratio, not both")
    return m


def _motor(path, d):
    d = _table(path, d, Motor)
    _req(path, d, "inertia", "shaft")
    return Motor(
        inertia=_num(f"{path}.inertia", d["inertia"], ge=MIN_INERTIA, le=MAX_INERTIA,
                     unit="kg m^2"),
        shaft=_str(f"{path}.shaft", d["shaft"]),
        position=_num(f"{path}.position", d.get("position", 0.0), ge=0, le=MAX_LENGTH,
                      unit="m"),
        coupling_stiffness=_num(f"{path}.coupling_stiffness", d.get("coupling_stiffness", 1e4),
                                ge=MIN_SPRING, le=1e15, unit="N m/rad"),
        coupling_damping=_num(f"{path}.coupling_damping", d.get("coupling_damping", 0.0), ge=0,
                              le=1e12, unit="N m s/rad"),
        drive=_str(f"{path}.drive", d.get("drive", "speed"), ("speed", "torque")),
        rotation=_str(f"{path}.rotation", d.get("rotation", "positive"),
                      ("positive", "negative")),
    )


def _load(path, d):
    d = _table(path, d, Load)
    _req(path, d, "inertia", "shaft", "position")
    return Load(
        inertia=_num(f"{path}.inertia", d["inertia"], ge=MIN_INERTIA, le=MAX_INERTIA,
                     unit="kg m^2"),
        shaft=_str(f"{path}.shaft", d["shaft"]),
        position=_num(f"{path}.position", d["position"], ge=0, le=MAX_LENGTH, unit="m"),
        coupling_stiffness=_num(f"{path}.coupling_stiffness", d.get("coupling_stiffness", 1e4),
                                ge=MIN_SPRING, le=1e15, unit="N m/rad"),
        coupling_damping=_num(f"{path}.coupling_damping", d.get("coupling_damping", 0.0), ge=0,
                              le=1e12, unit="N m s/rad"),
        torque=_num(f"{path}.torque", d.get("torque", 0.0), ge=-MAX_TORQUE, le=MAX_TORQUE,
                    unit="N m"),
    )


def _operating(path, d):
    d = _table(path, d, Operating)
    prof = d.get("profile")
    profile = None
    if prof is not None:
        prof = _table(f"{path}.profile", prof, SpeedProfile)
        _req(f"{path}.profile", prof, "times_s", "speeds_rpm")
        ts, ss = prof["times_s"], prof["speeds_rpm"]
        for key, seq in (("times_s", ts), ("speeds_rpm", ss)):
            if not isinstance(seq, list | tuple) or len(seq) < 2:
                raise DescriptionError(f"{path}.profile.{key}", seq, "a list of >= 2 numbers")
        if len(ts) != len(ss):
            raise DescriptionError(f"{path}.profile.speeds_rpm", ss,
                                   f"as many values as times_s ({len(ts)})")
        ts = tuple(_num(f"{path}.profile.times_s[{i}]", v, ge=0, le=MAX_TIME_S, unit="s")
                   for i, v in enumerate(ts))
        ss = tuple(_num(f"{path}.profile.speeds_rpm[{i}]", v, ge=0, le=MAX_SPEED_RPM,
                        unit="rpm") for i, v in enumerate(ss))
        for i in range(1, len(ts)):
            if ts[i] <= ts[i - 1]:
                raise DescriptionError(f"{path}.profile.times_s[{i}]", ts[i],
                                       f"a time > {ts[i - 1]} (strictly increasing)")
        profile = SpeedProfile(ts, ss)
    return Operating(
        speed_rpm=_num(f"{path}.speed_rpm", d.get("speed_rpm", 1710.0), ge=0,
                       le=MAX_SPEED_RPM, unit="rpm"),
        profile=profile,
    )


def _list(path, d, key, fn):
    items = d.get(key)
    if not isinstance(items, list) or not items:
        raise DescriptionError(path + key if not path else f"{path}.{key}", items,
                               f"a non-empty list of [[{key}]] tables")
    return tuple(fn(f"{key}[{i}]", item) for i, item in enumerate(items))


def gearbox_from_dict(d: dict) -> Gearbox:
    """Build and check a :class:`Gearbox` from a plain dict (as read from TOML)."""
    d = _table("", d, Gearbox)
    for key in ("motor", "load"):
        if key not in d:
            raise DescriptionError(key, None, f"a [{key}] table (required)")
    name = d.get("name", "gearbox")
    gb = Gearbox(
        shafts=_list("", d, "shafts", _shaft),
        bearings=_list("", d, "bearings", _bearing),
        gears=_list("", d, "gears", _gear),
        meshes=_list("", d, "meshes", _mesh),
        motor=_motor("motor", d["motor"]),
        load=_load("load", d["load"]),
        operating=_operating("operating", d.get("operating", {})),
        name=_str("name", name),
    )
    _check_references(gb)
    if d.get("faults") is not None:
        from models.gears.faults import parse_faults  # local import: faults depends on this module

        gb = dataclasses.replace(gb, faults=parse_faults(d["faults"], gb))
    return gb


def _check_references(gb: Gearbox) -> None:
    shafts = {}
    for i, s in enumerate(gb.shafts):
        if s.name in shafts:
            raise DescriptionError(f"shafts[{i}].name", s.name, "a unique shaft name")
        shafts[s.name] = s

    def on_shaft(path, shaft_name, pos):
        if shaft_name not in shafts:
            raise DescriptionError(f"{path}.shaft", shaft_name,
                                   f"one of the shafts ({', '.join(shafts)})")
        length = shafts[shaft_name].length
        if not 0 <= pos <= length:
            raise DescriptionError(f"{path}.position", pos,
                                   f"a position on shaft {shaft_name!r} (0 to {length} m)")

    labels = {}
    for i, b in enumerate(gb.bearings):
        on_shaft(f"bearings[{i}]", b.shaft, b.position)
        label = b.name or f"bearing{i}"  # the label of its output columns
        if label in labels:
            raise DescriptionError(f"bearings[{i}].name", b.name,
                                   f"a unique bearing name ({label!r} is bearings"
                                   f"[{labels[label]}]'s{'' if b.name else ' default'})")
        labels[label] = i
    gears = {}
    for i, g in enumerate(gb.gears):
        on_shaft(f"gears[{i}]", g.shaft, g.position)
        if g.name in gears:
            raise DescriptionError(f"gears[{i}].name", g.name, "a unique gear name")
        if g.name in RESERVED_GEAR_NAMES:
            raise DescriptionError(f"gears[{i}].name", g.name,
                                   "a gear name other than 'motor' and 'load' (reserved)")
        gears[g.name] = g
    meshes = {}
    for i, m in enumerate(gb.meshes):
        if m.name in meshes:
            raise DescriptionError(f"meshes[{i}].name", m.name,
                                   f"a unique mesh name (meshes[{meshes[m.name]}] has it)")
        meshes[m.name] = i
    on_shaft("motor", gb.motor.shaft, gb.motor.position)
    on_shaft("load", gb.load.shaft, gb.load.position)
    used = set()
    for i, m in enumerate(gb.meshes):
        for role in ("driver", "driven"):
            gname = getattr(m, role)
            if gname not in gears:
                raise DescriptionError(f"meshes[{i}].{role}", gname,
                                       f"one of the gears ({', '.join(gears)})")
            if (gname, role) in used:
                raise DescriptionError(f"meshes[{i}].{role}", gname,
                                       f"a gear that is {role} in no other mesh")
            used.add((gname, role))
        a, b = gears[m.driver], gears[m.driven]
        if a.shaft == b.shaft:
            raise DescriptionError(f"meshes[{i}].driven", m.driven,
                                   f"a gear on another shaft than {m.driver!r}")
        if abs(a.module_value - b.module_value) > 1e-9 * a.module_value:
            raise DescriptionError(f"meshes[{i}].driven", m.driven,
                                   f"a gear with the module of {m.driver!r} "
                                   f"({a.module_value:g} m, got {b.module_value:g} m)")
        if abs(a.pressure_angle_deg - b.pressure_angle_deg) > 1e-9:
            raise DescriptionError(f"meshes[{i}].driven", m.driven,
                                   f"a gear with the pressure angle of {m.driver!r}")
    # the shafts must form a chain motor -> ... -> load through the meshes
    from models.gears.geometry import drive_order  # local import: geometry depends on this module

    drive_order(gb)
    _check_physics(gb)


def _check_physics(gb: Gearbox) -> None:
    """Refuse what cannot be a gearbox; warn on what is legal but implausible (the
    warnings are given once nothing is refused, so a refused description never warns)."""
    pending: list[tuple[str, Any, str]] = []

    def _warn(path, value, why):
        pending.append((path, value, why))

    from models.gears.geometry import (  # geometry imports this module
        contact_ratio,
        shaft_speed_ratios,
    )

    for si, s in enumerate(gb.shafts):
        on = [(i, b) for i, b in enumerate(gb.bearings) if b.shaft == s.name]
        for j, (i, b) in enumerate(on):
            for i2, b2 in on[:j]:
                if abs(b.position - b2.position) <= 1e-6 * s.length:
                    raise DescriptionError(
                        f"bearings[{i}].position", b.position,
                        f"a position other than that of bearings[{i2}] on shaft {s.name!r} "
                        "(coincident bearings: give one bearing with the summed stiffness)")
        if len(on) < 2:
            raise DescriptionError(
                f"shafts[{si}]", s.name,
                f"a shaft held radially by at least two bearings at distinct positions "
                f"(it has {len(on)}: its tilt or translation would be free)")
    for i, g in enumerate(gb.gears):
        path = f"gears[{i}]"
        m = g.module_value
        if not 2e-4 <= m <= 0.05:
            fix = f": did you mean {m / 1000:g} (mm given as m)?" if m > 0.05 else ""
            _warn(f"{path}.module", m, f"a module far outside the usual 0.0002-0.05 m{fix}")
        sin2 = math.sin(g.pressure_angle) ** 2
        z_min = 2 * (g.addendum_coefficient - g.profile_shift) / sin2
        if g.teeth < z_min:
            x_min = g.addendum_coefficient - g.teeth * sin2 / 2
            _warn(f"{path}.teeth", g.teeth,
                  f"below the undercut limit {math.ceil(z_min)} at {g.pressure_angle_deg:g} deg "
                  f"and profile shift {g.profile_shift:g} (give profile_shift >= {x_min:.2f}, "
                  "more teeth or a larger pressure angle)")
        if not g.tip_radius > g.base_radius_value:
            raise DescriptionError(
                f"{path}.profile_shift", g.profile_shift,
                f"a tip circle outside the base circle (tip radius {g.tip_radius:.4g} m <= base "
                f"radius {g.base_radius_value:.4g} m: no involute flank; raise "
                "addendum_coefficient or profile_shift)")
        r_shaft = gb.shaft(g.shaft).diameter / 2
        if g.pitch_radius <= r_shaft and (g.mass is None or g.polar_inertia is None):
            # (a warning, not a refusal: pure-geometry studies use such pairs)
            _warn(f"{path}.teeth", g.teeth,
                  f"a pitch radius ({g.pitch_radius:g} m) inside the shaft (radius "
                  f"{r_shaft:g} m): the disc mass and inertia come out <= 0; give mass, "
                  "polar_inertia and diametral_inertia, or a larger gear")
    ratio = shaft_speed_ratios(gb)
    from models.gears.derived import mesh_mean_stiffness
    from models.gears.iso6336 import mesh_stiffness_iso

    for i, mesh in enumerate(gb.meshes):
        path = f"meshes[{i}]"
        a, b = gb.gear(mesh.driver), gb.gear(mesh.driven)
        eps = contact_ratio(gb, i)
        if not eps >= 1.0:
            raise DescriptionError(
                f"{path}.driven", mesh.driven,
                f"a pair with a contact ratio >= 1 (got {eps:.3f} from the teeth, module, "
                "pressure angle and addenda: the teeth would lose contact)")
        thickness = math.pi * a.module_value / 2
        if mesh.backlash >= thickness:
            fix = f"; did you mean {mesh.backlash / 1000:g} (mm given as m)?" \
                if mesh.backlash / 1000 < thickness else ""
            raise DescriptionError(f"{path}.backlash", mesh.backlash,
                                   f"a backlash below the tooth thickness pi m / 2 = "
                                   f"{thickness:.3g} m{fix}")
        if mesh.backlash > 0.2 * a.module_value:
            _warn(f"{path}.backlash", mesh.backlash,
                  f"far above the usual 0.02-0.1 x module ({a.module_value:g} m): did you mean "
                  f"{mesh.backlash / 1000:g} (mm given as m)?")
        k = mesh_mean_stiffness(gb, i)
        iso = mesh_stiffness_iso(a.teeth, b.teeth, min(a.face_width, b.face_width), eps,
                                 a.profile_shift, b.profile_shift, a.pressure_angle_deg)
        if not iso / 10 <= k <= 10 * iso:
            _warn(f"{path}.stiffness.mean", k,
                  f"more than 10x away from the ISO 6336-1 value {iso:.3g} N/m for this pair")
        # steady tangential load (lossless): the torque the driven shaft passes on to the load
        torque = abs(gb.load.torque) * float(ratio[gb.load.shaft] / ratio[b.shaft])
        per_face = torque / b.pitch_radius / min(a.face_width, b.face_width)
        if per_face > MAX_LOAD_PER_FACE:
            raise DescriptionError(
                "load.torque", gb.load.torque,
                f"a torque the teeth can carry (it loads {mesh.name!r} with {per_face / 1e3:.3g} "
                f"N/mm of face width; above {MAX_LOAD_PER_FACE / 1e3:g} N/mm no tooth holds)")
    for path, value, why in pending:
        warnings.warn(f"{path} = {value!r}: {why}", DescriptionWarning, stacklevel=4)


# --------------------------------------------------------------------------- TOML
def load_gearbox(path: str | Path) -> Gearbox:
    """Read and check a gearbox description from a TOML file."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise DescriptionError("config", str(p), f"a readable file ({exc.strerror})") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise DescriptionError("config", str(p), f"a TOML text file (byte {exc.start} is not "
                               "UTF-8 text: a binary file?)") from None
    return loads_gearbox(text, source=str(p))


def loads_gearbox(text: str, source: str = "TOML text") -> Gearbox:
    """Parse and check a description from TOML text; ``source`` names it in messages."""
    try:
        d = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise DescriptionError("config", source, f"valid TOML ({exc})") from None
    return gearbox_from_dict(d)


def _clean(obj):
    if dataclasses.is_dataclass(obj):
        out = {}
        for f in dataclasses.fields(obj):
            v = getattr(obj, f.name)
            if v is None:
                continue
            out[f.name] = _clean(v)
        return out
    if isinstance(obj, tuple | list):
        return [_clean(v) for v in obj]
    return obj


def gearbox_to_dict(gb: Gearbox) -> dict:
    """Plain-dict form (TOML-ready): ``gearbox_from_dict(gearbox_to_dict(g)) == g``."""
    return _clean(gb)


def _float_text(v: float) -> str:
    """Shortest exact text of ``v`` (``2.1e11``, not ``210000000000.0``)."""
    text = repr(v)
    if not math.isfinite(v) or 1e-4 <= abs(v) < 1e6 or v == 0:
        return text
    for digits in range(17):
        sci = f"{v:.{digits}e}"
        if float(sci) == v:
            break
    mant, exp = sci.split("e")
    sci = f"{mant}e{int(exp)}"
    if "." not in mant:
        sci = f"{mant}.0e{int(exp)}"
    return sci if len(sci) <= len(text) else text


def _fmt(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return _float_text(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_fmt(x)}" for k, x in v.items()) + " }"
    raise TypeError(type(v))


def field_units(gb: Gearbox) -> dict[str, str]:
    """Unit of every numeric field of ``gb`` by description path, as the loader checks it.

    Returns a dict such as ``{"shafts[0].length": "m", "gears[0].teeth": "-", ...}``
    ("-": dimensionless).  The units are recorded from the loader's own checks while
    ``gb`` is loaded again, so they cannot drift from what the loader's messages say.
    Fault parameters (``[[faults]]``, checked in :mod:`models.gears.faults`) are not included.
    """
    token = _UNIT_LOG.set({})
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            gearbox_from_dict(gearbox_to_dict(gb))
        return dict(_UNIT_LOG.get())
    finally:
        _UNIT_LOG.reset(token)


_COMMENT_COLUMN = 40


def _line(key, value, path, units) -> str:
    text = f"{key} = {_fmt(value)}"
    unit = units.get(path, units.get(f"{path}[0]"))
    if unit is None:
        return text
    return f"{text:<{_COMMENT_COLUMN - 1}} # [{unit}]"


def _table_lines(header, sub: dict, path: str, units) -> list[str]:
    lines = [header]
    nested = []
    for k, v in sub.items():
        if isinstance(v, dict):
            nested.append((k, v))
        else:
            lines.append(_line(k, v, f"{path}.{k}", units))
    for k, v in nested:
        name = header.strip("[]")
        lines.append("")
        lines.extend(_table_lines(f"[{name}.{k}]", v, f"{path}.{k}", units))
    return lines


def dumps_gearbox(gb: Gearbox, header: str = "") -> str:
    """TOML text of a description; loading it gives back an equal :class:`Gearbox`.

    Every numeric key carries its unit as a trailing comment (``length = 0.25  # [m]``,
    ``[-]`` for dimensionless ones), taken from :func:`field_units`.  Nested tables
    (``operating.profile``, ``meshes[i].stiffness``) are written as sub-tables so that
    their keys carry comments too.
    """
    d = gearbox_to_dict(gb)
    units = field_units(gb)
    lines = [f"# {h}" if h else "#" for h in header.splitlines()] if header else []
    lines.append("# Units: SI; each key's unit in [brackets] ([-]: dimensionless).")
    lines.append(f"name = {_fmt(d['name'])}")
    lines.append("")
    for key in ("operating", "motor", "load"):
        lines.extend(_table_lines(f"[{key}]", d[key], key, units))
        lines.append("")
    for key in ("shafts", "bearings", "gears", "meshes"):
        for i, item in enumerate(d.get(key, [])):
            lines.extend(_table_lines(f"[[{key}]]", item, f"{key}[{i}]", units))
            lines.append("")
    for item in d.get("faults", []):  # units checked in models.gears.faults: not annotated here
        lines.append("[[faults]]")
        lines.extend(f"{k} = {_fmt(v)}" for k, v in item.items())
        lines.append("")
    return "\n".join(lines)


def _parse_path(path: str):
    parts = []
    for token in path.split("."):
        if "[" in token and token.endswith("]"):
            name, idx = token[:-1].split("[", 1)
            parts.append(name)
            parts.append(int(idx))
        else:
            parts.append(token)
    return parts


def with_value(gb: Gearbox, path: str, value) -> Gearbox:
    """A variant of ``gb`` with the field at dotted ``path`` set to ``value``, checked.

    Paths are as in the TOML written by ``gearbox-floquet config``: ``operating.speed_rpm``,
    ``meshes[0].stiffness.variation``, ``shafts[1].diameter``; list items may also be
    named: ``meshes.stage1.backlash``, ``bearings[2].stiffness_y``.
    Raises :class:`DescriptionError` for unknown paths.
    """
    d = gearbox_to_dict(gb)
    node = d
    parts = _parse_path(path)
    for i, key in enumerate(parts):
        last = i == len(parts) - 1
        if isinstance(node, list):
            if isinstance(key, str):
                names = [item.get("name") for item in node]
                if key not in names:
                    known = ", ".join(map(str, names))
                    raise DescriptionError(path, value, f"a known item name at {key!r} ({known})")
                key = names.index(key)
            if not 0 <= key < len(node):
                raise DescriptionError(path, value, f"an index below {len(node)}")
        elif isinstance(node, dict):
            if isinstance(key, int):
                raise DescriptionError(path, value, "a path into the gearbox description")
            if key not in node:
                # optional fields left out of the dict: accept known dataclass fields
                if not last and key in ("profile", "stiffness"):
                    node[key] = {}
                elif not last:
                    raise DescriptionError(path, value, "a path into the gearbox description")
        else:
            raise DescriptionError(path, value, "a path into the gearbox description")
        if last:
            if isinstance(node, dict):
                node[key] = value
            else:
                node[key] = value
        else:
            node = node[key]
    return gearbox_from_dict(d)
