"""The gearbox structure in Exudyn items: shafts, gear bodies, bearings, motor and load rotors.

One builder per shaft model (:data:`STRUCTURE_BUILDERS`): ``"beam"``
(:func:`build_beam_structure`), ``"modal"`` (:func:`build_modal_structure`) and ``"ancf"``
(:func:`models.exudyn.ancf.build_ancf_shafts`).  Each fills the handle's ``dofs``,
``gear_nodes``, ``shaft_nodes``, ``gear_translation_terms``, ``bearing_terms``,
``sensor_nodes``, ``info["node_size"]`` / ``info["node_reference"]`` and
``info["mesh_side_terms"]``: a function of a :class:`models.gears.geometry.MeshGeometry`
giving the two gears' parts of the mesh deflection as (node, coordinate, weight) terms.
See :mod:`models.exudyn.build` for the three models.  Units: m, kg, N, s, rad.
"""

from __future__ import annotations

import numpy as np

from models.exudyn.ancf import build_ancf_shafts
from models.exudyn.connectors import (
    add_coordinate_spring,
    add_node_bearings_and_rotors,
    add_rotor,
    node_mesh_side_terms,
    shaft_attachment_points,
)
from models.exudyn.shafts import add_beam_shaft, torsion_stations
from models.gears.derived import gear_mass, torsion_springs, torsional_dofs, torsional_inertias
from models.gears.geometry import rotation_senses, shaft_centres
from models.shaft_basis import make_shaft_basis

__all__ = [
    "STRUCTURE_BUILDERS",
    "add_structure",
    "build_beam_structure",
    "build_modal_structure",
]


def add_structure(mbs, eii, h, shafts: str, options: dict) -> None:
    """Add the structure of shaft model ``shafts`` (a key of :data:`STRUCTURE_BUILDERS`).

    Parameters
    ----------
    mbs : exudyn.MainSystem
    eii : module
        ``exudyn.itemInterface``.
    h : ExudynGearbox
        Handle being built.
    shafts : {"beam", "modal", "ancf"}
    options : dict
        ``elements_per_shaft``, ``modes_per_plane``, ``basis``, ``shear_correction``,
        ``ancf`` (as ``h.info["build_options"]``); each builder takes the ones it uses.
    """
    STRUCTURE_BUILDERS[shafts](mbs, eii, h, options)


def _beam(mbs, eii, h, options):
    gb = h.gearbox
    build_beam_structure(mbs, eii, h, options["elements_per_shaft"], rotation_senses(gb),
                         shaft_centres(gb), options["shear_correction"])


def _ancf(mbs, eii, h, options):
    gb = h.gearbox
    build_ancf_shafts(mbs, eii, h, options["elements_per_shaft"], rotation_senses(gb),
                      shaft_centres(gb), options["shear_correction"], options["ancf"])


def _modal(mbs, eii, h, options):
    build_modal_structure(mbs, eii, h, options["modes_per_plane"], options["basis"])


#: shaft model -> builder ``(mbs, eii, handle, options)``
STRUCTURE_BUILDERS = {"beam": _beam, "modal": _modal, "ancf": _ancf}


def build_beam_structure(mbs, eii, h, elements: int, senses: dict, centres: dict,
                         shear_correction: float | None) -> None:
    """Beam shafts (``ObjectBeamGeometricallyExact`` on ``NodeRigidBodyRxyz``), gears as
    ``ObjectRigidBody`` items on their node, bearings, motor and load rotors.

    Parameters
    ----------
    mbs : exudyn.MainSystem
    eii : module
        ``exudyn.itemInterface``.
    h : ExudynGearbox
        Handle being built.
    elements : int
        Target beam elements per shaft.
    senses : dict
        Shaft name -> nominal rotation sense.
    centres : dict
        Shaft name -> (y, z) of its axis (m).
    shear_correction : float or None
        Beam shear correction factor (default Cowper's).
    """
    ground = mbs.AddObject(eii.ObjectGround())
    h.info["node_size"] = {}
    h.info["node_reference"] = {}
    beams = {s.name: _add_beam(mbs, eii, h, s, elements, centres[s.name], shear_correction)
             for s in h.gearbox.shafts}
    h.info["beams"] = beams
    _add_rigid_gears(mbs, eii, h, beams, senses)
    # bearings; axial restraint at each shaft's first bearing
    add_node_bearings_and_rotors(mbs, eii, h, h.gearbox, beams, ground, senses,
                                 theta_coordinate=3)
    h.info["mesh_side_terms"] = node_mesh_side_terms(h, theta_coordinate=3)


