"""A helical planetary stage: the lumped model of Lin & Parker (1999) in three dimensions.

The published three-dimensional formulation is Eritenel, T. & Parker, R.G. (2009),
"Modal properties of three-dimensional helical planetary gears", J. Sound Vib. 325, 397-420:
every member (carrier, ring, sun, N planets) a rigid body with three translations and three
rotations, the mesh springs along the tooth normal inclined by the base helix angle.  Its text
was not at hand here; the model below is written from the rigid-body kinematics stated here
(its sign conventions are this module's), and the modal structure it proved is checked from
the mode shapes (:mod:`models.core.planetary_helical_modes`).

**Coordinates.**  The carrier frame of :mod:`models.core.planetary` (x, y in the plane,
counter-clockwise rotations, ``z_hat = x_hat x y_hat`` along the axis).  First the planar
coordinates of Lin & Parker in their order (9 + 3N, m), then per member, central ones first
(carrier, ring, sun, then planets 0..N-1): the axial translation ``z`` (m) and, with tilts,
two tilts (rad): ``tx``, ``ty`` about x_hat and y_hat for a central member, ``tzeta``,
``teta`` about the planet's radial and tangential directions ``e_r(psi_n)``, ``e_t(psi_n)``.

**Hand.**  A right-hand helix is a right-hand screw (``h = +1``): the tooth's angular position
advances counter-clockwise about z_hat as z grows, ``phi(z) = h z tan(beta) / r``; intrinsic
(the same seen from either end).  Meshing needs the planets of the opposite hand to the sun
(external mesh) and the ring of the planets' hand (internal mesh): the description gives the
sun's and derives the others (:func:`stage_hands`).

**Mesh normal.**  A flank displaced along the transverse line of action ``t`` by
``sigma r_b phi(z)`` at section z (``sigma = +1``: turning the member counter-clockwise moves
its contact along ``t``) has, in the plane of action, the unit normal pointing out of it

    n = cos(beta_b) t - sigma h sin(beta_b) z_hat.

For Lin & Parker's rows both the sun's (sun mesh) and the ring's (ring mesh) flank have
``sigma = +1`` along their rows' ``t`` (compression positive), so ``n_z = -h_s sin(beta_b)``
on the sun mesh and ``-h_r sin(beta_b) = +h_s sin(beta_b)`` on the ring mesh: equal loads on
a planet's two meshes push it axially by opposite amounts (no net thrust on a planet, a
tilting couple instead), and the sun carries ``tan(beta_b)`` times its tangential force.
On the other flanks (carrier or ring driving: the planar rows' ``flank = -1``) ``sigma = -1``
and both ``n_z`` change sign: the thrust reverses with the torque.

**Deflection** along n (compression positive), the rigid-body velocity ``d + theta x rho``
of each member at the pitch point P (``rho`` from the member's centre to P in the plane,
contact at mid-face):

    delta = cos(beta_b) delta_planar + n_z [z_A - z_B + (theta_A x rho_A)_z
                                           - (theta_B x rho_B)_z],

``delta_planar`` Lin & Parker's row; the tilts enter only through the axial component (an
in-plane tilt crossed with an in-plane lever is axial).  With the pitch point at the working
pitch radii: sun ``rho = R_s e_r``, ``(theta x rho)_z = R_s (t_x sin psi - t_y cos psi)``;
planet at the sun mesh ``rho = -R_p e_r``, ``(theta x rho)_z = +R_p t_eta``; ring
``rho = R_r e_r``; planet at the ring mesh ``rho = +R_p' e_r``, ``-R_p' t_eta``.

**Planet bearings** (pin at ``a e_r`` on the carrier): the planar radial and tangential
springs of Lin & Parker; axially ``z_n - z_c - a (t_xc sin psi - t_yc cos psi)``; in tilt
``t_zeta - (t_xc cos psi + t_yc sin psi)`` and ``t_eta - (-t_xc sin psi + t_yc cos psi)``.
**Supports**: ``axial_stiffness`` on ``z`` and ``tilt_stiffness`` on each tilt of the central
members (and their dampers).  **Masses**: ``m`` on ``z``, the diametral inertia on each tilt
(the description's, else half the polar one: a thin disc).

**Stiffness** along n: the stage's laws (:func:`models.gears.planetary_mesh.stage_stiffness_laws`
of the transverse section; a mean left out is ISO 6336-1 method B for helical gears, virtual
teeth and the cos(beta) factor at the normal pressure angle, as the parallel helical meshes)
sliced over the face (:class:`models.gears.helical.SlicedStiffness`, overlap ratio
``b sin(beta) / (pi m_n)``); the transverse stiffness is ``k cos^2(beta_b)``.  Mesh phases are
the transverse ones of Parker & Lin at mid-face.

Not modelled (stated): the contact's offset along the face (the tilting moment of the
transverse force), the gyroscopic and centripetal terms of tilting members (the carrier
frame's in-plane ones are kept as in the planar model, zero on the new coordinates), axial
offsets between the members' mid-planes.  At ``beta = 0`` the planar block of every matrix is
the planar model's bit for bit and the axial / tilt block is decoupled from it.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from models.core.planetary import (
    CENTRAL,
    LumpedPlanetary,
    PlanetarySpring,
    lumped_planetary,
    planetary_dof_names,
    planetary_matrices,
    planetary_springs,
)
from models.core.planetary_ltp import PlanetaryLTP, planetary_ltp
from models.gears.helical import SlicedStiffness, overlap_ratio
from models.gears.iso6336 import mesh_stiffness_iso
from models.gears.planetary_mesh import stage_stiffness_laws
from models.gears.planetary_phasing import planetary_mesh_geometry

__all__ = ["HelicalPlanetary", "DEFAULT_SLICES", "is_three_dimensional", "stage_hands",
           "spur_section", "helical_geometry_of", "helical_planetary", "helical_springs",
           "helical_matrices", "helical_dof_names", "helical_planetary_ltp", "stage_ltp",
           "stage_gyroscopic", "normal_axial_components"]

#: Slices of the face width of the stage's sliced mesh stiffness laws.
DEFAULT_SLICES = 32

_HANDS = {"right": 1, "left": -1}
#: Fields whose presence asks for the three-dimensional model even at beta = 0.
_MEMBER_FIELDS = ("axial_stiffness", "tilt_stiffness")
_PLANET_FIELDS = ("bearing_axial_stiffness", "bearing_tilt_stiffness")


def is_three_dimensional(stage) -> bool:
    """A helical stage, or a spur one with axial or tilt supports given."""
    if getattr(stage, "is_helical", False):
        return True
    return any(getattr(getattr(stage, m), f, None) is not None
               for m in CENTRAL for f in _MEMBER_FIELDS) or any(
        getattr(stage.planet, f, None) is not None for f in _PLANET_FIELDS)


def stage_hands(stage) -> dict[str, int]:
    """``{"sun", "planet", "ring"}`` -> +1 (right) / -1 (left): the planets opposite to the
    sun (external mesh), the ring as the planets (internal mesh); all +1 for a spur stage."""
    h = _HANDS[stage.sun_hand] if stage.sun_hand else 1
    return {"sun": h, "planet": -h, "ring": -h}


def spur_section(stage):
    """The stage's transverse section as a spur stage (helix fields removed): the stage the
    planar model and the mesh phasing take."""
    return dataclasses.replace(stage, helix_angle_deg=None, sun_hand=None)


def helical_geometry_of(stage) -> dict:
    """Helix quantities of a stage (its ``module``, ``pressure_angle_deg``: transverse).

    Returns
    -------
    dict
        ``beta`` and ``beta_b`` (rad; ``tan beta_b = tan beta cos alpha_t``),
        ``normal_module`` (m), ``normal_pressure_angle_deg``, ``overlap_ratio``
        (``b sin beta / (pi m_n)``, -).
    """
    beta = math.radians(stage.helix_angle_deg or 0.0)
    alpha_t = math.radians(stage.pressure_angle_deg)
    m_n = stage.module * math.cos(beta)
    alpha_n = math.degrees(math.atan(math.tan(alpha_t) * math.cos(beta)))
    return {"beta": beta, "beta_b": math.atan(math.tan(beta) * math.cos(alpha_t)),
            "normal_module": m_n, "normal_pressure_angle_deg": alpha_n,
            "overlap_ratio": overlap_ratio(stage.face_width, stage.helix_angle_deg or 0.0,
                                           m_n)}


def _helical_laws(stage, sun_drives: bool, n_slices: int, path: str):
    """Sun-planet and ring-planet laws along the tooth normal, sliced over the face."""
    spur = spur_section(stage)
    if not stage.is_helical:
        return stage_stiffness_laws(spur, sun_drives, path=path)
    g = helical_geometry_of(stage)
    geo = planetary_mesh_geometry(spur, sun_drives)
    s, p = stage.sun, stage.planet
    iso = {"sun": (s.teeth, p.teeth, stage.sun_mesh, geo.contact_ratio_sun, s.profile_shift,
                   p.profile_shift),
           "ring": (p.teeth, math.inf, stage.ring_mesh, geo.contact_ratio_ring,
                    p.profile_shift, 0.0)}
    tables = {}
    for kind, (z1, z2, table, eps, x1, x2) in iso.items():
        if table.mean is None and table.model in ("constant", "sinusoidal", "rectangular") \
                and table.low is None:
            mean = mesh_stiffness_iso(z1, z2, stage.face_width, table.contact_ratio or eps,
                                      x1, x2, g["normal_pressure_angle_deg"],
                                      helix_angle_deg=stage.helix_angle_deg)
            table = dataclasses.replace(table, mean=mean)
        tables[kind] = table
    spur = dataclasses.replace(spur, sun_mesh=tables["sun"], ring_mesh=tables["ring"])
    sun_law, ring_law = stage_stiffness_laws(spur, sun_drives, path=path)
    eps_b = g["overlap_ratio"]
    return SlicedStiffness(sun_law, eps_b, n_slices), SlicedStiffness(ring_law, eps_b, n_slices)


@dataclass(frozen=True)
class HelicalPlanetary:
    """Parameters of the three-dimensional lumped stage (module docstring; SI units).

    Attributes
    ----------
    planar : LumpedPlanetary
        The in-plane (Lin & Parker) parameters of the transverse section.
    beta_b : float
        Base helix angle (rad).
    hands : dict
        ``sun``, ``planet``, ``ring`` -> +1 right / -1 left.
    pitch_sun, pitch_ring : (float, float)
        Working pitch radii (m) of (sun, planet) at the sun mesh and (ring, planet) at the
        ring mesh: the axial force's lever arms.
    centre_distance : float
        ``a`` (m), the planet pins' radius.
    tilts : bool
        The tilts are coordinates (else held: their moments go to the housing).
    k_axial, c_axial : tuple of 3 float
        Thrust support (N/m, N s/m) of carrier, ring, sun.
    k_tilt, c_tilt : tuple of 3 float
        Tilt support (N m/rad, N m s/rad) of carrier, ring, sun, about each diameter.
    inertia_tilt : tuple of 4 float
        Diametral inertia (kg m^2) of carrier, ring, sun, one planet.
    k_bearing_axial, c_bearing_axial, k_bearing_tilt, c_bearing_tilt : float
        Planet bearing along the axis (N/m, N s/m) and in tilt (N m/rad, N m s/rad).
    """

    planar: LumpedPlanetary
    beta_b: float
    hands: dict
    pitch_sun: tuple
    pitch_ring: tuple
    centre_distance: float
    tilts: bool
    k_axial: tuple
    c_axial: tuple
    k_tilt: tuple
    c_tilt: tuple
    inertia_tilt: tuple
    k_bearing_axial: float
    c_bearing_axial: float
    k_bearing_tilt: float
    c_bearing_tilt: float

    @property
    def planet_count(self) -> int:
        return self.planar.planet_count

    @property
    def per_member(self) -> int:
        """Coordinates each member adds: ``z`` (and two tilts)."""
        return 3 if self.tilts else 1

    @property
    def size(self) -> int:
        return self.planar.size + (3 + self.planet_count) * self.per_member

    def index(self, member: int) -> int:
        """Index of member ``member``'s ``z`` (0-2 carrier, ring, sun; 3 + n planet n)."""
        return self.planar.size + member * self.per_member


