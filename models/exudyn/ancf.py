"""Shafts as Exudyn 3D ANCF beams (``ObjectANCFBeam`` on ``NodePointSlope23`` nodes).

Each node has 9 coordinates: the position ``r`` (0-2) and the two cross-section slope
vectors ``r_y = dr/dy`` (3-5) and ``r_z = dr/dz`` (6-8); in the reference configuration of
a shaft along +x they are ``e_y`` and ``e_z``.  The element interpolates all of them
linearly between its two nodes and integrates curvature and axial/shear strain at one
point (reduced integration against locking), so it is a shear-deformable (Timoshenko-like)
beam with bending in both planes, torsion and axial stretch, converging like h^2.

What Exudyn 1.13.6's element does and what this module changes (the evidence is in
``tests/test_exudyn_ancf_shaft.py`` and ``docs/exudyn_notes.md``):

* **Mass matrix.**  The element's rotary inertia uses only the sum ``r_y'' + r_z''``
  (a "new approach" of the element, marked under development): the torsional inertia is
  right for a circular section (``rho J``, because I_yy + I_zz = J), but a rigid
  tilt about y or z gets half of ``rho I`` and the two tilts are coupled by ``-rho I / 2``,
  and three slope combinations per node have no mass at all (the mass matrix is
  singular; eigenvalues then need ``useSparseSolver=True``).  A free shaft's two bending
  frequencies of one mode split (one with rotary inertia, one without; +0.25 % for a
  1 m, 40 mm shaft).  :func:`ancf_mass_correction` adds, per element, the constant
  difference to the continuum mass of this kinematics (``rho I_zz`` on every component of
  ``r_y``, ``rho I_yy`` on ``r_z``, consistent linear interpolation) as an
  ``ObjectGenericODE2``: rigid rotations then have exactly the kinetic energy of the
  section, the bending planes decouple and the mass matrix is regular.  ``mass="exudyn"``
  keeps the element's own matrix (for comparison only).
* **Torsion.**  With Exudyn's default cross-section shear penalty (``f_yz = 1``) a twist
  wave couples into the cross-section shear and converges to a frequency below the exact
  one by ~0.056 % n^2 for a 1 m, 40 mm shaft (n-th torsion mode; the error grows like
  (d / wavelength)^2); on the testbed's short shafts torsion-dominated gearbox modes are
  up to 7 % low.  The error falls like 1 / f_yz: ``shear_penalty`` (default 1e4)
  removes it (the gearbox frequencies then equal the geometrically exact beam's to
  1e-5 on the same mesh, the torsion frequencies of a shaft converge like h^2 to
  sqrt(G / rho) n / 2L).
* **Ill-conditioning.**  The penalty scales with the shear stiffness k G A: when
  ``shear_penalty`` times the shear correction factor exceeds ~1e5 (e.g. a "shear-rigid"
  ``shear_correction = 300`` with ``f_yz = 1e3``) the linearized system breaks down
  (gearbox frequencies off by up to 99 %); :data:`ANCF_MAX_PENALTY_PRODUCT` refuses it.
* **Damping.**  The element ignores ``BeamSection.dampingMatrix``; the shaft's torsional
  damping is added as a damping matrix on the twist rate between neighbouring nodes,
  ``Shaft.torsional_damping`` once per segment between stations as the AMM lumps it
  (section value ``c L_segment``; it was ``c L_shaft`` before, up to L / L_segment times
  the AMM's).

The torsion angle of a node is taken as ``theta_x = r_y . e_z`` (coordinate 5, the
rotation of the cross-section's y axis about x); tilts are ``theta_y = r_z . e_x``
(coordinate 6) and ``theta_z = -r_y . e_x`` (coordinate 3).  These are the small-rotation
values the gears, motor and load couple to (linear vibration about the reference, as in
the other shaft models).  Units: m, kg, N, s, rad.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from models.exudyn.connectors import (
    add_node_supports_and_rotors,
    record_gear_node,
    shaft_attachment_points,
)
from models.exudyn.kinds import body_realisation, register_body
from models.exudyn.point_maps import NodePointMap
from models.exudyn.shafts import (
    BeamShaft,
    beam_node_positions,
    beam_section,
    cowper_shear_factor,
    torsion_stations,
)

__all__ = [
    "ANCF_MIN_ELEMENTS",
    "ANCF_MASS_MODELS",
    "ANCF_MAX_PENALTY_PRODUCT",
    "ancf_options",
    "check_elements",
    "gear_mass_matrix",
    "finite_rotation_slopes",
    "ancf_mass_correction",
    "add_ancf_shaft",
    "build_ancf_shafts",
    "THETA_X",
    "THETA_Y",
    "THETA_Z",
    "NODE_SIZE",
    "POINT_COORDINATES",
    "add_ancf_gear",
]

#: coordinates per ``NodePointSlope23`` node
NODE_SIZE = 9
#: node coordinate of the torsion angle (``r_y`` z-component), tilt about y (``r_z`` x) and
#: minus the tilt about z (``r_y`` x): theta_z = -q[THETA_Z]
THETA_X, THETA_Y, THETA_Z = 5, 6, 3
#: point coordinate of the model core -> (node coordinate, weight), small rotations
POINT_COORDINATES = {"x": (0, 1.0), "y": (1, 1.0), "z": (2, 1.0), "rx": (THETA_X, 1.0),
                     "ry": (THETA_Y, 1.0), "rz": (THETA_Z, -1.0)}
#: a 2-node element with one-point bending integration has no bending mode of its own: a free
#: shaft needs at least two elements for one
ANCF_MIN_ELEMENTS = 2
#: below this many elements per shaft the first bending frequency is off by more than ~2 %
ANCF_ADVISED_ELEMENTS = 8
ANCF_MASS_MODELS = ("corrected", "exudyn")
#: largest shear_penalty * shear correction factor accepted (1e5 worked, 3e5 broke down)
ANCF_MAX_PENALTY_PRODUCT = 1e5

_REFERENCE_SLOPES = (0.0, 1.0, 0.0, 0.0, 0.0, 1.0)


def ancf_options(options=None) -> dict:
    """Checked ANCF shaft options with defaults.

    Parameters
    ----------
    options : dict, optional
        ``mass``: ``"corrected"`` (default: the element's rotary inertia replaced by the
        section's, see the module docstring) or ``"exudyn"`` (the element's own, singular
        matrix); ``shear_penalty``: factor ``f_yz`` of the cross-section shear penalty
        (default 1e4; Exudyn's default is 1); ``stretch_penalty``: factors ``f_yy = f_zz``
        of the cross-section stretch penalty (default 1).

    Returns
    -------
    dict
        ``mass``, ``shear_penalty``, ``stretch_penalty``.

    Raises
    ------
    ValueError
        Unknown key or value out of range (the message names it).
    """
    out = {"mass": "corrected", "shear_penalty": 1e4, "stretch_penalty": 1.0}
    for key, value in dict(options or {}).items():
        if key not in out:
            raise ValueError(f"ancf.{key} = {value!r}: unknown ANCF option (expected one of "
                             f"{', '.join(out)})")
        if key == "mass":
            if value not in ANCF_MASS_MODELS:
                raise ValueError(f"ancf.mass = {value!r}: expected one of "
                                 f"{', '.join(ANCF_MASS_MODELS)}")
        else:
            try:
                value = float(value)
            except (TypeError, ValueError):
                raise ValueError(f"ancf.{key} = {value!r}: expected a number > 0") from None
            if not (value > 0.0 and np.isfinite(value)):
                raise ValueError(f"ancf.{key} = {value!r}: expected a number > 0")
        out[key] = value
    return out


def check_elements(elements) -> int:
    """``elements_per_shaft`` for ANCF shafts: an integer >= :data:`ANCF_MIN_ELEMENTS`;
    fewer than :data:`ANCF_ADVISED_ELEMENTS` warns (coarse)."""
    if isinstance(elements, bool) or int(elements) != elements or elements < ANCF_MIN_ELEMENTS:
        raise ValueError(
            f"elements_per_shaft = {elements!r}: expected an integer >= {ANCF_MIN_ELEMENTS} "
            f"for ANCF shafts (a 2-node ANCF element with one-point bending integration has "
            f"no bending mode of its own)")
    elements = int(elements)
    if elements < ANCF_ADVISED_ELEMENTS:
        warnings.warn(f"elements_per_shaft = {elements}: ANCF shafts this coarse are off by "
                      f"several % in bending (advised >= {ANCF_ADVISED_ELEMENTS}, ~16 for "
                      f"0.5 %)", stacklevel=3)
    return elements


def _element_slope_mass(section) -> np.ndarray:
    """(6, 6) rotary-inertia block over ``[r_y, r_z]`` of Exudyn's element, per unit of
    the shape-function product integral (its ``Winv = diag(0.5, 1, 1)`` rule)."""
    inertia = np.asarray(section.inertia, float)
    wiw = np.diag([0.5, 1.0, 1.0]) @ inertia @ np.diag([0.5, 1.0, 1.0])
    return np.block([[wiw, wiw], [wiw, wiw]])


def _section_slope_mass(section) -> np.ndarray:
    """(6, 6) continuum rotary inertia over ``[r_y, r_z]``: kinetic energy
    ``rho/2 (I_zz |r_y'|^2 + I_yy |r_z'|^2)`` (inertia = rho diag(J, I_yy, I_zz))."""
    inertia = np.asarray(section.inertia, float)
    return np.diag([inertia[2, 2]] * 3 + [inertia[1, 1]] * 3)


def ancf_mass_correction(section, length: float) -> np.ndarray:
    """Mass matrix (18, 18) to add to one ``ObjectANCFBeam`` so that its rotary inertia is
    the section's (module docstring).

    The element interpolates the slope vectors linearly, so both its own rotary mass and the
    continuum one are ``integral(N_a N_b) = length / 6 [[2, 1], [1, 2]]`` times a constant
    (6, 6) block over ``[r_y, r_z]``; the correction is the difference of the blocks.

    Parameters
    ----------
    section : exudyn.BeamSection
        The element's section (``inertia`` in kg m: rho diag(J, I_yy, I_zz)).
    length : float
        Element length (m).

    Returns
    -------
    ndarray, shape (18, 18)
        Over the coordinates of the element's two nodes (9 each).
    """
    block = _section_slope_mass(section) - _element_slope_mass(section)
    n = float(length) / 6.0 * np.array([[2.0, 1.0], [1.0, 2.0]])
    out = np.zeros((2 * NODE_SIZE, 2 * NODE_SIZE))
    for a in range(2):
        for b in range(2):
            out[NODE_SIZE * a + 3:NODE_SIZE * a + 9, NODE_SIZE * b + 3:NODE_SIZE * b + 9] = \
                n[a, b] * block
    return out


def _segment_damping(gb, s):
    """Section torsional damping (N m^2 s / rad) along shaft ``s`` matching the AMM, which
    lumps ``s.torsional_damping`` (N m s / rad) once per segment between consecutive
    stations (gears, motor and load couplings; :func:`models.gears.derived.torsion_springs`):
    ``c L_segment`` inside a segment (so its elements in series give ``c``), 0 outside the
    outer stations."""
    c = float(s.torsional_damping)
    st = torsion_stations(gb, s.name)

    def value(x):
        for xa, xb in zip(st[:-1], st[1:], strict=True):
            if xa <= x <= xb:
                return c * (xb - xa)
        return 0.0
    return value


def add_ancf_shaft(mbs, shaft, attachments=(), elements: int = 16, origin=(0.0, 0.0, 0.0),
                   shear_correction: float | None = None, options=None,
                   torsional_damping=0.0) -> BeamShaft:
    """Add a shaft along +x as ``ObjectANCFBeam`` elements on ``NodePointSlope23`` nodes.

    Parameters
    ----------
    mbs : exudyn.MainSystem
    shaft : models.description.gearbox.Shaft
    attachments : sequence of float
        Axial positions (m from the shaft start) that must be nodes.
    elements : int
        Target element count over the length (>= :data:`ANCF_MIN_ELEMENTS`).
    origin : array_like, shape (3,)
        Global position (m) of the shaft start.
    shear_correction : float, optional
        Shear correction factor (default Cowper's), :func:`models.exudyn.shafts.beam_section`.
    options : dict, optional
        :func:`ancf_options`.
    torsional_damping : float or callable
        Section torsional damping (N m^2 s / rad): damping moment = value * twist rate per
        length, added as a damping matrix on each element's twist; a callable gives it at
        an element's mid-point x (m).

    Returns
    -------
    BeamShaft
        ``nodes`` are the ``NodePointSlope23`` nodes, ``elements`` the ANCF objects;
        ``info`` has ``section``, ``options``, ``mass_correction_objects``.
    """
    import exudyn.itemInterface as eii  # noqa: N813

    opts = ancf_options(options)
    origin = np.asarray(origin, float)
    xs = beam_node_positions(shaft.length, attachments, elements)
    sec = beam_section(shaft, shear_correction)
    ks = cowper_shear_factor(shaft.poissons_ratio) if shear_correction is None \
        else float(shear_correction)
    if ks * opts["shear_penalty"] > ANCF_MAX_PENALTY_PRODUCT:
        raise ValueError(
            f"ancf.shear_penalty = {opts['shear_penalty']:g} with shear_correction = {ks:g}: "
            f"expected a product <= {ANCF_MAX_PENALTY_PRODUCT:g} (a stiffer cross-section "
            f"shear penalty makes the ANCF linearization break down: lower "
            f"ancf.shear_penalty)")
    sec.dampingMatrix = np.zeros((6, 6))  # not used by ObjectANCFBeam (damping added below)
    nodes = []
    for x in xs:
        ref = [origin[0] + x, origin[1], origin[2], *_REFERENCE_SLOPES]
        nodes.append(mbs.AddNode(eii.NodePointSlope23(referenceCoordinates=ref,
                                                      initialCoordinates=[0.0] * NODE_SIZE,
                                                      initialVelocities=[0.0] * NODE_SIZE)))
    sp, st = opts["shear_penalty"], opts["stretch_penalty"]
    elems, corr = [], []
    for i in range(len(xs) - 1):
        le = float(xs[i + 1] - xs[i])
        elems.append(mbs.AddObject(eii.ObjectANCFBeam(
            nodeNumbers=[nodes[i], nodes[i + 1]], length=le, sectionData=sec,
            crossSectionPenaltyFactor=[st, st, sp],
            visualization=eii.VObjectANCFBeam(show=False))))
        extra = {}
        if opts["mass"] == "corrected":
            extra["massMatrix"] = ancf_mass_correction(sec, le)
        d_sec = float(torsional_damping(0.5 * (xs[i] + xs[i + 1]))
                      if callable(torsional_damping) else torsional_damping)
        if d_sec > 0.0:
            # twist rate of the cross section (theta_x = (r_y.e_z - r_z.e_y) / 2), so that
            # the cross-section shear r_y.e_z + r_z.e_y is not damped
            w = np.zeros(2 * NODE_SIZE)
            w[[THETA_X, 7]] = -0.5, 0.5
            w[[NODE_SIZE + THETA_X, NODE_SIZE + 7]] = 0.5, -0.5
            extra["dampingMatrix"] = d_sec / le * np.outer(w, w)
        if extra:
            extra.setdefault("massMatrix", np.zeros((2 * NODE_SIZE, 2 * NODE_SIZE)))
            corr.append(mbs.AddObject(eii.ObjectGenericODE2(nodeNumbers=[nodes[i], nodes[i + 1]],
                                                            **extra)))
    return BeamShaft(name=shaft.name, x=xs, nodes=nodes, elements=elems, origin=origin,
                     info={"section": sec, "shear_correction": shear_correction,
                           "options": opts, "extra_objects": corr})


def gear_mass_matrix(mass: float, polar_inertia: float, diametral_inertia: float) -> np.ndarray:
    """(9, 9) mass matrix of a rigid gear on a ``NodePointSlope23`` node (small rotations:
    theta_x = q[5], theta_y = q[6], theta_z = -q[3])."""
    m = np.zeros((NODE_SIZE, NODE_SIZE))
    m[0, 0] = m[1, 1] = m[2, 2] = mass
    m[THETA_X, THETA_X] = polar_inertia
    m[THETA_Y, THETA_Y] = diametral_inertia
    m[THETA_Z, THETA_Z] = diametral_inertia
    return m


def build_ancf_shafts(mbs, eii, h, elements, senses, centres, shear_correction,
                      options=None) -> None:
    """Fill an :class:`models.exudyn.handle.ExudynGearbox` handle with ANCF shafts, gears,
    bearings, motor and load (the ``shafts="ancf"`` branch of ``build_exudyn_gearbox``).

    Mirrors the beam-shaft builder: nodes at gears, bearings, motor and load; gears add
    their mass, polar and diametral inertia to their node (:func:`gear_mass_matrix`);
    bearings are ``CartesianSpringDamper``\\ s from ground to ``MarkerNodePosition``; each
    shaft's first bearing node is held axially; motor and load are 1-coordinate rotors
    coupled to their node's torsion coordinate by ``CoordinateSpringDamper``\\ s.
    """
    elements = check_elements(elements)
    opts = ancf_options(options)
    if opts["mass"] != "corrected":
        raise ValueError(
            f"ancf.mass = {opts['mass']!r}: expected 'corrected' for a gearbox (Exudyn's own "
            f"ANCF mass matrix is singular, 3 massless coordinates per node, and halves the "
            f"shafts' rotary inertia; eigenvalues, Floquet analysis and the static start need "
            f"a regular one)")
    gb = h.gearbox
    ground = mbs.AddObject(eii.ObjectGround())
    h.info["node_size"] = {}
    h.info["node_reference"] = {}
    shafts = {}
    for s in gb.shafts:
        pts = shaft_attachment_points(gb, s.name)
        yz = centres[s.name]
        b = add_ancf_shaft(mbs, s, pts, elements, origin=(0.0, yz[0], yz[1]),
                           shear_correction=shear_correction, options=opts,
                           torsional_damping=_segment_damping(gb, s))
        shafts[s.name] = b
        h.shaft_nodes[s.name] = list(b.nodes)
        for n, xn in zip(b.nodes, b.x, strict=True):
            h.info["node_size"][n] = NODE_SIZE
            h.info["node_reference"][n] = np.array([xn, yz[0], yz[1], *_REFERENCE_SLOPES])
        h.sensor_nodes.extend(b.nodes)
    h.info["beams"] = shafts
    h.info["ancf_options"] = opts
    pmap = h.info["point_map"] = NodePointMap(shafts, POINT_COORDINATES)
    for body in h.info["elements"].bodies:
        if body.kind != "rotor":
            body_realisation(body.kind, "ancf")(mbs, eii, h, pmap, body)
    add_node_supports_and_rotors(mbs, eii, h, pmap, ground, senses, theta_coordinate=THETA_X)


def add_ancf_gear(mbs, eii, h, pmap, body) -> None:
    """The ``"lumped"`` gear body on an ANCF node: an ``ObjectGenericODE2`` with
    :func:`gear_mass_matrix` (mass, polar and diametral inertia of the core's body)."""
    point = h.info["elements"].points[body.point]
    node = pmap.node(point)
    mbs.AddObject(eii.ObjectGenericODE2(
        nodeNumbers=[node],
        massMatrix=gear_mass_matrix(body.mass, body.inertia[0], body.inertia[1])))
    record_gear_node(h, body.name, node, THETA_X, h.info["senses"][point.shaft])


register_body("lumped", "ancf", add_ancf_gear)


def _rotation(theta) -> np.ndarray:
    """Rotation matrix of the rotation vector ``theta`` (rad), Rodrigues' formula."""
    a = float(np.linalg.norm(theta))
    if a == 0.0:
        return np.eye(3)
    k = np.asarray(theta, float) / a
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(a) * kx + (1.0 - math.cos(a)) * (kx @ kx)


def finite_rotation_slopes(handle, q) -> np.ndarray:
    """Make the slope coordinates of a linear (small-rotation) state exact rotations.

    A linear static solution gives each node's slope vectors ``e + theta x e``: for the
    testbed's static torsional wind-up (0.04 rad) their length is off by theta^2 / 2
    (8e-4), which the element's cross-section stretch penalty (E A) turns into a spurious
    load at the start of a time integration.  Each ANCF node's slope vectors are replaced by
    ``R(theta) e`` (Rodrigues, theta = (q[5] - q[7]) / 2, q[6], -q[3]) plus the
    cross-section deformation part of the linear state; other coordinates are unchanged.

    Parameters
    ----------
    handle : ExudynGearbox
        Assembled, ANCF shafts.
    q : array_like, shape (n_ode2,)
        Coordinates (vibration part, without reference values).

    Returns
    -------
    ndarray, shape (n_ode2,)
    """
    q = np.array(q, float)
    ey, ez = np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])
    for nodes in handle.shaft_nodes.values():
        for n in nodes:
            i = handle.coordinate(n, 0)
            d = q[i:i + NODE_SIZE]
            theta = np.array([0.5 * (d[5] - d[7]), d[6], -d[3]])
            R = _rotation(theta)
            dy = d[3:6] - np.cross(theta, ey)  # cross-section deformation part
            dz = d[6:9] - np.cross(theta, ez)
            q[i + 3:i + 6] = R @ ey - ey + dy
            q[i + 6:i + 9] = R @ ez - ez + dz
    return q
