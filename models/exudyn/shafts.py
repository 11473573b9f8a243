"""Shafts as Exudyn flexible bodies: geometrically exact beams or a modal reduced body.

Beam shafts (:func:`add_beam_shaft`) are chains of ``ObjectBeamGeometricallyExact`` (3D,
shear-deformable) elements on ``NodeRigidBodyRxyz`` nodes (6 coordinates each:
x, y, z displacement and three rotation parameters).  The nodes are placed so that every
attachment point (gears, bearings, motor, load) is a node; the segments between them are
subdivided to about ``elements`` elements over the shaft length.

Modal shafts (:func:`add_modal_shaft`) are one ``ObjectGenericODE2`` on one
``NodeGenericODE2`` per shaft carrying the generalized coordinates of a Ritz basis in the Y and
Z bending planes (default: the AMM basis of :mod:`models.shaft_basis`).  Gear rigid bodies and
bearings couple to them through rows of the mode-shape matrices.

Units: m, kg, N, s, rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "BeamShaft",
    "beam_section",
    "beam_node_positions",
    "add_beam_shaft",
    "cowper_shear_factor",
    "torsion_stations",
    "finite_rotation_parameters",
]


def cowper_shear_factor(poissons_ratio: float) -> float:
    """Cowper's shear correction factor of a solid circular section, 6(1+nu)/(7+6nu)."""
    nu = float(poissons_ratio)
    return 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu)


def beam_section(shaft, shear_correction: float | None = None, stiffness_damping: float = 0.0):
    """``exudyn.BeamSection`` of a solid circular shaft.

    Parameters
    ----------
    shaft : models.description.gearbox.Shaft
        Length, diameter, density, moduli.
    shear_correction : float, optional
        Shear correction factor k (GA_eff = k G A).  Default: Cowper's value for the shaft's
        Poisson ratio.  Use a huge value (e.g. 1e6) for an Euler-Bernoulli-like beam.
    stiffness_damping : float, optional
        Stiffness-proportional section damping factor beta (s): damping = beta * stiffness.

    Returns
    -------
    exudyn.BeamSection
    """
    import exudyn as exu

    E = shaft.youngs_modulus
    G = shaft.shear_modulus_value
    A, Iy, J = shaft.area, shaft.second_moment, shaft.polar_moment
    rho = shaft.density
    nu = E / (2 * G) - 1.0
    ks = cowper_shear_factor(nu) if shear_correction is None else float(shear_correction)
    stiff = np.diag([E * A, ks * G * A, ks * G * A, G * J, E * Iy, E * Iy])
    sec = exu.BeamSection()
    sec.stiffnessMatrix = stiff
    sec.dampingMatrix = float(stiffness_damping) * stiff
    sec.inertia = rho * np.diag([J, Iy, Iy])
    sec.massPerLength = rho * A
    return sec


def beam_node_positions(length: float, attachments=(), elements: int = 16) -> np.ndarray:
    """Axial node positions (m) with a node at each attachment point.

    The breakpoints ``0, length`` and ``attachments`` are joined and every segment is cut into
    ``max(1, round(segment / (length / elements)))`` equal elements.

    Parameters
    ----------
    length : float
        Shaft length in m.
    attachments : sequence of float
        Axial positions in [0, length] that must be nodes.
    elements : int
        Target number of elements over the length (>= 1).

    Returns
    -------
    ndarray, shape (n_nodes,)
        Increasing positions, first 0 and last ``length``.
    """
    length = float(length)
    if elements < 1:
        raise ValueError(f"elements must be >= 1, got {elements}")
    brk = np.unique(np.concatenate([[0.0, length], np.asarray(attachments, float)]))
    # merge breakpoints closer than 1e-9 L
    keep = [brk[0]]
    for b in brk[1:]:
        if b - keep[-1] > 1e-9 * length:
            keep.append(b)
    keep[-1] = length
    h = length / elements
    xs = [0.0]
    for a, b in zip(keep[:-1], keep[1:], strict=True):
        n = max(1, int(round((b - a) / h)))
        xs.extend(a + (b - a) * np.arange(1, n + 1) / n)
    return np.asarray(xs)


@dataclass
class BeamShaft:
    """Handle of one beam shaft in an Exudyn system.

    Attributes
    ----------
    name : str
    x : ndarray, shape (n_nodes,)
        Axial node positions along the shaft (m, shaft coordinates).
    nodes : list of int
        ``NodeRigidBodyRxyz`` node numbers.
    elements : list of int
        ``ObjectBeamGeometricallyExact`` object numbers.
    origin : ndarray, shape (3,)
        Global position of the shaft's x = 0 point.
    """

    name: str
    x: np.ndarray
    nodes: list
    elements: list
    origin: np.ndarray
    info: dict = field(default_factory=dict)

    def node_at(self, position: float) -> int:
        """Node number at the axial position (must be a node, within 1e-9 m)."""
        i = int(np.argmin(np.abs(self.x - position)))
        if abs(self.x[i] - position) > 1e-9 * max(1.0, self.x[-1]):
            raise KeyError(f"no node of shaft {self.name!r} at x = {position} m")
        return self.nodes[i]

    def node_index_at(self, position: float) -> int:
        return self.nodes.index(self.node_at(position))