def _value(member, name, path, need: bool, default=0.0) -> float:
    v = getattr(member, name, None)
    if v is None:
        if need:
            raise ValueError(f"{path}.{name}: None; expected a value >= 0 for the helical "
                             "(three-dimensional) planetary model")
        return default
    return float(v)


def helical_planetary(stage, sun_drives: bool = True, *, tilts: bool | None = None,
                      axial_joined=(), path: str = "planetary[0]") -> HelicalPlanetary:
    """The :class:`HelicalPlanetary` of a described stage.

    Parameters
    ----------
    stage : PlanetaryStage
    sun_drives : bool
        The flank in contact (working geometry).
    tilts : bool, optional
        Model the tilts; default: when ``planet.bearing_tilt_stiffness`` is given (then
        every central member's ``tilt_stiffness`` is required).
    axial_joined : iterable of str
        Members whose axial translation is joined to a shaft's (their ``axial_stiffness``
        may be left out: 0).
    path : str
        The stage's description path, for messages.

    Raises
    ------
    ValueError
        A support the model needs left out (named by its field path).
    """
    planar = lumped_planetary(spur_section(stage), sun_drives, path)
    if tilts is None:
        tilts = stage.planet.bearing_tilt_stiffness is not None
    joined = set(axial_joined)
    geo = planetary_mesh_geometry(spur_section(stage), sun_drives)
    rb = {name: stage.module * getattr(stage, name).teeth
          * math.cos(math.radians(stage.pressure_angle_deg)) / 2
          for name in ("ring", "sun", "planet")}
    k_ax, c_ax, k_t, c_t, j_t = [], [], [], [], []
    for name in CENTRAL:
        m = getattr(stage, name)
        k_ax.append(_value(m, "axial_stiffness", f"{path}.{name}", name not in joined))
        c_ax.append(_value(m, "axial_damping", f"{path}.{name}", False))
        k_t.append(_value(m, "tilt_stiffness", f"{path}.{name}", tilts))
        c_t.append(_value(m, "tilt_damping", f"{path}.{name}", False))
    for name in (*CENTRAL, "planet"):
        m = getattr(stage, name)
        j_t.append(float(m.diametral_inertia) if m.diametral_inertia is not None
                   else 0.5 * float(m.polar_inertia))
    pl = stage.planet
    pp = f"{path}.planet"
    return HelicalPlanetary(
        planar=planar, beta_b=helical_geometry_of(stage)["beta_b"], hands=stage_hands(stage),
        pitch_sun=(rb["sun"] / math.cos(geo.alpha_sun), rb["planet"] / math.cos(geo.alpha_sun)),
        pitch_ring=(rb["ring"] / math.cos(geo.alpha_ring),
                    rb["planet"] / math.cos(geo.alpha_ring)),
        centre_distance=geo.centre_distance, tilts=bool(tilts), k_axial=tuple(k_ax),
        c_axial=tuple(c_ax), k_tilt=tuple(k_t), c_tilt=tuple(c_t), inertia_tilt=tuple(j_t),
        k_bearing_axial=_value(pl, "bearing_axial_stiffness", pp, True),
        c_bearing_axial=_value(pl, "bearing_axial_damping", pp, False),
        k_bearing_tilt=_value(pl, "bearing_tilt_stiffness", pp, tilts),
        c_bearing_tilt=_value(pl, "bearing_tilt_damping", pp, False))


