"""The lumped planetary model of Lin & Parker (1999): mass and stiffness matrices, modes.

Lin, J. & Parker, R.G. (1999), "Analytical characterization of the unique properties of
planetary gear free vibration", J. Vib. Acoust. 121, 316-321.

Coordinates (carrier frame, rotating at the carrier speed ``Omega``), in Lin & Parker's order
``q = [x_c, y_c, u_c, x_r, y_r, u_r, x_s, y_s, u_s, zeta_1, eta_1, u_1, ..., u_N]`` (m):
the carrier, ring and sun translate ``x, y`` and rotate ``u = r theta`` (``r`` the base
radius of sun and ring, the planet centre radius ``a`` for the carrier); planet ``n``
translates radially ``zeta_n`` and tangentially ``eta_n`` (along and across the carrier radius
through its centre at angle ``psi_n``) and rotates ``u_n = r_p theta_n``. All rotations are
counter-clockwise positive. The deflections of the springs, compression positive:

- sun-planet mesh, along the line of action tangent to the sun at ``psi_sn = psi_n - alpha_s``:
  ``d_sn = -x_s sin psi_sn + y_s cos psi_sn - zeta_n sin alpha_s - eta_n cos alpha_s + u_s +
  u_n``;
- ring-planet mesh, line at ``psi_rn = psi_n + alpha_r``:
  ``d_rn = -x_r sin psi_rn + y_r cos psi_rn + zeta_n sin alpha_r - eta_n cos alpha_r + u_r -
  u_n``;
- these are the flanks loaded when the sun's torque acts in the sense of its rotation
  relative to the carrier (the sun drives: ``flank = +1``). When the carrier or the ring
  drives (``flank = -1``) the other flank of every tooth carries the load, the mirror image:
  ``d_B(q) = -d_A(q; alpha -> -alpha)`` for both meshes (a sun rotation that closes one flank
  opens the other; a planet's tangential motion changes sign under the mirror, its radial
  motion does not): the sun line at ``psi_n + alpha_s``, the ring line at ``psi_n - alpha_r``,
  every coefficient's sign reversed but the planet's radial one. The frequencies of
  equally spaced stages are the same; static deflections (compressions on the loaded flanks),
  the mesh force directions and the planet bearing loads follow the flank;
- planet bearing (the pin on the carrier at ``a e_r(psi_n)``, stiffness ``k_p`` radially and
  tangentially): ``x_c cos psi_n + y_c sin psi_n - zeta_n`` and
  ``-x_c sin psi_n + y_c cos psi_n + u_c - eta_n``;
- supports of carrier, ring and sun: ``k_j`` on ``x_j`` and ``y_j``, ``k_ju`` on ``u_j``.

The potential energy ``(1/2) q^T K q`` of these springs gives ``K`` (mean mesh stiffness);
``M = diag(m_j, m_j, I_j / r_j^2)``. With the carrier rotation (``gyroscopic=True``) the
equations are ``M q'' + Omega G q' + (K - Omega^2 K_Omega) q = 0`` with, per member,
``G_j = [[0, -2 m_j, 0], [2 m_j, 0, 0], [0, 0, 0]]`` and ``K_Omega,j = diag(m_j, m_j, 0)``
(Lin & Parker's eq. 1); their free-vibration analysis, and the default here, neglect both.

The model is a stand-alone stage of rigid bodies on their stated supports: members the
description mounts on shafts are taken as lumped bodies on their ``support_stiffness``; the
shafts themselves and the parallel stages are not coupled in this version (joining them needs
the fixed-frame to carrier-frame transformation of the shaft nodes and is not done).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import eig, eigh

from floquet.resultstyle import ResultFields, figure_axes
from models.bearings.planet import planet_bearing_stiffness
from models.gears.planetary_mesh import stage_stiffness_laws
from models.gears.planetary_phasing import planetary_mesh_geometry

__all__ = ["LumpedPlanetary", "PlanetaryModes", "PlanetarySpring", "lumped_planetary",
           "planetary_matrices", "planetary_springs", "planetary_dof_names", "planetary_modes",
           "classify_planetary_modes"]

#: Central members in the order of the coordinates.
CENTRAL = ("carrier", "ring", "sun")


@dataclass(frozen=True)
class LumpedPlanetary:
    """Parameters of the Lin & Parker lumped model (SI units, identical planets).

    Attributes
    ----------
    mass : tuple of 4 float
        Masses (kg) of carrier, ring, sun and of one planet.
    inertia_r2 : tuple of 4 float
        ``I / r^2`` (kg) of carrier, ring, sun, planet (``r``: see the module docstring).
    psi : tuple of float
        Planet angles (rad), shape (N,).
    alpha_s, alpha_r : float
        Sun-planet and ring-planet (working) pressure angles (rad).
    k_sun_mesh, k_ring_mesh : float
        Mean mesh stiffnesses (N/m), each planet.
    k_bearing : float
        Planet bearing stiffness (N/m), radial and tangential.
    k_support : tuple of 3 float
        Translational support stiffness (N/m) of carrier, ring, sun, each direction.
    k_rotation : tuple of 3 float
        Rotational support stiffness on ``u`` (N/m; ``k_theta / r^2``) of carrier, ring, sun.
    c_support, c_rotation : tuple of 3 float
        The matching dampers (N s/m; ``c_theta / r^2`` on ``u``); zero by default.
    c_bearing : float
        Planet bearing damping (N s/m), radial and tangential; zero by default.
    k_bearing_matrix : tuple of 2 tuples of 2 float, optional
        A rolling planet bearing's linearized stiffness (N/m) in each planet's radial /
        tangential axes (:mod:`models.bearings.planet`); None: ``k_bearing`` on both.
    flank : int
        The loaded flank pair (module docstring): +1 Lin & Parker's sun-driving lines (the
        default), -1 the other flanks (the carrier or the ring drives).
    """

    mass: tuple
    inertia_r2: tuple
    psi: tuple
    alpha_s: float
    alpha_r: float
    k_sun_mesh: float
    k_ring_mesh: float
    k_bearing: float
    k_support: tuple
    k_rotation: tuple
    c_support: tuple = (0.0, 0.0, 0.0)
    c_rotation: tuple = (0.0, 0.0, 0.0)
    c_bearing: float = 0.0
    k_bearing_matrix: tuple | None = None
    flank: int = 1

    def __post_init__(self):
        if self.flank not in (1, -1):
            raise ValueError(f"flank: {self.flank!r}; expected +1 (sun-driving flanks) or -1 "
                             "(the other flanks: carrier or ring driving)")

    @property
    def planet_count(self) -> int:
        return len(self.psi)

    @property
    def size(self) -> int:
        return 9 + 3 * len(self.psi)


def lumped_planetary(stage, sun_drives: bool = True, path: str = "planetary[0]", *,
                     sun_torque: float | None = None,
                     carrier_speed: float = 0.0) -> LumpedPlanetary:
    """The lumped parameters of a described ``[[planetary]]`` stage.

    Base radii ``m Z cos(alpha) / 2`` of sun, ring and planet and the working centre
    distance ``a`` (the carrier's ``r``) come from the stage's geometry; the working pressure
    angles from :func:`models.gears.planetary_phasing.planetary_mesh_geometry`; mean mesh
    stiffnesses from ``sun_mesh.mean`` / ``ring_mesh.mean`` (ISO 6336-1 when left out).
    The planet angles are the description's (from planet 0 in the sense of the sun's rotation
    relative to the carrier), taken counter-clockwise. The loaded flanks follow
    ``sun_drives``: Lin & Parker's lines of action (sun at ``psi_n - alpha_s``, ring at
    ``psi_n + alpha_r``, ``flank = +1``) when the sun drives, their mirror image
    (``flank = -1``, module docstring) when the carrier or the ring does. Equally spaced
    stages have the same frequencies on either pair; unequally spaced ones do not (0.7 Hz on
    the example with a planet 10 deg off).

    Parameters
    ----------
    stage : models.description.planetary.PlanetaryStage
    sun_drives : bool
        The flank in contact: the working geometry of :func:`planetary_mesh_geometry` and
        the lines of action (``flank`` +1 when True, -1 when False).
    path : str
        The stage's description path, for messages.
    sun_torque, carrier_speed : float, optional
        The static planet load of a rolling planet bearing (``planet.rolling``): sun torque
        (N m) and carrier speed (rad/s); its Hertz law linearized there replaces
        ``bearing_stiffness`` (:func:`models.bearings.planet.planet_bearing_stiffness`;
        :func:`models.bearings.planet.planet_bearing_operating` reads them from a description).

    Raises
    ------
    ValueError
        A rolling planet bearing without ``sun_torque``; a member without ``mass`` or
        ``polar_inertia`` (named by its field path); a helical stage (``helix_angle_deg`` >
        0: :mod:`models.core.planetary_helical`).
    """
    if getattr(stage, "is_helical", False):
        raise ValueError(f"{path}.helix_angle_deg: {stage.helix_angle_deg:g}; expected a spur "
                         "stage for the planar lumped model (a helical stage is the "
                         "three-dimensional model of models.core.planetary_helical)")
    geo = planetary_mesh_geometry(stage, sun_drives)
    alpha = math.radians(stage.pressure_angle_deg)
    rb = {name: stage.module * getattr(stage, name).teeth * math.cos(alpha) / 2
          for name in ("ring", "sun", "planet")}
    rb["carrier"] = geo.centre_distance
    mass, j = [], []
    for name in (*CENTRAL, "planet"):
        member = getattr(stage, name)
        for fld in ("mass", "polar_inertia"):
            if getattr(member, fld) is None:
                raise ValueError(f"{path}.{name}.{fld}: None; expected a value (kg or "
                                 "kg m^2) for the lumped planetary model")
        mass.append(float(member.mass))
        j.append(float(member.polar_inertia) / rb[name] ** 2)
    sun_law, ring_law = stage_stiffness_laws(stage, sun_drives)
    members = [getattr(stage, name) for name in CENTRAL]
    return LumpedPlanetary(
        mass=tuple(mass), inertia_r2=tuple(j), psi=tuple(float(p) for p in stage.positions_rad()),
        alpha_s=geo.alpha_sun, alpha_r=geo.alpha_ring, k_sun_mesh=float(sun_law.mean),
        k_ring_mesh=float(ring_law.mean), k_bearing=float(stage.planet.bearing_stiffness),
        k_support=tuple(float(m.support_stiffness) for m in members),
        k_rotation=tuple(float(m.torsional_stiffness) / rb[name] ** 2
                         for m, name in zip(members, CENTRAL, strict=True)),
        c_support=tuple(float(m.support_damping) for m in members),
        c_rotation=tuple(float(m.torsional_damping) / rb[name] ** 2
                         for m, name in zip(members, CENTRAL, strict=True)),
        c_bearing=float(stage.planet.bearing_damping),
        k_bearing_matrix=_rolling_bearing(stage, sun_drives, path, sun_torque, carrier_speed),
        flank=1 if sun_drives else -1)


def _rolling_bearing(stage, sun_drives, path, sun_torque, carrier_speed):
    """The rolling planet bearing's 2 x 2 stiffness as nested tuples, or None."""
    if getattr(stage.planet, "rolling", None) is None:
        return None
    if sun_torque is None:
        raise ValueError(f"{path}.planet.rolling: no static planet load; expected sun_torque "
                         "(N m) to linearize the Hertz law at (planet_bearing_operating(gb) "
                         "reads it from load.torque)")
    k = planet_bearing_stiffness(stage, sun_torque, carrier_speed, sun_drives, path)
    return tuple(tuple(float(v) for v in row) for row in k)