def _add_beam(mbs, eii, h, s, elements, yz, shear_correction):
    gb = h.gearbox
    pts = shaft_attachment_points(gb, s.name)
    b = add_beam_shaft(mbs, s, pts, elements, origin=(0.0, yz[0], yz[1]),
                       shear_correction=shear_correction)
    if s.torsional_damping > 0.0:
        # Shaft.torsional_damping as the AMM has it (models.gears.derived.torsion_springs): one
        # torsional dashpot per segment between consecutive stations (gears, motor and
        # load couplings), parallel to the beam.  ObjectBeamGeometricallyExact ignores
        # its section dampingMatrix in Exudyn 1.13.6 (docs/exudyn_notes.md), so the
        # section damping set here before was lost.
        stations = torsion_stations(gb, s.name)
        for xa, xb in zip(stations[:-1], stations[1:], strict=True):
            add_coordinate_spring(mbs, eii, b.node_at(xa), 3, b.node_at(xb), 3, 0.0,
                                  s.torsional_damping)
    h.shaft_nodes[s.name] = list(b.nodes)
    for n, xn in zip(b.nodes, b.x, strict=True):
        h.info["node_size"][n] = 6
        h.info["node_reference"][n] = np.array([xn, yz[0], yz[1], 0.0, 0.0, 0.0])
    h.sensor_nodes.extend(b.nodes)
    return b


def _add_rigid_gears(mbs, eii, h, beams, senses):
    """Gears: rigid bodies sharing the beam node."""
    gb = h.gearbox
    for g in gb.gears:
        node = beams[g.shaft].node_at(g.position)
        gm = gear_mass(gb, g.name)
        mbs.AddObject(eii.ObjectRigidBody(nodeNumber=node, mass=gm.mass,
                                          inertia=[gm.polar_inertia, gm.diametral_inertia,
                                                   gm.diametral_inertia, 0.0, 0.0, 0.0]))
        h.gear_nodes[g.name] = node
        h.dofs[f"theta.{g.name}"] = (node, 3, senses[g.shaft])
        h.dofs[f"{g.name}.y"] = (node, 1, 1)
        h.dofs[f"{g.name}.z"] = (node, 2, 1)
        h.gear_translation_terms[g.name] = ([(node, 1, 1.0)], [(node, 2, 1.0)])


def build_modal_structure(mbs, eii, h, modes_per_plane: int, basis: str) -> None:
    """The AMM structure in Exudyn items (``shafts="modal"``).

    One ``NodeGenericODE2`` per torsional DOF (motor, gears, load) with the lumped shaft
    torsion springs, per shaft one ``NodeGenericODE2`` with the Ritz coordinates of both
    bending planes (``ObjectGenericODE2`` with the modal mass and stiffness), gears' mass and
    diametral inertia and the bearings through mode-shape rows.

    Parameters
    ----------
    mbs : exudyn.MainSystem
    eii : module
        ``exudyn.itemInterface``.
    h : ExudynGearbox
        Handle being built.
    modes_per_plane : int
        Ritz functions per shaft and bending plane.
    basis : str
        Ritz basis kind (:func:`models.shaft_basis.make_shaft_basis`).
    """
    h.info["node_size"] = {}
    h.info["node_reference"] = {}
    tnode = _add_torsion_chain(mbs, eii, h)
    bases, snode = {}, {}
    for s in h.gearbox.shafts:
        bases[s.name], snode[s.name] = _add_modal_shaft(mbs, eii, h, s, modes_per_plane, basis)
    h.info["bases"] = bases
    h.info["shaft_modal_nodes"] = snode

    def rows(shaft, x, d=0):
        B = bases[shaft]
        p = B.evaluate(np.array([x]), d)[0]
        nf = B.n_functions
        n = snode[shaft]
        return ([(n, k, float(p[k])) for k in range(nf)],
                [(n, nf + k, float(p[k])) for k in range(nf)])

    _add_modal_gears(mbs, eii, h, bases, snode, tnode, rows)
    _add_modal_bearings(mbs, eii, h, bases, snode, rows)
    h.info["mesh_side_terms"] = _modal_side_terms(h, tnode, rows)


def _add_torsion_chain(mbs, eii, h):
    """Torsion: one node per torsional DOF, coordinate = angle in the nominal sense."""
    gb = h.gearbox
    inertia = torsional_inertias(gb)
    tnode = {}
    for name in torsional_dofs(gb):
        n = add_rotor(mbs, eii, inertia[name])
        tnode[name] = n
        h.info["node_size"][n] = 1
        h.dofs[f"theta.{name}"] = (n, 0, 1)
        h.sensor_nodes.append(n)
    for sp in torsion_springs(gb):
        add_coordinate_spring(mbs, eii, tnode[sp.a], 0, tnode[sp.b], 0, sp.stiffness,
                              sp.damping)
    return tnode