def normal_axial_components(hp: HelicalPlanetary) -> tuple[float, float]:
    """``n_z`` of the sun-planet and ring-planet mesh normals (module docstring; ``sigma``
    the planar rows' ``flank``)."""
    s = math.sin(hp.beta_b) * hp.planar.flank
    return -hp.hands["sun"] * s, -hp.hands["ring"] * s


def _mesh_row(hp: HelicalPlanetary, spring: PlanetarySpring) -> np.ndarray:
    """The three-dimensional row of a planar sun or ring mesh spring."""
    n = hp.size
    row = np.zeros(n)
    row[:hp.planar.size] = math.cos(hp.beta_b) * spring.row
    nz_s, nz_r = normal_axial_components(hp)
    j = spring.planet
    psi = hp.planar.psi[j]
    sun = spring.kind == "sun_mesh"
    nz = nz_s if sun else nz_r
    central = 2 if sun else 1  # sun / ring in CENTRAL order
    r_c, r_p = hp.pitch_sun if sun else hp.pitch_ring
    ic, ip = hp.index(central), hp.index(3 + j)
    row[ic] += nz
    row[ip] -= nz
    if hp.tilts:
        row[ic + 1] += nz * r_c * math.sin(psi)
        row[ic + 2] -= nz * r_c * math.cos(psi)
        row[ip + 2] -= nz * (r_p if sun else -r_p)  # -(theta_p x rho_p)_z
    return row