@dataclass(frozen=True)
class PlanetarySpring:
    """One spring of the lumped model: its deflection is ``row @ q`` (m).

    Attributes
    ----------
    kind : str
        ``"support"`` (translational and rotational supports of carrier, ring, sun),
        ``"bearing"`` (planet bearing, radial or tangential), ``"sun_mesh"`` or
        ``"ring_mesh"``.
    planet : int
        The planet it belongs to (-1 for supports).
    stiffness : float
        N/m (the mean mesh stiffness for a mesh).
    damping : float
        N s/m (0 for a mesh: mesh damping is the periodic model's option).
    row : ndarray, shape (9 + 3N,)
    """

    kind: str
    planet: int
    stiffness: float
    damping: float
    row: np.ndarray


def planetary_springs(p: LumpedPlanetary) -> list[PlanetarySpring]:
    """Every spring of the lumped model (deflections of the module docstring): the nine
    supports, then per planet its sun mesh, ring mesh, radial and tangential bearing; the mesh
    rows on the loaded flanks ``p.flank`` (the other flanks' ``-(rows with alpha -> -alpha)``).
    """
    n = p.size
    out = []
    for i, (ks, kr, cs, cr) in enumerate(zip(p.k_support, p.k_rotation, p.c_support,
                                             p.c_rotation, strict=True)):
        for d, k, c in ((0, ks, cs), (1, ks, cs), (2, kr, cr)):
            row = np.zeros(n)
            row[3 * i + d] = 1.0
            out.append(PlanetarySpring("support", -1, k, c, row))
    ss, cs, sr, cr = (math.sin(p.alpha_s), math.cos(p.alpha_s), math.sin(p.alpha_r),
                      math.cos(p.alpha_r))
    f = float(p.flank)  # -(row with alpha -> -alpha): sin(-alpha) = -sin(alpha) is exact
    for j, psi in enumerate(p.psi):
        z = 9 + 3 * j
        sun = np.zeros(n)
        a = psi - f * p.alpha_s
        sun[6:9] = (-f * math.sin(a), f * math.cos(a), f)
        sun[z:z + 3] = (-ss, -f * cs, f)
        ring = np.zeros(n)
        a = psi + f * p.alpha_r
        ring[3:6] = (-f * math.sin(a), f * math.cos(a), f)
        ring[z:z + 3] = (sr, -f * cr, -f)
        radial = np.zeros(n)
        radial[0:2] = (math.cos(psi), math.sin(psi))
        radial[z] = -1.0
        tangential = np.zeros(n)
        tangential[0:3] = (-math.sin(psi), math.cos(psi), 1.0)
        tangential[z + 1] = -1.0
        out += [PlanetarySpring("sun_mesh", j, p.k_sun_mesh, 0.0, sun),
                PlanetarySpring("ring_mesh", j, p.k_ring_mesh, 0.0, ring)]
        if p.k_bearing_matrix is None:
            out += [PlanetarySpring("bearing", j, p.k_bearing, p.c_bearing, radial),
                    PlanetarySpring("bearing", j, p.k_bearing, p.c_bearing, tangential)]
        else:  # principal springs of the 2 x 2 (isotropic damping stays isotropic)
            lam, vec = np.linalg.eigh(np.asarray(p.k_bearing_matrix, float))
            out += [PlanetarySpring("bearing", j, float(lam[i]), p.c_bearing,
                                    vec[0, i] * radial + vec[1, i] * tangential)
                    for i in range(2)]
    return out


