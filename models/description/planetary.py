"""Planetary stages of a description (``[[planetary]]``): schema, reading and checks.

A stage has a sun, a ring, a carrier and N identical planets on the carrier.  Each central
member is mounted on one of the description's shafts (``shaft`` and ``position``) or is a
lumped rigid body on its supports (no ``shaft``); ``held`` names the member fixed to the
housing: ``"ring"`` (a planetary stage) or ``"carrier"`` (a star stage).  Planet angles are
in degrees in [0, 360), measured from planet 0 in the sense in which the sun turns relative to
the carrier (see :mod:`models.gears.planetary_phasing`); equally spaced when left out.

Example::

    [[planetary]]
    name = "stage1"
    held = "ring"
    module = 0.01
    face_width = 0.2
    [planetary.sun]
    teeth = 21
    shaft = "sun_shaft"
    position = 0.1
    [planetary.ring]
    teeth = 99
    [planetary.carrier]
    shaft = "input"
    position = 0.5
    [planetary.planet]
    teeth = 39
    count = 3
    bearing_stiffness = 1e9

A rolling-element planet bearing: ``[planetary.planet.rolling]`` with the fields and checks of
``[bearings.rolling]`` (the same reader; no ``defect`` here); its Hertz law linearized at the
static planet load replaces ``bearing_stiffness`` (:mod:`models.bearings.planet`).

Mesh damping (one rule for every analysis, :func:`models.core.planetary_ltp.stage_mesh_damping`):
``mesh_damping`` (N s/m, each of the 2N meshes) or ``mesh_damping_ratio`` (``zeta``, the
sun-planet and ring-planet dampers ``2 zeta sqrt(k_mean m_e)``), as the parallel meshes'
``damping`` / ``damping_ratio``; neither given: no mesh damping (0, as theirs).

Helical stages (the three-dimensional model of :mod:`models.core.planetary_helical`):
``helix_angle_deg`` (reference helix angle beta in [0, 45), at the pitch circle of ``module``)
and ``sun_hand`` (``"left"`` / ``"right"``; the planets have the opposite hand, the ring the
planets' hand: the only pairing that meshes).  Unlike a ``[[gears]]`` entry, a stage's
``module`` and ``pressure_angle_deg`` stay the TRANSVERSE ones (the section the planar model
and its phasing use): ``m_t = m_n / cos(beta)``, ``tan(alpha_t) = tan(alpha_n) / cos(beta)``
from the normal ones.  Members gain ``axial_stiffness`` / ``axial_damping`` (thrust support),
``tilt_stiffness`` / ``tilt_damping`` (about each diameter) and ``diametral_inertia``; the
planets ``bearing_axial_stiffness`` / ``bearing_axial_damping`` and ``bearing_tilt_stiffness``
/ ``bearing_tilt_damping`` (relative to the carrier) and ``diametral_inertia``.  The planar
model ignores them (they are decoupled from it at beta = 0).

The checks across fields (:func:`check_planetary_references`, :func:`check_planetary_physics`)
refuse in one line naming the field: ``Z_r != Z_s + 2 Z_p`` without profile shifts, planets whose
tip circles overlap, N < 2, angles outside [0, 360) or repeated, explicit angles that do not
assemble, a held member that is also driven, a stage the motor does not reach.  Equal spacing
that does not assemble (``(Z_s + Z_r) / N`` not an integer) is a warning naming the achievable
angles (multiples of ``360 / (Z_s + Z_r)`` degrees); the stage then uses the nearest of them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from models.description.errors import DescriptionError
from models.description.schema import MeshStiffness, RollingElements
from models.gears.planetary_kinematics import MEMBERS, train_speed_ratios
from models.gears.planetary_phasing import planetary_mesh_geometry

__all__ = [
    "RingTransducer",
    "TRANSDUCER_DIRECTIONS",
    "PlanetaryMember",
    "PlanetSet",
    "PlanetaryStage",
    "HELD_MEMBERS",
    "parse_planetary",
    "check_planetary_references",
    "check_planetary_physics",
]

HELD_MEMBERS = ("ring", "carrier")

#: Directions of a ring transducer (see :mod:`models.core.planetary_transducer`).
TRANSDUCER_DIRECTIONS = ("radial", "tangential", "line_of_action")


@dataclass(frozen=True)
class RingTransducer:
    """A transducer fixed on the ring / housing (``[planetary.ring.transducer]``).

    ``angle_deg``: its angle from planet 0's position at time 0, in the sense of the planet
    angles; ``direction``: what it measures of the ring-mesh forces (radial, tangential or
    along the line of action); ``width_deg``: full width of its Hann window over the
    planet's angular distance (:mod:`models.core.planetary_transducer`).
    """

    name: str = "transducer"
    angle_deg: float = 0.0
    direction: str = "radial"
    width_deg: float = 180.0


@dataclass(frozen=True)
class PlanetaryMember:
    """Sun, ring or carrier: teeth (not for the carrier), mounting and supports (SI).

    ``support_stiffness`` / ``support_damping``: the translational support of the member (each
    of two in-plane directions); ``torsional_stiffness`` / ``torsional_damping``: its
    rotational support to the housing, for the held member the stiffness that holds it
    (0: rigidly held).  ``mass`` and ``polar_inertia`` are stored for the dynamic model (not
    in this version); None leaves them to it.
    """

    teeth: int | None = None
    shaft: str | None = None  # None: a lumped body on its supports
    position: float = 0.0  # m along the shaft
    mass: float | None = None  # kg
    polar_inertia: float | None = None  # kg m^2
    support_stiffness: float = 1.0e9  # N/m, translational, each of two directions
    support_damping: float = 0.0  # N s/m
    torsional_stiffness: float = 0.0  # N m/rad, rotational support (the held member's)
    torsional_damping: float = 0.0  # N m s/rad
    profile_shift: float = 0.0
    addendum_coefficient: float = 1.0
    transducer: RingTransducer | None = None  # ring only
    # helical stages (models.core.planetary_helical): axial and tilt supports, tilt inertia
    axial_stiffness: float | None = None  # N/m, thrust support along the axis
    axial_damping: float | None = None  # N s/m
    tilt_stiffness: float | None = None  # N m/rad, about each of two diameters
    tilt_damping: float | None = None  # N m s/rad
    diametral_inertia: float | None = None  # kg m^2 about a diameter (polar / 2 when None)


@dataclass(frozen=True)
class PlanetSet:
    """The N identical planets and their bearings on the carrier."""

    teeth: int
    count: int = 3
    positions_deg: tuple[float, ...] | None = None  # deg in [0, 360); equal when None
    mass: float | None = None  # kg
    polar_inertia: float | None = None  # kg m^2
    bearing_stiffness: float = 1.0e9  # N/m, radial and tangential
    bearing_damping: float = 0.0  # N s/m
    profile_shift: float = 0.0
    addendum_coefficient: float = 1.0
    # helical stages (models.core.planetary_helical): the planet bearing along the axis and
    # in tilt (planet relative to the carrier), the planet's tilt inertia
    bearing_axial_stiffness: float | None = None  # N/m
    bearing_axial_damping: float | None = None  # N s/m
    bearing_tilt_stiffness: float | None = None  # N m/rad, about the radial and tangential axes
    bearing_tilt_damping: float | None = None  # N m s/rad
    diametral_inertia: float | None = None  # kg m^2 about a diameter (polar / 2 when None)
    # a rolling-element planet bearing (the [bearings.rolling] fields): its Hertz law,
    # linearized at the static planet load, replaces bearing_stiffness (models.bearings.planet)
    rolling: RollingElements | None = None


@dataclass(frozen=True)
class PlanetaryStage:
    """One planetary (ring held) or star (carrier held) stage."""

    name: str
    sun: PlanetaryMember
    ring: PlanetaryMember
    carrier: PlanetaryMember
    planet: PlanetSet
    held: str = "ring"
    module: float = 0.01  # m
    face_width: float = 0.1  # m
    pressure_angle_deg: float = 20.0
    centre_distance: float | None = None  # m; from the teeth and shifts when None
    sun_mesh: MeshStiffness = field(default_factory=MeshStiffness)
    ring_mesh: MeshStiffness = field(default_factory=MeshStiffness)
    mesh_damping: float | None = None  # N s/m, every sun-planet and ring-planet mesh
    mesh_damping_ratio: float | None = None  # zeta of 2 zeta sqrt(k_mean m_e); None: 0
    # helical stage: reference helix angle (deg, at the transverse pitch circle of ``module``)
    # and the sun's hand ("left" / "right"); planets the opposite hand, the ring the planets'
    helix_angle_deg: float | None = None
    sun_hand: str | None = None

    @property
    def planet_count(self) -> int:
        return self.planet.count

    @property
    def is_helical(self) -> bool:
        """A helix angle > 0 (the three-dimensional model of
        :mod:`models.core.planetary_helical`)."""
        return bool(self.helix_angle_deg)

    def achievable_step_deg(self) -> float:
        """Planet angles that assemble are multiples of ``360 / (Z_s + Z_r)`` degrees."""
        return 360.0 / (self.sun.teeth + self.ring.teeth)

    def positions_deg(self) -> tuple[float, ...]:
        """The planet angles used (deg): the given ones, or equal spacing rounded to the
        nearest assembling angles when ``(Z_s + Z_r) / N`` is not an integer."""
        if self.planet.positions_deg is not None:
            return tuple(self.planet.positions_deg)
        n, total = self.planet.count, self.sun.teeth + self.ring.teeth
        return tuple(360.0 * round(k * total / n) / total for k in range(n))

    def positions_rad(self):
        import numpy as np

        return np.radians(np.asarray(self.positions_deg(), float))


def _member(path, d, read, kind):
    d = read.table(path, d, PlanetaryMember)
    if kind == "carrier":
        if "teeth" in d:
            raise DescriptionError(f"{path}.teeth", d["teeth"], "no teeth on the carrier")
    elif "teeth" not in d:
        raise DescriptionError(f"{path}.teeth", None, "a value (required)")
    shaft = d.get("shaft")
    return PlanetaryMember(
        teeth=None if kind == "carrier" else read.teeth(f"{path}.teeth", d["teeth"]),
        shaft=None if shaft is None else read.str(f"{path}.shaft", shaft),
        position=read.num(f"{path}.position", d.get("position", 0.0), ge=0, le=100,
                          unit="m"),
        mass=read.opt(read.num, f"{path}.mass", d.get("mass"), ge=1e-9, le=1e9, unit="kg"),
        polar_inertia=read.opt(read.num, f"{path}.polar_inertia", d.get("polar_inertia"),
                               ge=1e-9, le=1e9, unit="kg m^2"),
        support_stiffness=read.num(f"{path}.support_stiffness",
                                   d.get("support_stiffness", 1.0e9), ge=0, le=1e18,
                                   unit="N/m"),
        support_damping=read.num(f"{path}.support_damping", d.get("support_damping", 0.0),
                                 ge=0, le=1e12, unit="N s/m"),
        torsional_stiffness=read.num(f"{path}.torsional_stiffness",
                                     d.get("torsional_stiffness", 0.0), ge=0, le=1e18,
                                     unit="N m/rad"),
        torsional_damping=read.num(f"{path}.torsional_damping",
                                   d.get("torsional_damping", 0.0), ge=0, le=1e12,
                                   unit="N m s/rad"),
        profile_shift=read.num(f"{path}.profile_shift", d.get("profile_shift", 0.0), ge=-1,
                               le=1),
        addendum_coefficient=read.num(f"{path}.addendum_coefficient",
                                      d.get("addendum_coefficient", 1.0), ge=0.25, le=2),
        transducer=_transducer(f"{path}.transducer", d.get("transducer"), read, kind),
        **_optional_fields(path, d, read, _MEMBER_3D),
    )


#: Optional fields of the helical (three-dimensional) model: name -> (upper limit, unit).
_MEMBER_3D = {"axial_stiffness": (1e18, "N/m"), "axial_damping": (1e12, "N s/m"),
              "tilt_stiffness": (1e18, "N m/rad"), "tilt_damping": (1e12, "N m s/rad"),
              "diametral_inertia": (1e9, "kg m^2")}
_PLANET_3D = {"bearing_axial_stiffness": (1e18, "N/m"),
              "bearing_axial_damping": (1e12, "N s/m"),
              "bearing_tilt_stiffness": (1e18, "N m/rad"),
              "bearing_tilt_damping": (1e12, "N m s/rad"), "diametral_inertia": (1e9, "kg m^2")}


def _optional_fields(path, d, read, spec) -> dict:
    """The optional non-negative fields of ``spec`` present in ``d`` (None when absent)."""
    return {k: read.opt(read.num, f"{path}.{k}", d.get(k), ge=0, le=top, unit=unit)
            for k, (top, unit) in spec.items()}


def _transducer(path, d, read, kind):
    if d is None:
        return None
    if kind != "ring":
        raise DescriptionError(path, d, "no transducer here (a transducer sits on the ring)")
    d = read.table(path, d, RingTransducer)
    return RingTransducer(
        name=read.name(f"{path}.name", d.get("name", "transducer")),
        angle_deg=read.num(f"{path}.angle_deg", d.get("angle_deg", 0.0), ge=0, lt=360,
                           unit="deg"),
        direction=read.str(f"{path}.direction", d.get("direction", "radial"),
                           TRANSDUCER_DIRECTIONS),
        width_deg=read.num(f"{path}.width_deg", d.get("width_deg", 180.0), gt=0, le=360,
                           unit="deg"))


def _planets(path, d, read):
    d = read.table(path, d, PlanetSet)
    if "teeth" not in d:
        raise DescriptionError(f"{path}.teeth", None, "a value (required)")
    count = read.int(f"{path}.count", d.get("count", 3), ge=1)
    if count < 2:
        raise DescriptionError(f"{path}.count", count, "an integer >= 2 (planets)")
    pos = d.get("positions_deg")
    if pos is not None:
        if not isinstance(pos, list | tuple) or len(pos) != count:
            raise DescriptionError(f"{path}.positions_deg", pos,
                                   f"a list of {count} angles (one per planet, count = {count})")
        pos = tuple(read.num(f"{path}.positions_deg[{i}]", v, ge=0, lt=360, unit="deg")
                    for i, v in enumerate(pos))
        for i, v in enumerate(pos):
            if any(abs(v - w) < 1e-9 for w in pos[:i]):
                raise DescriptionError(f"{path}.positions_deg[{i}]", v,
                                       "an angle not already given (planet angles are distinct)")
    return PlanetSet(
        teeth=read.teeth(f"{path}.teeth", d["teeth"]), count=count, positions_deg=pos,
        mass=read.opt(read.num, f"{path}.mass", d.get("mass"), ge=1e-9, le=1e9, unit="kg"),
        polar_inertia=read.opt(read.num, f"{path}.polar_inertia", d.get("polar_inertia"),
                               ge=1e-9, le=1e9, unit="kg m^2"),
        bearing_stiffness=read.num(f"{path}.bearing_stiffness",
                                   d.get("bearing_stiffness", 1.0e9), ge=1e-9, le=1e18,
                                   unit="N/m"),
        bearing_damping=read.num(f"{path}.bearing_damping", d.get("bearing_damping", 0.0),
                                 ge=0, le=1e12, unit="N s/m"),
        profile_shift=read.num(f"{path}.profile_shift", d.get("profile_shift", 0.0), ge=-1,
                               le=1),
        addendum_coefficient=read.num(f"{path}.addendum_coefficient",
                                      d.get("addendum_coefficient", 1.0), ge=0.25, le=2),
        rolling=_planet_rolling(f"{path}.rolling", d.get("rolling"), read),
        **_optional_fields(path, d, read, _PLANET_3D),
    )


def _planet_rolling(path, d, read):
    """The planet bearing's ``rolling`` table, read as ``[bearings.rolling]`` (same fields and
    checks); a localized defect is not built for planet bearings (refused naming it)."""
    if d is None:
        return None
    if isinstance(d, dict) and "defect" in d:
        raise DescriptionError(f"{path}.defect", d["defect"],
                               "no defect on a planet bearing (localized defects are built for "
                               "shaft bearings only in this version)")
    return read.rolling(path, d)


def _helix(path, d, read) -> dict:
    """``helix_angle_deg`` in [0, 45) and ``sun_hand`` (required when the angle is > 0)."""
    beta = read.opt(read.num, f"{path}.helix_angle_deg", d.get("helix_angle_deg"), ge=0,
                    lt=45, unit="deg")
    hand = d.get("sun_hand")
    if hand is not None:
        hand = read.str(f"{path}.sun_hand", hand, ("left", "right"))
    if beta and hand is None:
        raise DescriptionError(f"{path}.sun_hand", None,
                               f"'left' or 'right' (the sun's hand of the helical stage, "
                               f"helix_angle_deg = {beta:g}; planets opposite, ring as planets)")
    return {"helix_angle_deg": beta, "sun_hand": hand}


def _stage(path, d, read):
    d = read.table(path, d, PlanetaryStage)
    for key in ("name", "sun", "ring", "carrier", "planet"):
        if key not in d:
            raise DescriptionError(f"{path}.{key}", None, "a value (required)")
    return PlanetaryStage(
        name=read.name(f"{path}.name", d["name"]),
        sun=_member(f"{path}.sun", d["sun"], read, "sun"),
        ring=_member(f"{path}.ring", d["ring"], read, "ring"),
        carrier=_member(f"{path}.carrier", d["carrier"], read, "carrier"),
        planet=_planets(f"{path}.planet", d["planet"], read),
        held=read.str(f"{path}.held", d.get("held", "ring"), HELD_MEMBERS),
        module=read.num(f"{path}.module", d.get("module", 0.01), ge=1e-5, le=10, unit="m"),
        face_width=read.num(f"{path}.face_width", d.get("face_width", 0.1), ge=1e-4, le=10,
                            unit="m"),
        pressure_angle_deg=read.num(f"{path}.pressure_angle_deg",
                                    d.get("pressure_angle_deg", 20.0), ge=5, lt=45,
                                    unit="deg"),
        centre_distance=read.opt(read.num, f"{path}.centre_distance",
                                 d.get("centre_distance"), ge=1e-5, le=100, unit="m"),
        sun_mesh=read.stiffness(f"{path}.sun_mesh", d.get("sun_mesh", {})),
        ring_mesh=read.stiffness(f"{path}.ring_mesh", d.get("ring_mesh", {})),
        **_mesh_damping(path, d, read),
        **_helix(path, d, read),
    )


def _mesh_damping(path, d, read) -> dict:
    """``mesh_damping`` (N s/m) or ``mesh_damping_ratio`` (-), not both (one line naming
    ``mesh_damping`` when both are given)."""
    c = read.opt(read.num, f"{path}.mesh_damping", d.get("mesh_damping"), ge=0, le=1e12,
                 unit="N s/m")
    zeta = read.opt(read.num, f"{path}.mesh_damping_ratio", d.get("mesh_damping_ratio"),
                    ge=0, le=10)
    if c is not None and zeta is not None:
        raise DescriptionError(f"{path}.mesh_damping", c,
                               "either mesh_damping (N s/m) or mesh_damping_ratio, not both")
    return {"mesh_damping": c, "mesh_damping_ratio": zeta}


def parse_planetary(items, read) -> tuple[PlanetaryStage, ...]:
    """Read the ``[[planetary]]`` list, field by field.

    Parameters
    ----------
    items : list of dict or None
        As read from TOML.
    read : object
        The loader's field readers (attributes ``num``, ``int``, ``teeth``, ``str``,
        ``name``, ``opt``, ``table``, ``stiffness``; :mod:`models.description.parse` passes
        its own so the messages and units are the loader's).

    Returns
    -------
    tuple of PlanetaryStage
    """
    if items is None:
        return ()
    if not isinstance(items, list):
        raise DescriptionError("planetary", items, "a list of [[planetary]] tables")
    return tuple(_stage(f"planetary[{i}]", d, read) for i, d in enumerate(items))


def check_planetary_references(gb, shafts: dict) -> None:
    """Shafts, positions, names, held and driven members and the path from the motor.

    Parameters
    ----------
    gb : Gearbox
        With ``planetary`` stages.
    shafts : dict of str to Shaft
        The description's shafts by name.

    Raises
    ------
    DescriptionError
        Naming the first offending field.
    """
    names = {g.name for g in gb.gears} | {m.name for m in gb.meshes}
    for i, st in enumerate(gb.planetary):
        path = f"planetary[{i}]"
        if st.name in names:
            raise DescriptionError(f"{path}.name", st.name,
                                   "a name no gear, mesh or other stage has")
        names.add(st.name)
        for member in MEMBERS:
            m = getattr(st, member)
            if m.shaft is None:
                continue
            if m.shaft not in shafts:
                raise DescriptionError(f"{path}.{member}.shaft", m.shaft,
                                       f"one of the shafts ({', '.join(shafts)})")
            if not 0 <= m.position <= shafts[m.shaft].length:
                raise DescriptionError(f"{path}.{member}.position", m.position,
                                       f"a position on shaft {m.shaft!r} (0 to "
                                       f"{shafts[m.shaft].length} m)")
    ratio, stages = train_speed_ratios(gb)
    for i, st in enumerate(gb.planetary):
        path = f"planetary[{i}]"
        held = getattr(st, st.held)
        if held.shaft is not None and held.shaft in ratio and ratio[held.shaft] != 0:
            raise DescriptionError(f"{path}.held", st.held,
                                   f"a member not driven ({st.held} is on shaft "
                                   f"{held.shaft!r}, driven from the motor)")
        if stages[i] is None:
            free = [f"{mb} on {getattr(st, mb).shaft!r}" for mb in MEMBERS
                    if mb != st.held and getattr(st, mb).shaft is not None]
            raise DescriptionError(f"{path}.name", st.name,
                                   "a stage with a member on a shaft driven from the motor "
                                   f"shaft {gb.motor.shaft!r} (its free members: "
                                   f"{', '.join(free) or 'none on a shaft'})")
        kin = stages[i]
        zs, zr = st.sun.teeth, st.ring.teeth
        if zs * (kin.sun - kin.carrier) != -zr * (kin.ring - kin.carrier):
            raise DescriptionError(f"{path}.name", st.name,
                                   "a stage with one member driven from the motor (two are "
                                   "driven by other paths: the train must be a chain "
                                   "without loops)")
    for s in gb.shafts:
        if s.name not in ratio:
            raise DescriptionError("shafts", s.name,
                                   "a shaft connected to the motor by meshes or stages")


def _closest_gap_deg(pos) -> tuple[float, int]:
    order = sorted(range(len(pos)), key=lambda k: pos[k])
    best, who = 360.0, order[0]
    for a, b in zip(order, order[1:] + order[:1], strict=True):
        gap = (pos[b] - pos[a]) % 360.0
        if gap < best:
            best, who = gap, b
    return best, who


def check_planetary_physics(gb, pending: list) -> None:
    """Tooth counts, centre distance, planet fit and the assembly condition of every stage.

    Parameters
    ----------
    gb : Gearbox
    pending : list of (path, value, why)
        Warnings to give once nothing is refused (appended to).

    Raises
    ------
    DescriptionError
        Naming the first offending field.
    """
    for i, st in enumerate(gb.planetary):
        path = f"planetary[{i}]"
        zs, zr, zp, n = st.sun.teeth, st.ring.teeth, st.planet.teeth, st.planet.count
        shifted = any(abs(x) > 0 for x in (st.sun.profile_shift, st.ring.profile_shift,
                                            st.planet.profile_shift))
        m, alpha = st.module, math.radians(st.pressure_angle_deg)
        if st.centre_distance is None and not shifted:
            if zr != zs + 2 * zp:
                raise DescriptionError(f"{path}.ring.teeth", zr,
                                       f"Z_s + 2 Z_p = {zs + 2 * zp} (or profile shifts "
                                       "with an explicit centre_distance)")
            a = m * (zs + zp) / 2
        else:
            a = _shifted_centre_distance(st, path, alpha)
        da = m * zp + 2 * m * (st.planet.addendum_coefficient + st.planet.profile_shift)
        pos = st.positions_deg()
        gap, who = _closest_gap_deg(pos)
        if not 2 * a * math.sin(math.radians(gap) / 2) > da:
            where = (f"{path}.planet.positions_deg[{who}]" if st.planet.positions_deg
                     else f"{path}.planet.count")
            value = pos[who] if st.planet.positions_deg else n
            apart = 2 * a * math.sin(math.radians(gap) / 2)
            raise DescriptionError(where, value,
                                   f"planets that fit: centres {apart:.4g} m apart, tip "
                                   f"diameter {da:.4g} m (the tip circles overlap)")
        _check_assembly(st, path, pending)


def _shifted_centre_distance(st, path, alpha) -> float:
    """The common working centre distance of the sun-planet and ring-planet pairs."""
    g = planetary_mesh_geometry(st)
    zs, zr, zp = st.sun.teeth, st.ring.teeth, st.planet.teeth
    inv = math.tan(alpha) - alpha
    inv_r = math.tan(g.alpha_ring) - g.alpha_ring
    need = (inv_r - inv) * (zr - zp) / (2 * math.tan(alpha))  # x_r - x_p the ring pair needs
    have = st.ring.profile_shift - st.planet.profile_shift
    if abs(need - have) > 0.01:
        raise DescriptionError(f"{path}.ring.profile_shift", st.ring.profile_shift,
                               f"a shift with x_r - x_p = {need:.4f} for the centre distance "
                               f"{g.centre_distance:.6g} m of the sun-planet pair "
                               f"(Z_r = {zr}, Z_s + 2 Z_p = {zs + 2 * zp})")
    if st.centre_distance is not None:
        inv_s = math.tan(g.alpha_sun) - g.alpha_sun
        need_s = (inv_s - inv) * (zs + zp) / (2 * math.tan(alpha))
        have_s = st.sun.profile_shift + st.planet.profile_shift
        if abs(need_s - have_s) > 0.01:
            raise DescriptionError(f"{path}.centre_distance", st.centre_distance,
                                   f"the distance the sun-planet shifts give "
                                   f"(x_s + x_p = {have_s:.4f}, needs {need_s:.4f})")
    return g.centre_distance


def _check_assembly(st, path, pending) -> None:
    total = st.sun.teeth + st.ring.teeth
    n = st.planet.count
    step = st.achievable_step_deg()
    if st.planet.positions_deg is None:
        if total % n:
            achievable = ", ".join(f"{v:.4g}" for v in st.positions_deg())
            pending.append((f"{path}.planet.count", n,
                            f"equal spacing does not assemble ((Z_s + Z_r) / N = {total}/{n} "
                            f"is not an integer): angles must be multiples of {step:.4g} deg; "
                            f"using the nearest, {achievable} deg"))
        return
    ref = st.planet.positions_deg[0]
    for k, v in enumerate(st.planet.positions_deg):
        q = (v - ref) / step
        if abs(q - round(q)) > 1e-6:
            near = (ref + step * round(q)) % 360.0
            raise DescriptionError(f"{path}.planet.positions_deg[{k}]", v,
                                   f"an angle that assembles: {ref:g} deg + a multiple of "
                                   f"360/(Z_s + Z_r) = {step:.6g} deg (nearest {near:.6g})")
