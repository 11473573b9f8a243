"""Exudyn items shared by the shaft models: rotors, coordinate springs, holds, bearings, drive.

Every function takes the ``exudyn.itemInterface`` module as ``eii`` (imported by the caller,
so this module imports no Exudyn at import time) and the :class:`~models.exudyn.handle.
ExudynGearbox` handle ``h`` it records its items in (``dofs``, ``constrained``,
``bearing_terms``, ``sensor_nodes``, ``info["node_size"]``).  Units: m, kg, N, s, rad.
"""

from __future__ import annotations

import numpy as np

from models.gears.geometry import shaft_speed_ratios

__all__ = [
    "add_coordinate_spring",
    "add_drive_and_load",
    "add_node_bearings_and_rotors",
    "add_rotor",
    "hold_coordinate",
    "node_mesh_side_terms",
    "shaft_attachment_points",
]


def add_rotor(mbs, eii, inertia: float) -> int:
    """A one-coordinate rotor: ``NodeGenericODE2`` with an ``ObjectGenericODE2`` of inertia
    ``inertia`` (kg m^2); returns the node number."""
    n = mbs.AddNode(eii.NodeGenericODE2(referenceCoordinates=[0.0], initialCoordinates=[0.0],
                                        initialCoordinates_t=[0.0], numberOfODE2Coordinates=1))
    mbs.AddObject(eii.ObjectGenericODE2(nodeNumbers=[n], massMatrix=np.array([[inertia]])))
    return n


def add_coordinate_spring(mbs, eii, na, ca: int, nb, cb: int, k: float, c: float) -> int:
    """``CoordinateSpringDamper`` (stiffness ``k``, damping ``c``) between coordinate ``ca`` of
    node ``na`` and ``cb`` of node ``nb``; returns the object number."""
    ma = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=na, coordinate=ca))
    mb = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=nb, coordinate=cb))
    return mbs.AddObject(eii.CoordinateSpringDamper(markerNumbers=[ma, mb], stiffness=k,
                                                    damping=c))


def hold_coordinate(mbs, eii, h, node, coord: int) -> None:
    """Hold coordinate ``coord`` of ``node`` at 0 by a ``CoordinateConstraint`` to a ground
    node (one ground node per handle, ``h.info["ground_node"]``); recorded in
    ``h.constrained``."""
    ground = h.info.setdefault("ground_node", mbs.AddNode(eii.NodePointGround()))
    mg = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=ground, coordinate=0))
    mn = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=node, coordinate=coord))
    mbs.AddObject(eii.CoordinateConstraint(markerNumbers=[mg, mn]))
    h.constrained.append((node, coord))


def shaft_attachment_points(gb, shaft_name: str) -> list[float]:
    """Axial positions (m) on a shaft that must be nodes of a discretized shaft: its gears,
    then its bearings, then the motor and the load coupling if on this shaft."""
    pts = [g.position for g in gb.gears if g.shaft == shaft_name]
    pts += [b.position for b in gb.bearings if b.shaft == shaft_name]
    if gb.motor.shaft == shaft_name:
        pts.append(gb.motor.position)
    if gb.load.shaft == shaft_name:
        pts.append(gb.load.position)
    return pts