def helical_springs(hp: HelicalPlanetary) -> list[PlanetarySpring]:
    """Every spring: the planar ones in :func:`models.core.planetary.planetary_springs`'
    order (meshes along their normals), then the axial and tilt supports of carrier, ring,
    sun, then per planet its axial and tilt bearings (``kind`` ``"axial_support"``,
    ``"tilt_support"``, ``"axial_bearing"``, ``"tilt_bearing"``)."""
    n = hp.size
    out = []
    for s in planetary_springs(hp.planar):
        if s.kind in ("sun_mesh", "ring_mesh"):
            out.append(dataclasses.replace(s, row=_mesh_row(hp, s)))
        else:
            row = np.zeros(n)
            row[:hp.planar.size] = s.row
            out.append(dataclasses.replace(s, row=row))

    def unit(*pairs):
        row = np.zeros(n)
        for i, w in pairs:
            row[i] += w
        return row

    for b in range(3):
        i = hp.index(b)
        out.append(PlanetarySpring("axial_support", -1, hp.k_axial[b], hp.c_axial[b],
                                   unit((i, 1.0))))
        if hp.tilts:
            for d in (1, 2):
                out.append(PlanetarySpring("tilt_support", -1, hp.k_tilt[b], hp.c_tilt[b],
                                           unit((i + d, 1.0))))
    ic = hp.index(0)
    a = hp.centre_distance
    for j, psi in enumerate(hp.planar.psi):
        ip = hp.index(3 + j)
        s, c = math.sin(psi), math.cos(psi)
        pairs = [(ip, 1.0), (ic, -1.0)]
        if hp.tilts:
            pairs += [(ic + 1, -a * s), (ic + 2, a * c)]
        out.append(PlanetarySpring("axial_bearing", j, hp.k_bearing_axial, hp.c_bearing_axial,
                                   unit(*pairs)))
        if hp.tilts:
            for d, (wx, wy) in ((1, (c, s)), (2, (-s, c))):
                out.append(PlanetarySpring("tilt_bearing", j, hp.k_bearing_tilt,
                                           hp.c_bearing_tilt,
                                           unit((ip + d, 1.0), (ic + 1, -wx), (ic + 2, -wy))))
    return out


