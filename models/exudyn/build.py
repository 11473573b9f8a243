"""Build a gearbox description into an Exudyn ``MainSystem``; analyses on top of it.

:func:`build_exudyn_gearbox` adds the whole gearbox to an existing system and returns an
:class:`ExudynGearbox` handle.  Three shaft models:

``"beam"``   every shaft a chain of ``ObjectBeamGeometricallyExact`` elements on
             ``NodeRigidBodyRxyz`` nodes (nodes at gears, bearings, motor and load); gears are
             ``ObjectRigidBody`` items sharing their node (mass, polar and diametral inertia);
             torsion, bending in Y and Z, shear and axial stiffness come from the beam; the
             axial coordinate of each shaft's first bearing node is held; bearings are
             ``CartesianSpringDamper``\\ s to ground; motor and load are 1-coordinate rotors
             coupled to their shaft node's x rotation by ``CoordinateSpringDamper``\\ s.
``"ancf"``   every shaft a chain of 3D ANCF beams (``ObjectANCFBeam``, nodes with position
             and slope coordinates; :mod:`models.exudyn.ancf`, which also documents what
             was corrected in Exudyn's element); otherwise as ``"beam"``.
``"modal"``  the AMM structure in Exudyn items: one ``NodeGenericODE2`` per torsional DOF
             (motor, gears, load; lumped shaft torsion of
             :func:`models.gears.derived.torsion_springs`
             as ``CoordinateSpringDamper``\\ s), and per shaft one ``NodeGenericODE2`` with the
             Ritz coordinates of both bending planes (``ObjectGenericODE2`` with the shaft's
             modal mass and stiffness; the default basis is the AMM one of
             :mod:`models.shaft_basis`); gears add their mass and diametral inertia through
             mode-shape rows, bearings their stiffness and damping.

Coordinates are vibrations about the nominal rigid rotation (the shafts do not spin); the mesh
phase is ``order * motor angle / 2 pi``.  Faults (``[[faults]]``) enter the Python mesh laws
as in the AMM model: the faulted, revolution-periodic stiffness of
:func:`models.gears.faults.faulted_stiffness_model` and the unloaded transmission error of
:mod:`models.gears.transmission_error` (runout, pitch errors); the symbolic mesh route and the
Floquet sampling (:func:`exudyn_periodic_system`) refuse faulted descriptions.  Torsional
vibration angles are reported in each gear's own nominal rotation sense.  Units: m, kg, N, s, rad.

This module gathers the public names of the modules that do the work (users' scripts import
them from here):

* :mod:`models.exudyn.handle` -- :class:`ExudynGearbox`;
* :mod:`models.exudyn.builder` -- :func:`build_exudyn_gearbox`, :func:`new_system`, the steps
  in :mod:`models.exudyn.structure`, :mod:`models.exudyn.connectors`,
  :mod:`models.exudyn.mesh_elements`;
* :mod:`models.exudyn.analyses` -- :func:`exudyn_natural_frequencies`,
  :func:`exudyn_periodic_system`;
* :mod:`models.exudyn.simulate` -- :func:`simulate_exudyn`, :func:`default_simulation_settings`,
  :class:`AllocationCheck`;
* :mod:`models.exudyn.static` -- :func:`static_initial_state`, :func:`solve_static_state`.
"""

from __future__ import annotations

from models.exudyn.analyses import exudyn_natural_frequencies, exudyn_periodic_system
from models.exudyn.builder import MESH_FUNCTIONS, SHAFT_MODELS, build_exudyn_gearbox, new_system
from models.exudyn.handle import ExudynGearbox
from models.exudyn.simulate import AllocationCheck, default_simulation_settings, simulate_exudyn
from models.exudyn.static import solve_static_state, static_initial_state

__all__ = [
    "AllocationCheck",
    "ExudynGearbox",
    "MESH_FUNCTIONS",
    "SHAFT_MODELS",
    "build_exudyn_gearbox",
    "default_simulation_settings",
    "exudyn_natural_frequencies",
    "exudyn_periodic_system",
    "new_system",
    "simulate_exudyn",
    "static_initial_state",
    "solve_static_state",
]