def torsion_stations(gb, shaft_name: str) -> list[float]:
    """Sorted distinct positions (m) of the gears and the motor and load couplings on a
    shaft: the ends of the torsion segments the AMM lumps the shaft's torsional damping
    over (:func:`models.gears.derived.torsion_springs`)."""
    return sorted({g.position for g in gb.gears if g.shaft == shaft_name}
                  | {p.position for p in (gb.motor, gb.load) if p.shaft == shaft_name})


def finite_rotation_parameters(handle, q) -> np.ndarray:
    """Make the rotation parameters of a linear (small-rotation) state on beam nodes those
    of the rotation it describes.

    A linear static solution gives each ``NodeRigidBodyRxyz`` node the small rotation
    vector ``(theta_x, theta_y, theta_z)``: the wind-up ``theta_x`` about the shaft axis and
    the bending tilts ``theta_y, theta_z`` about the global axes.  The node's parameters are
    Tait-Bryan angles, ``R = Rx(psi_0) Ry(psi_1) Rz(psi_2)``, whose last two tilt a frame
    already turned by ``psi_0``: taken as ``psi = theta`` they describe tilts turned by the
    wind-up angle (0.01 rad on the testbed's input shaft, 0.04 rad at the load), a bending
    state off the equilibrium by ``theta_x`` times the tilt, which starts a time integration
    with a free vibration of that size (docs/exudyn_notes.md).  The tilts are turned into
    the wound-up frame, ``(psi_1, psi_2) = Rx(-theta_x) (theta_y, theta_z)``, ``psi_0 =
    theta_x``: the rotation ``exp([0, theta_y, theta_z]^) Rx(theta_x)`` (tilt about the
    global axes after the wind-up) up to second order in the tilts, with the torsion
    coordinate (and so every mesh deflection) unchanged; translations and every other
    coordinate are unchanged.

    Parameters
    ----------
    handle : models.exudyn.build.ExudynGearbox
        Assembled, beam shafts.
    q : array_like, shape (n_ode2,)
        Coordinates (vibration part, without reference values).

    Returns
    -------
    ndarray, shape (n_ode2,)
    """
    q = np.array(q, float)
    for nodes in handle.shaft_nodes.values():
        for n in nodes:
            i = handle.coordinate(n, 3)
            tx, ty, tz = q[i:i + 3]
            c, s = math.cos(tx), math.sin(tx)
            q[i + 1:i + 3] = (c * ty + s * tz, -s * ty + c * tz)
    return q


def add_beam_shaft(mbs, shaft, attachments=(), elements: int = 16, origin=(0.0, 0.0, 0.0),
                   shear_correction: float | None = None, stiffness_damping: float = 0.0,
                   draw_radius: float | None = None) -> BeamShaft:
    """Add a shaft as ``ObjectBeamGeometricallyExact`` elements along +x.

    Parameters
    ----------
    mbs : exudyn.MainSystem
    shaft : models.description.gearbox.Shaft
    attachments : sequence of float
        Axial positions (m, from the shaft start) that must be nodes.
    elements : int
        Target element count over the length.
    origin : array_like, shape (3,)
        Global position (m) of the shaft start.
    shear_correction, stiffness_damping : float, optional
        See :func:`beam_section`.
    draw_radius : float, optional
        Radius for the section drawing (visualization data only); default shaft radius.

    Returns
    -------
    BeamShaft
    """
    import exudyn as exu
    import exudyn.itemInterface as eii  # noqa: N813

    origin = np.asarray(origin, float)
    xs = beam_node_positions(shaft.length, attachments, elements)
    sec = beam_section(shaft, shear_correction, stiffness_damping)
    nodes = []
    for x in xs:
        ref = [origin[0] + x, origin[1], origin[2], 0.0, 0.0, 0.0]
        nodes.append(mbs.AddNode(eii.NodeRigidBodyRxyz(referenceCoordinates=ref,
                                                       initialCoordinates=[0.0] * 6,
                                                       initialVelocities=[0.0] * 6)))
    r = 0.5 * shaft.diameter if draw_radius is None else draw_radius
    geom = exu.BeamSectionGeometry()
    geom.crossSectionRadiusY = r
    geom.crossSectionRadiusZ = r
    elems = []
    for i in range(len(xs) - 1):
        le = float(xs[i + 1] - xs[i])
        elems.append(mbs.AddObject(eii.ObjectBeamGeometricallyExact(
            nodeNumbers=[nodes[i], nodes[i + 1]], length=le, sectionData=sec,
            visualization=eii.VObjectBeamGeometricallyExact(sectionGeometry=geom))))
    return BeamShaft(name=shaft.name, x=xs, nodes=nodes, elements=elems, origin=origin,
                     info={"section": sec, "shear_correction": shear_correction})


def euler_bernoulli_free_free_roots(n: int) -> np.ndarray:
    """First ``n`` roots of cos(bl) cosh(bl) = 1 (bl > 0), by Newton from 0.5 pi (2k + 1)."""
    from scipy.optimize import brentq

    roots = []
    for k in range(1, n + 1):
        guess = (k + 0.5) * math.pi
        f = lambda b: math.cos(b) * math.cosh(b) - 1.0  # noqa: E731
        roots.append(brentq(f, guess - 0.4, guess + 0.4, xtol=1e-14))
    return np.asarray(roots)