def _add_modal_shaft(mbs, eii, h, s, modes_per_plane, basis):
    """Bending: one node per shaft with [y-plane coords, z-plane coords]."""
    gb = h.gearbox
    pts = [g.position for g in gb.gears if g.shaft == s.name]
    pts += [b.position for b in gb.bearings if b.shaft == s.name]
    B = make_shaft_basis(s.length, modes_per_plane, basis, pts)
    nf = B.n_functions
    x, w = B.quadrature()
    phi, dphi, ddphi = (B.evaluate(x, d) for d in range(3))
    Ms = (s.density * s.area * phi.T @ (w[:, None] * phi)
          + s.density * s.second_moment * dphi.T @ (w[:, None] * dphi))
    Ks = s.youngs_modulus * s.second_moment * ddphi.T @ (w[:, None] * ddphi)
    Z = np.zeros((nf, nf))
    n = mbs.AddNode(eii.NodeGenericODE2(referenceCoordinates=[0.0] * 2 * nf,
                                        initialCoordinates=[0.0] * 2 * nf,
                                        initialCoordinates_t=[0.0] * 2 * nf,
                                        numberOfODE2Coordinates=2 * nf))
    h.info["node_size"][n] = 2 * nf
    h.shaft_nodes[s.name] = [n]
    h.sensor_nodes.append(n)
    mbs.AddObject(eii.ObjectGenericODE2(nodeNumbers=[n], massMatrix=np.block([[Ms, Z],
                                                                             [Z, Ms]]),
                                        stiffnessMatrix=np.block([[Ks, Z], [Z, Ks]])))
    return B, n


def _add_modal_gears(mbs, eii, h, bases, snode, tnode, rows):
    gb = h.gearbox
    for g in gb.gears:
        B = bases[g.shaft]
        nf = B.n_functions
        p0 = B.evaluate(np.array([g.position]), 0)[0]
        p1 = B.evaluate(np.array([g.position]), 1)[0]
        gm = gear_mass(gb, g.name)
        Mg = gm.mass * np.outer(p0, p0) + gm.diametral_inertia * np.outer(p1, p1)
        Z = np.zeros((nf, nf))
        # the gear's rigid body (mass, tilt inertia) seen through the mode-shape rows
        mbs.AddObject(eii.ObjectGenericODE2(nodeNumbers=[snode[g.shaft]],
                                            massMatrix=np.block([[Mg, Z], [Z, Mg]])))
        h.gear_nodes[g.name] = tnode[g.name]
        h.gear_translation_terms[g.name] = rows(g.shaft, g.position)


def _add_modal_bearings(mbs, eii, h, bases, snode, rows):
    for b in h.gearbox.bearings:
        B = bases[b.shaft]
        nf = B.n_functions
        p0 = B.evaluate(np.array([b.position]), 0)[0]
        P = np.outer(p0, p0)
        Z = np.zeros((nf, nf))
        mbs.AddObject(eii.ObjectGenericODE2(
            nodeNumbers=[snode[b.shaft]], massMatrix=np.zeros((2 * nf, 2 * nf)),
            stiffnessMatrix=np.block([[b.stiffness_y * P, Z], [Z, b.stiffness_z * P]]),
            dampingMatrix=np.block([[b.damping_y * P, Z], [Z, b.damping_z * P]])))
        ty, tz = rows(b.shaft, b.position)
        h.bearing_terms.append((ty, tz, (b.stiffness_y, b.stiffness_z),
                                (b.damping_y, b.damping_z)))


def _modal_side_terms(h, tnode, rows):
    gb = h.gearbox

    def side_terms(geo):
        la = geo.line_of_action
        out = []
        for gear, shaft, sign, rb in ((geo.driver, geo.driver_shaft, 1.0,
                                       geo.base_radius_driver),
                                      (geo.driven, geo.driven_shaft, -1.0,
                                       geo.base_radius_driven)):
            ty, tz = rows(shaft, gb.gear(gear).position)
            t = [(tnode[gear], 0, sign * rb)]
            t += [(n, c, sign * la[0] * w) for n, c, w in ty]
            t += [(n, c, sign * la[1] * w) for n, c, w in tz]
            out.append(t)
        return out[0], out[1]

    return side_terms