def helical_dof_names(hp: HelicalPlanetary, stage_name: str = "") -> tuple[str, ...]:
    """The planar names of :func:`models.core.planetary.planetary_dof_names`, then
    ``<stage>.<member>.z`` (and ``.tx``, ``.ty``; planets ``.tzeta``, ``.teta``)."""
    pre = f"{stage_name}." if stage_name else ""
    names = list(planetary_dof_names(hp.planet_count, stage_name))
    for m in CENTRAL:
        names += [f"{pre}{m}.z"] + ([f"{pre}{m}.tx", f"{pre}{m}.ty"] if hp.tilts else [])
    for j in range(hp.planet_count):
        names += [f"{pre}planet{j}.z"] + (
            [f"{pre}planet{j}.tzeta", f"{pre}planet{j}.teta"] if hp.tilts else [])
    return tuple(names)


def _pad(a: np.ndarray, n: int) -> np.ndarray:
    out = np.zeros((n, n))
    out[:a.shape[0], :a.shape[1]] = a
    return out


def helical_matrices(hp: HelicalPlanetary):
    """``(M, K, G, K_Omega)`` (n, n) of the three-dimensional stage at mean mesh stiffness:
    the planar model's padded (``G``, ``K_Omega`` zero on the new coordinates), ``M`` with
    the members' masses on ``z`` and diametral inertias on the tilts (kg, kg m^2), ``K``
    (N/m, N/rad, N m/rad) summed over :func:`helical_springs` in their order."""
    n = hp.size
    m0, _, g0, kom0 = planetary_matrices(hp.planar)
    k = np.zeros((n, n))
    for spring in helical_springs(hp):
        k += spring.stiffness * np.outer(spring.row, spring.row)
    m = _pad(m0, n)
    masses = [*hp.planar.mass[:3], *([hp.planar.mass[3]] * hp.planet_count)]
    tilt = [*hp.inertia_tilt[:3], *([hp.inertia_tilt[3]] * hp.planet_count)]
    for b, (mb, jb) in enumerate(zip(masses, tilt, strict=True)):
        i = hp.index(b)
        m[i, i] = mb
        if hp.tilts:
            m[i + 1, i + 1] = m[i + 2, i + 2] = jb
    return m, k, _pad(g0, n), _pad(kom0, n)