def planetary_dof_names(planet_count: int, stage_name: str = "") -> tuple[str, ...]:
    """Names of the 9 + 3N coordinates, ``"<stage>.sun.x"`` ... ``"<stage>.planet2.u"``
    (no prefix when ``stage_name`` is empty)."""
    pre = f"{stage_name}." if stage_name else ""
    names = [f"{pre}{m}.{c}" for m in CENTRAL for c in ("x", "y", "u")]
    names += [f"{pre}planet{j}.{c}" for j in range(planet_count) for c in ("zeta", "eta", "u")]
    return tuple(names)


def planetary_matrices(p: LumpedPlanetary):
    """``(M, K, G, K_Omega)`` of the lumped model, each (9 + 3N, 9 + 3N).

    ``M`` in kg, ``K`` (mean mesh stiffness, supports, bearings) in N/m, ``G`` (multiplies
    ``Omega q'``) in kg, ``K_Omega`` (multiplies ``-Omega^2``) in kg; see the module docstring.
    """
    n = p.size
    k = np.zeros((n, n))
    for spring in planetary_springs(p):
        k += spring.stiffness * np.outer(spring.row, spring.row)
    masses = [*p.mass[:3], *([p.mass[3]] * p.planet_count)]
    inert = [*p.inertia_r2[:3], *([p.inertia_r2[3]] * p.planet_count)]
    m = np.diag([v for mj, jj in zip(masses, inert, strict=True) for v in (mj, mj, jj)])
    g = np.zeros((n, n))
    k_om = np.zeros((n, n))
    for b, mj in enumerate(masses):
        g[3 * b, 3 * b + 1], g[3 * b + 1, 3 * b] = -2.0 * mj, 2.0 * mj
        k_om[3 * b, 3 * b] = k_om[3 * b + 1, 3 * b + 1] = mj
    return m, k, g, k_om