def add_node_bearings_and_rotors(mbs, eii, h, gb, shafts, ground, senses,
                                 theta_coordinate: int) -> None:
    """Bearings and the motor and load rotors on discretized (node-based) shafts.

    Bearings are Cartesian spring-dampers from ground to the shaft node at each bearing, the
    first bearing of each shaft also holding the axial motion; the motor and load rotors
    have one coordinate each, the physical rotation about +x, coupled to the shaft node's
    rotation coordinate ``theta_coordinate``.  Shared by the beam and ANCF shafts.

    Parameters
    ----------
    mbs : exudyn.MainSystem
    eii : module
        ``exudyn.itemInterface``.
    h : ExudynGearbox
        Handle being built (``bearing_terms``, ``dofs``, ``sensor_nodes``, ``constrained``
        and ``info["node_size"]`` are filled).
    gb : Gearbox
    shafts : dict
        Shaft name -> shaft with ``node_at(x)`` and ``origin`` (m, (3,)), e.g.
        :class:`models.exudyn.shafts.BeamShaft`.
    ground : int
        Ground object number.
    senses : dict
        Shaft name -> nominal rotation sense (+1 / -1).
    theta_coordinate : int
        Node coordinate of the shaft's rotation about x.
    """
    held = set()
    for b in gb.bearings:
        bs = shafts[b.shaft]
        node = bs.node_at(b.position)
        pos = bs.origin + np.array([b.position, 0.0, 0.0])
        mg = mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=ground, localPosition=list(pos)))
        mn = mbs.AddMarker(eii.MarkerNodePosition(nodeNumber=node))
        mbs.AddObject(eii.CartesianSpringDamper(
            markerNumbers=[mg, mn], stiffness=[0.0, b.stiffness_y, b.stiffness_z],
            damping=[0.0, b.damping_y, b.damping_z]))
        if b.shaft not in held:
            hold_coordinate(mbs, eii, h, node, 0)
            held.add(b.shaft)
        h.bearing_terms.append(([(node, 1, 1.0)], [(node, 2, 1.0)],
                                (b.stiffness_y, b.stiffness_z), (b.damping_y, b.damping_z)))
    for key, part in (("motor", gb.motor), ("load", gb.load)):
        rn = add_rotor(mbs, eii, part.inertia)
        h.info["node_size"][rn] = 1
        node = shafts[part.shaft].node_at(part.position)
        add_coordinate_spring(mbs, eii, rn, 0, node, theta_coordinate,
                              part.coupling_stiffness, part.coupling_damping)
        h.dofs[f"theta.{key}"] = (rn, 0, senses[part.shaft])
        h.sensor_nodes.append(rn)


def add_drive_and_load(mbs, eii, h, drive: str) -> None:
    """The load torque on the load rotor and the drive on the motor rotor.

    ``drive="speed"``: the motor's vibration angle is held at 0 (prescribed speed);
    ``"torque"``: the motor carries the torque balancing the load through the speed ratio.
    The load torque (N m) acts against the load's nominal rotation sense.
    """
    gb = h.gearbox
    mnode, mc = h.dofs["theta.motor"][:2]
    lnode, lc, lsense = h.dofs["theta.load"]
    ratio = float(shaft_speed_ratios(gb)[gb.load.shaft])
    if gb.load.torque != 0.0:
        m = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=lnode, coordinate=lc))
        mbs.AddLoad(eii.LoadCoordinate(markerNumber=m, load=-lsense * gb.load.torque))
    if drive == "speed":
        hold_coordinate(mbs, eii, h, mnode, mc)
    elif gb.load.torque != 0.0:
        m = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=mnode, coordinate=mc))
        msense = h.dofs["theta.motor"][2]
        mbs.AddLoad(eii.LoadCoordinate(markerNumber=m, load=msense * gb.load.torque * ratio))


def node_mesh_side_terms(h, theta_coordinate: int):
    """The ``info["mesh_side_terms"]`` function of node-based shafts (beam, ANCF).

    Each gear's part of the mesh deflection: its node's rotation coordinate
    ``theta_coordinate`` times the sense and base radius, and its y, z translations along the
    line of action (the driven gear's with the opposite sign).

    Parameters
    ----------
    h : ExudynGearbox
        Handle whose ``gear_nodes`` are set.
    theta_coordinate : int
        Node coordinate of the rotation about x.

    Returns
    -------
    callable
        ``side_terms(geo) -> (driver terms, driven terms)``, lists of (node, coordinate,
        weight) for a :func:`models.gears.geometry.mesh_geometry` entry.
    """

    def side_terms(geo):
        la = geo.line_of_action
        na, nb = h.gear_nodes[geo.driver], h.gear_nodes[geo.driven]
        ta = [(na, theta_coordinate, geo.sense_driver * geo.base_radius_driver),
              (na, 1, la[0]), (na, 2, la[1])]
        tb = [(nb, theta_coordinate, -geo.sense_driven * geo.base_radius_driven),
              (nb, 1, -la[0]), (nb, 2, -la[1])]
        return ta, tb

    return side_terms