def helical_planetary_ltp(stage, mesh_frequency_hz: float, *, carrier_speed: float = 0.0,
                          gyroscopic: bool = False, mesh_damping_ratio: float | None = None,
                          mesh_damping=None, sun_drives: bool = True, tilts: bool | None = None,
                          axial_joined=(), n_slices: int = DEFAULT_SLICES,
                          path: str = "planetary[0]") -> PlanetaryLTP:
    """The linear time-periodic model of a helical (three-dimensional) stage.

    The planar model of :func:`models.core.planetary_ltp.planetary_ltp` on the transverse
    section (its mesh phases, mesh damping rule and operating point), with the sliced laws
    along the tooth normals and the matrices of :func:`helical_matrices`; ``W`` holds the
    three-dimensional mesh rows (sun meshes, then ring meshes), the mesh damping acts along
    them.  Parameters as :func:`models.core.planetary_ltp.planetary_ltp` plus ``tilts``,
    ``axial_joined`` (:func:`helical_planetary`) and ``n_slices`` (slices of the laws).

    Returns
    -------
    PlanetaryLTP
        ``params`` the planar parameters; ``M``, ``C``, ``K0``, ``W`` over the
        :func:`helical_dof_names` coordinates.
    """
    laws = _helical_laws(stage, sun_drives, n_slices, path)
    planar = planetary_ltp(spur_section(stage), mesh_frequency_hz, carrier_speed=carrier_speed,
                           gyroscopic=gyroscopic, mesh_damping_ratio=mesh_damping_ratio,
                           mesh_damping=mesh_damping, sun_drives=sun_drives, laws=laws)
    hp = helical_planetary(stage, sun_drives, tilts=tilts, axial_joined=axial_joined, path=path)
    hp = dataclasses.replace(hp, planar=planar.params)
    N = hp.planet_count
    n = hp.size
    W = np.zeros((2 * N, n))
    K0, C = np.zeros((n, n)), np.zeros((n, n))
    for s in helical_springs(hp):
        if s.kind == "sun_mesh":
            W[s.planet] = s.row
        elif s.kind == "ring_mesh":
            W[N + s.planet] = s.row
        else:
            K0 += s.stiffness * np.outer(s.row, s.row)
            C += s.damping * np.outer(s.row, s.row)
    C += (W.T * planar.mesh_damping) @ W
    M, _, G, K_om = helical_matrices(hp)
    om = planar.carrier_speed
    if planar.gyroscopic:
        C = C + om * G
        K0 = K0 - om ** 2 * K_om
    return dataclasses.replace(planar, M=M, C=C, K0=K0, W=W,
                               dof_names=helical_dof_names(hp, stage.name))


def stage_ltp(stage, mesh_frequency_hz: float, **options) -> PlanetaryLTP:
    """The stage's linear time-periodic model: :func:`helical_planetary_ltp` for a
    three-dimensional stage (:func:`is_three_dimensional`), else
    :func:`models.core.planetary_ltp.planetary_ltp` (``tilts``, ``axial_joined``,
    ``n_slices`` dropped)."""
    if is_three_dimensional(stage):
        return helical_planetary_ltp(stage, mesh_frequency_hz, **options)
    for key in ("tilts", "axial_joined", "n_slices", "path"):
        options.pop(key, None)
    return planetary_ltp(stage, mesh_frequency_hz, **options)


def stage_gyroscopic(ltp: PlanetaryLTP) -> tuple[np.ndarray, np.ndarray]:
    """``(G, K_Omega)`` of an LTP's coordinates (:func:`planetary_matrices`' padded with
    zeros on the axial and tilt coordinates of a three-dimensional stage)."""
    _, _, g, kom = planetary_matrices(ltp.params)
    return _pad(g, ltp.n), _pad(kom, ltp.n)