def _clusters(f: np.ndarray, rtol: float) -> list[np.ndarray]:
    """Indices of runs of sorted frequencies closer than ``rtol`` (relative, 1 Hz floor)."""
    groups, start = [], 0
    for i in range(1, len(f) + 1):
        if i == len(f) or f[i] - f[i - 1] > rtol * max(f[i], 1.0):
            groups.append(np.arange(start, i))
            start = i
    return groups


def classify_planetary_modes(frequencies, shapes, planet_count: int, rtol: float = 1e-7,
                             atol: float = 1e-6) -> tuple[tuple[str, ...], np.ndarray]:
    """Lin & Parker's mode types, classified from the mode shapes.

    A group of frequencies equal within ``rtol`` is one eigenspace. Its type is
    ``"rotational"`` (single; central members only rotate, every planet moves alike),
    ``"translational"`` (a pair; central members only translate), ``"planet"`` (central
    members at rest) or ``"mixed"`` (none of these, e.g. unequally spaced planets). A
    component counts as zero below ``atol`` times the shape's largest (mass-normalized).

    Parameters
    ----------
    frequencies : array, shape (n,)
        Sorted natural frequencies (Hz).
    shapes : array, shape (9 + 3N, n)
        Mode shapes as columns.
    planet_count : int

    Returns
    -------
    (types, multiplicity) : tuple of str, int array
        Per mode, its group's type and size.
    """
    f = np.asarray(frequencies, float)
    v = np.asarray(shapes)
    types, mult = [""] * len(f), np.zeros(len(f), int)
    for grp in _clusters(f, rtol):
        sub = v[:, grp]
        scale = np.max(np.abs(sub))
        trans = np.max(np.abs(sub[[0, 1, 3, 4, 6, 7]])) / scale
        rot = np.max(np.abs(sub[[2, 5, 8]])) / scale
        pl = sub[9:].reshape(planet_count, 3, len(grp))
        alike = np.max(np.abs(pl - pl[:1])) / scale
        if trans < atol and rot < atol:
            kind = "planet"
        elif trans < atol and alike < atol and len(grp) == 1:
            kind = "rotational"
        elif rot < atol and len(grp) == 2:
            kind = "translational"
        else:
            kind = "mixed"
        for i in grp:
            types[i], mult[i] = kind, len(grp)
    return tuple(types), mult


