"""Quantities derived from a description: gear mass properties, mesh stiffness and damping,
the lumped torsional chain.  Shared by the standalone AMM model and the Exudyn builders."""

from __future__ import annotations

import math
from dataclasses import dataclass

from models.description.errors import DescriptionError
from models.description.schema import Gearbox
from models.gears.faults import faulted_stiffness_model
from models.gears.geometry import mesh_geometry
from models.gears.healthy_mesh import healthy_stiffness_model, mesh_mean_stiffness

__all__ = [
    "GearMass",
    "gear_mass",
    "mesh_mean_stiffness",
    "mesh_stiffness_model",
    "mesh_damping",
    "TorsionSpring",
    "torsional_dofs",
    "torsion_springs",
    "torsional_inertias",
]


@dataclass(frozen=True)
class GearMass:
    mass: float  # kg
    polar_inertia: float  # kg m^2
    diametral_inertia: float  # kg m^2


def gear_mass(gb: Gearbox, name: str) -> GearMass:
    """Mass and inertias of a gear: given values, else a disc of the pitch diameter and face
    width with the shaft bore removed (density of the gear, else of its shaft)."""
    g = gb.gear(name)
    shaft = gb.shaft(g.shaft)
    rho = g.density if g.density is not None else shaft.density
    r, ri, b = g.pitch_radius, shaft.diameter / 2, g.face_width
    if r <= ri and (g.mass is None or g.polar_inertia is None or g.diametral_inertia is None):
        i = [x.name for x in gb.gears].index(name)
        raise DescriptionError(f"gears[{i}].teeth", g.teeth,
                               f"a gear larger than its shaft (pitch radius {r:g} m, radius "
                               f"of shaft {shaft.name!r} {ri:g} m), or the gear's mass and "
                               "inertias given")
    m = rho * math.pi * (r**2 - ri**2) * b
    jp = 0.5 * m * (r**2 + ri**2)
    jd = m * (3 * (r**2 + ri**2) + b**2) / 12
    return GearMass(
        mass=g.mass if g.mass is not None else m,
        polar_inertia=g.polar_inertia if g.polar_inertia is not None else jp,
        diametral_inertia=g.diametral_inertia if g.diametral_inertia is not None else jd,
    )


def mesh_stiffness_model(gb: Gearbox, i: int):
    """The stiffness model (``value(phase)``, ``coefficients(n)``) of mesh ``i``: the
    healthy model (:func:`models.gears.healthy_mesh.healthy_stiffness_model`), or the
    revolution-periodic one with the description's tooth faults."""
    if getattr(gb, "faults", ()):
        return faulted_stiffness_model(gb, i)
    return healthy_stiffness_model(gb, i)


def mesh_damping(gb: Gearbox, i: int) -> float:
    """Mesh damping (N s/m): given, or 2 zeta sqrt(k m_e) with the pair's equivalent mass
    m_e = 1 / (rb_A^2 / I_A + rb_B^2 / I_B) (gear polar inertias)."""
    m = gb.meshes[i]
    if m.damping is not None:
        return m.damping
    if not m.damping_ratio:
        return 0.0
    geo = mesh_geometry(gb)[i]
    ia = gear_mass(gb, m.driver).polar_inertia
    ib = gear_mass(gb, m.driven).polar_inertia
    me = 1.0 / (geo.base_radius_driver**2 / ia + geo.base_radius_driven**2 / ib)
    return 2 * m.damping_ratio * math.sqrt(mesh_mean_stiffness(gb, i) * me)


def torsional_dofs(gb: Gearbox) -> list[str]:
    """Names of the torsional DOFs (Eq. 1 order): motor, the gears, load."""
    return ["motor"] + [g.name for g in gb.gears] + ["load"]


@dataclass(frozen=True)
class TorsionSpring:
    a: str  # torsional DOF names
    b: str
    stiffness: float  # N m/rad
    damping: float  # N m s/rad
    shaft: str


def _series(k1, c1, k2, c2):
    """Two Kelvin-Voigt elements in series: exact stiffness, damping to first order in
    frequency (compliances add: 1/(k + i w c) ~ 1/k - i w c/k^2)."""
    if k2 is None:
        return k1, c1
    k = 1.0 / (1.0 / k1 + 1.0 / k2)
    return k, k**2 * (c1 / k1**2 + c2 / k2**2)


def torsion_springs(gb: Gearbox) -> list[TorsionSpring]:
    """The lumped torsion chain: springs between consecutive attachment points on each shaft
    (G J / spacing, or the shaft's ``torsional_stiffness`` spread in proportion), the motor
    and load couplings in series with the adjacent shaft segment."""
    springs = []
    for s in gb.shafts:
        pts = [(g.position, g.name, None) for g in gb.gears if g.shaft == s.name]
        if gb.motor.shaft == s.name:
            pts.append((gb.motor.position, "motor", gb.motor))
        if gb.load.shaft == s.name:
            pts.append((gb.load.position, "load", gb.load))
        pts.sort(key=lambda p: p[0])
        span = pts[-1][0] - pts[0][0] if len(pts) > 1 else 0.0
        gj = s.shear_modulus_value * s.polar_moment
        for (xa, na, ca), (xb, nb, cb) in zip(pts[:-1], pts[1:], strict=True):
            dx = xb - xa
            if s.torsional_stiffness is not None and span > 0:
                ks = s.torsional_stiffness * span / dx if dx > 0 else None
            else:
                ks = gj / dx if dx > 0 else None
            cs = s.torsional_damping
            k, c = ks, cs
            for coup in (ca, cb):
                if coup is not None:
                    k, c = _series(coup.coupling_stiffness, coup.coupling_damping, k, c)
            if k is None:
                raise ValueError(
                    f"shafts.{s.name}: gears {na!r} and {nb!r} at the same position {xa} m"
                )
            springs.append(TorsionSpring(na, nb, k, c, s.name))
    return springs


def torsional_inertias(gb: Gearbox, lump_shaft_inertia: bool = True) -> dict[str, float]:
    """Polar inertias (kg m^2) of the torsional DOFs.  The shafts' own polar inertia
    (rho J_p per length) is lumped onto the nearest gear of each shaft point."""
    inertia = {"motor": gb.motor.inertia, "load": gb.load.inertia}
    for g in gb.gears:
        inertia[g.name] = gear_mass(gb, g.name).polar_inertia
    if lump_shaft_inertia:
        for s in gb.shafts:
            gs = sorted((g.position, g.name) for g in gb.gears if g.shaft == s.name)
            if not gs:
                continue
            per_len = s.density * s.polar_moment
            cuts = [0.0] + [0.5 * (a[0] + b[0]) for a, b in zip(gs[:-1], gs[1:], strict=True)]
            cuts.append(s.length)
            for (_, name), lo, hi in zip(gs, cuts[:-1], cuts[1:], strict=True):
                inertia[name] += per_len * (hi - lo)
    return inertia