@dataclass(frozen=True, repr=False)
class PlanetaryModes(ResultFields):
    """Natural frequencies and mode types of a lumped planetary stage.

    Attributes
    ----------
    frequencies : array, shape (n,)
        Natural frequencies (Hz), ascending; rigid-body modes 0.
    shapes : array, shape (9 + 3N, n)
        Mass-normalized mode shapes (columns, ``V^T M V = I``, m kg^-1/2; the coordinates of
        the module docstring). With the carrier rotation: the displacement part of the complex
        first-order modes (state vectors of unit norm).
    mode_types : tuple of str
        ``rotational`` / ``translational`` / ``planet`` / ``mixed`` per mode; ``unclassified``
        with the carrier rotation (the classification takes real modes).
    multiplicity : array of int, shape (n,)
        Size of the group of equal frequencies each mode belongs to.
    planet_count : int
    carrier_speed : float
        ``Omega`` (rad/s) of the gyroscopic and centripetal terms; 0 when left out.
    """

    UNITS = {"frequencies": "Hz", "shapes": "m kg^-1/2", "multiplicity": "-",
             "carrier_speed": "rad/s"}
    DESCRIPTIONS = {"frequencies": "natural frequency", "multiplicity":
                    "size of the group of equal frequencies"}

    frequencies: np.ndarray
    shapes: np.ndarray
    mode_types: tuple
    multiplicity: np.ndarray
    planet_count: int
    carrier_speed: float = 0.0

    def _summary(self) -> str:
        counts = {t: self.mode_types.count(t) for t in dict.fromkeys(self.mode_types)}
        kinds = ", ".join(f"{c} {t}" for t, c in counts.items())
        return (f"{len(self.frequencies)} modes, N = {self.planet_count}, "
                f"{self.frequencies[0]:.4g}-{self.frequencies[-1]:.4g} Hz ({kinds})")

    def plot(self, ax=None):
        """Each degenerate group as a stem at its frequency (Hz), height its multiplicity,
        coloured by mode type; returns the figure (matplotlib imported here)."""
        fig, (ax,) = figure_axes(ax)
        styles = {"rotational": ("C0", "o"), "translational": ("C1", "s"),
                  "planet": ("C2", "^"), "mixed": ("C3", "x"), "unclassified": ("C7", "."),
                  "rotational-axial": ("C0", "o"), "translational-tilting": ("C1", "s")}
        for kind in dict.fromkeys(self.mode_types):
            f = self.of_type(kind)
            mult = [self.multiplicity[int(np.argmin(np.abs(self.frequencies - x)))] for x in f]
            color, marker = styles.get(kind, ("k", "."))
            ax.vlines(f, 0, mult, color=color, lw=1.2)
            ax.plot(f, mult, marker, color=color, ls="none",
                    label=f"{kind} ({len(f)} group{'s' if len(f) != 1 else ''})")
        ax.set_xlabel("natural frequency (Hz)")
        ax.set_ylabel("multiplicity (-)")
        ax.set_ylim(0, max(2, int(self.multiplicity.max())) + 0.5)
        ax.set_xlim(0, 1.05 * float(self.frequencies.max()))
        ax.set_title(f"lumped planetary stage, N = {self.planet_count}")
        ax.legend(loc="upper right", fontsize="small")
        return fig

    def of_type(self, kind: str) -> np.ndarray:
        """Frequencies (Hz) of the modes of one type, each degenerate group once."""
        f = [fr for fr, t, i in zip(self.frequencies, self.mode_types,
                                    range(len(self.frequencies)), strict=True)
             if t == kind and (i == 0 or self.mode_types[i - 1] != kind
                               or self.frequencies[i] - self.frequencies[i - 1]
                               > 1e-7 * max(fr, 1.0))]
        return np.asarray(f)


def planetary_modes(stage, *, carrier_speed: float = 0.0, gyroscopic: bool = False,
                    rtol: float = 1e-7) -> PlanetaryModes:
    """Natural frequencies and Lin & Parker mode types of a stand-alone planetary stage.

    Parameters
    ----------
    stage : PlanetaryStage or LumpedPlanetary
        A described stage (see :func:`lumped_planetary`) or the lumped parameters.
    carrier_speed : float
        ``Omega`` (rad/s); used only with ``gyroscopic``.
    gyroscopic : bool
        Include ``Omega G`` and ``-Omega^2 K_Omega`` (off: Lin & Parker's free vibration).
    rtol : float
        Relative frequency difference under which modes are one degenerate group.

    Returns
    -------
    PlanetaryModes
    """
    p = stage if isinstance(stage, LumpedPlanetary) else lumped_planetary(stage)
    m, k, g, k_om = planetary_matrices(p)
    if gyroscopic and carrier_speed != 0.0:
        n = p.size
        om = float(carrier_speed)
        a = np.block([[np.zeros((n, n)), np.eye(n)],
                      [-np.linalg.solve(m, k - om ** 2 * k_om), -om * np.linalg.solve(m, g)]])
        lam, vec = eig(a)
        top = np.argsort(-lam.imag)[:n]  # one of each conjugate pair, one of a rigid pair
        order = top[np.argsort(lam.imag[top])]
        f = np.abs(lam.imag[order]) / (2 * np.pi)
        vec = vec[:n]
        return PlanetaryModes(f, vec[:, order], ("unclassified",) * len(f),
                              np.ones(len(f), int), p.planet_count, om)
    w2, vec = eigh(k, m)
    f = np.sqrt(np.clip(w2, 0.0, None)) / (2 * np.pi)
    f[f < 1e-6 * f.max()] = 0.0
    types, mult = classify_planetary_modes(f, vec, p.planet_count, rtol)
    return PlanetaryModes(f, vec, types, mult, p.planet_count, float(carrier_speed))
