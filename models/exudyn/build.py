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
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from models.description.gearbox import Gearbox
from models.exudyn.mesh import (
    MeshLaw,
    add_symbolic_mesh,
    add_symbolic_meshes,
    python_mesh_function,
    python_mesh_jacobian,
    python_meshes_function,
    python_meshes_jacobian,
)
from models.exudyn.shafts import add_beam_shaft, finite_rotation_parameters, torsion_stations
from models.gears.derived import (
    gear_mass,
    mesh_damping,
    mesh_stiffness_model,
    torsion_springs,
    torsional_dofs,
    torsional_inertias,
)
from models.gears.geometry import (
    fundamental_hz,
    mesh_frequencies_hz,
    mesh_geometry,
    mesh_orders,
    rotation_senses,
    shaft_centres,
    shaft_speed_ratios,
)
from models.gears.transmission_error import (
    describe_faults,
    fault_fundamental_hz,
    faults_note,
    mesh_transmission_error,
)
from models.shaft_basis import DEFAULT_BASIS, DEFAULT_MODES_PER_PLANE, make_shaft_basis

__all__ = [
    "AllocationCheck",
    "ExudynGearbox",
    "build_exudyn_gearbox",
    "default_simulation_settings",
    "exudyn_natural_frequencies",
    "exudyn_periodic_system",
    "new_system",
    "simulate_exudyn",
    "static_initial_state",
    "solve_static_state",
]

SHAFT_MODELS = ("beam", "modal", "ancf")
MESH_FUNCTIONS = ("python", "symbolic", "linear")


@dataclass
class ExudynGearbox:
    """Handle of a gearbox built into an Exudyn system.

    Linear output rows are stored as lists of ``(node, coordinate, weight)`` terms and turned
    into dense rows over the system's ODE2 coordinates after ``mbs.Assemble()``
    (:meth:`row`).

    Attributes
    ----------
    mbs : exudyn.MainSystem
    gearbox : Gearbox
    model : {"beam", "modal"}
    dofs : dict
        Named scalar DOFs -> (node, coordinate): ``theta.<motor|gear|load>`` (vibration angle
        in the nominal sense, rad) and, for the beam model, ``<gear>.y`` / ``<gear>.z`` (m).
    gear_nodes : dict
        Gear name -> node (beam: its ``NodeRigidBodyRxyz``; modal: the torsion node).
    shaft_nodes : dict
        Shaft name -> list of nodes (beam) or [modal node] (modal).
    mesh_objects : list
        Mesh element object number per mesh (the same combined element for every mesh
        with the Python mesh function, see ``combine_python_meshes``).
    mesh_terms : list of list
        Per mesh the deflection ``u`` as (node, coordinate, weight) terms.
    mesh_laws : list of MeshLaw
    gear_translation_terms : dict
        Gear -> ([y terms], [z terms]).
    bearing_terms : list
        Per bearing ([y terms], [z terms], (k_y, k_z), (c_y, c_z)).
    sensors : dict
        Sensor name -> sensor number (node coordinate sensors feeding :meth:`outputs`).
    constrained : list
        (node, coordinate) held by ``CoordinateConstraint``.
    mesh_frequencies_hz : dict
    fundamental_hz : float
        Common fundamental (Hz) of the mesh frequencies and, with faults, of the fault
        periods (:func:`models.gears.transmission_error.fault_fundamental_hz`).
    """

    mbs: object
    gearbox: Gearbox
    model: str
    dofs: dict = field(default_factory=dict)
    gear_nodes: dict = field(default_factory=dict)
    shaft_nodes: dict = field(default_factory=dict)
    mesh_objects: list = field(default_factory=list)
    mesh_terms: list = field(default_factory=list)
    mesh_laws: list = field(default_factory=list)
    gear_translation_terms: dict = field(default_factory=dict)
    bearing_terms: list = field(default_factory=list)
    sensors: dict = field(default_factory=dict)
    sensor_nodes: list = field(default_factory=list)
    constrained: list = field(default_factory=list)
    mesh_frequencies_hz: dict = field(default_factory=dict)
    fundamental_hz: float = 0.0
    speed_rpm: float = 0.0
    info: dict = field(default_factory=dict)

    @property
    def period(self) -> float:
        """Common period (s) of the mesh stiffness variation and transmission errors."""
        return 1.0 / self.fundamental_hz

    def coordinate(self, node, coordinate: int = 0) -> int:
        """Global ODE2 index of a node coordinate (system must be assembled)."""
        return int(self.mbs.GetNodeODE2Index(node)) + int(coordinate)

    def dof_index(self, name: str) -> int:
        """Global ODE2 index of a named DOF (see ``dofs``)."""
        node, c = self.dofs[name][:2]
        return self.coordinate(node, c)

    def modal_index(self, name: str) -> int:
        """Global ODE2 index of a DOF named as in the AMM model (modal shafts only):
        ``theta.<motor|gear|load>`` or ``<shaft>.<y|z>.<k>`` (k-th Ritz function)."""
        if name.startswith("theta."):
            return self.dof_index(name)
        shaft, plane, k = name.split(".")
        nf = self.info["bases"][shaft].n_functions
        node = self.info["shaft_modal_nodes"][shaft]
        return self.coordinate(node, int(k) + (nf if plane == "z" else 0))

    def row(self, terms) -> np.ndarray:
        """Dense row (n_ode2,) of a linear output given as (node, coordinate, weight) terms."""
        r = np.zeros(int(self.mbs.systemData.ODE2Size()))
        for node, c, w in terms:
            r[self.coordinate(node, c)] += w
        return r

    def constrained_coordinates(self) -> list[int]:
        """Global ODE2 indices held by constraints (motor angle, axial restraints)."""
        return sorted(self.coordinate(n, c) for n, c in self.constrained)

    def mesh_deflection_rows(self) -> np.ndarray:
        """(n_mesh, n_ode2): u = rows @ q (m)."""
        return np.array([self.row(t) for t in self.mesh_terms])

    def mesh_deflections(self, q=None) -> np.ndarray:
        """Mesh deflections (m) at the current (or given) coordinates."""
        q = self.mbs.systemData.GetODE2Coordinates() if q is None else q
        return self.mesh_deflection_rows() @ np.asarray(q)

    def bearing_forces(self, q=None, q_t=None) -> np.ndarray:
        """(n_bearing, 2) forces (N, Y and Z) the bearings transmit to the housing."""
        sd = self.mbs.systemData
        q = sd.GetODE2Coordinates() if q is None else q
        q_t = sd.GetODE2Coordinates_t() if q_t is None else q_t
        out = []
        for ty, tz, k, c in self.bearing_terms:
            d = np.array([self.row(ty) @ q, self.row(tz) @ q])
            v = np.array([self.row(ty) @ q_t, self.row(tz) @ q_t])
            out.append(np.asarray(k) * d + np.asarray(c) * v)
        return np.array(out)

    def consistent_coordinates(self, q, q_t=None):
        """Fill the auxiliary coordinates of symbolic meshes from the structural ones.

        The auxiliary node of a symbolic mesh holds partial deflections ``u_j = w_j . q_j``
        tied to the structure by constraints; initial values must satisfy them.

        Parameters
        ----------
        q : array_like, shape (n_ode2,)
        q_t : array_like, shape (n_ode2,), optional

        Returns
        -------
        ndarray, shape (n_ode2,), or (q, q_t)
        """
        out = []
        for v in (q, q_t):
            if v is None:
                continue
            v = np.array(v, float)
            res = self.info.get("symbolic_meshes")
            if res is not None:
                i0 = self.coordinate(res["node"], 0)
                for i, terms in enumerate(self.mesh_terms):
                    v[i0 + i] = float(self.row(terms) @ v)
            for res in self.info.get("symbolic", []):
                i0 = self.coordinate(res["node"], 0)
                for j, (node, w) in enumerate(zip(res["parts"], res["weights"], strict=True)):
                    k0 = self.coordinate(node, 0)
                    v[i0 + j] = float(w @ v[k0:k0 + w.size])
            out.append(v)
        return out[0] if q_t is None else tuple(out)

    def set_initial_state(self, q, q_t=None) -> None:
        """Set the initial ODE2 coordinates (and velocities) of the system (assembled).

        Auxiliary coordinates of symbolic meshes are made consistent
        (:meth:`consistent_coordinates`).

        Parameters
        ----------
        q : array_like, shape (n_ode2,)
            Coordinates (m, rad), e.g. :func:`static_initial_state`.
        q_t : array_like, shape (n_ode2,), optional
            Velocities (m/s, rad/s); default unchanged (zero unless set).
        """
        import exudyn as exu

        sd = self.mbs.systemData
        initial = exu.ConfigurationType.Initial
        if q_t is None:
            sd.SetODE2Coordinates(list(self.consistent_coordinates(q)), configuration=initial)
            return
        q, q_t = self.consistent_coordinates(q, q_t)
        sd.SetODE2Coordinates(list(q), configuration=initial)
        sd.SetODE2Coordinates_t(list(q_t), configuration=initial)

    def outputs(self) -> dict:
        """Time series from the stored node sensors (after ``SolveDynamic``).

        Returns
        -------
        dict
            ``t`` (n_t,) s; ``gear_angular_velocity`` {gear: (n_t,) rad/s, nominal sense};
            ``gear_translation`` {gear: (n_t, 2) m}; ``mesh_deflection`` and ``mesh_force``
            {mesh: (n_t,)} in m and N; ``bearing_force`` {bearing name: (n_t, 2) N}.
        """
        n = int(self.mbs.systemData.ODE2Size())
        t = None
        Q = V = None
        for node in self.sensor_nodes:
            dq = self.mbs.GetSensorStoredData(self.sensors[f"q.{node}"])
            dv = self.mbs.GetSensorStoredData(self.sensors[f"v.{node}"])
            if t is None:
                t = dq[:, 0]
                Q = np.zeros((len(t), n))
                V = np.zeros((len(t), n))
            i0 = self.coordinate(node, 0)
            Q[:, i0:i0 + dq.shape[1] - 1] = dq[:, 1:]
            V[:, i0:i0 + dv.shape[1] - 1] = dv[:, 1:]
        gb = self.gearbox
        out = {"t": t, "gear_angular_velocity": {}, "gear_translation": {},
               "mesh_deflection": {}, "mesh_force": {}, "bearing_force": {}}
        for g in gb.gears:
            node, c, s = self.dofs[f"theta.{g.name}"]
            out["gear_angular_velocity"][g.name] = s * V[:, self.coordinate(node, c)]
            ty, tz = self.gear_translation_terms[g.name]
            out["gear_translation"][g.name] = np.stack([Q @ self.row(ty), Q @ self.row(tz)], 1)
        for m, terms, law in zip(gb.meshes, self.mesh_terms, self.mesh_laws, strict=True):
            r = self.row(terms)
            u, ud = Q @ r, V @ r
            out["mesh_deflection"][m.name] = u
            out["mesh_force"][m.name] = np.array(
                [law.force(ti, ui, vi) for ti, ui, vi in zip(t, u, ud, strict=True)])
        for i, (ty, tz, k, c) in enumerate(self.bearing_terms):
            ry, rz = self.row(ty), self.row(tz)
            f = np.stack([k[0] * (Q @ ry) + c[0] * (V @ ry), k[1] * (Q @ rz) + c[1] * (V @ rz)],
                         1)
            out["bearing_force"][gb.bearings[i].name or f"bearing{i}"] = f
        return out


# --------------------------------------------------------------------------- helpers
def _phase_function(gb: Gearbox, order: float, speed_rpm: float):
    """Mesh phase (cycles) at time t: order * motor angle / 2 pi."""
    prof = gb.operating.profile
    if prof is None:
        f = order * speed_rpm / 60.0
        return lambda t: f * t
    return lambda t: order * float(prof.angle(t)) / (2 * math.pi)


def _add_rotor(mbs, eii, inertia):
    n = mbs.AddNode(eii.NodeGenericODE2(referenceCoordinates=[0.0], initialCoordinates=[0.0],
                                        initialCoordinates_t=[0.0], numberOfODE2Coordinates=1))
    mbs.AddObject(eii.ObjectGenericODE2(nodeNumbers=[n], massMatrix=np.array([[inertia]])))
    return n


def _coord_spring(mbs, eii, na, ca, nb, cb, k, c):
    ma = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=na, coordinate=ca))
    mb = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=nb, coordinate=cb))
    return mbs.AddObject(eii.CoordinateSpringDamper(markerNumbers=[ma, mb], stiffness=k,
                                                    damping=c))


def _hold(mbs, eii, handle, node, coord):
    ground = handle.info.setdefault("ground_node", mbs.AddNode(eii.NodePointGround()))
    mg = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=ground, coordinate=0))
    mn = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=node, coordinate=coord))
    mbs.AddObject(eii.CoordinateConstraint(markerNumbers=[mg, mn]))
    handle.constrained.append((node, coord))


def _merge_terms(terms):
    acc = {}
    for n, c, w in terms:
        acc[(n, c)] = acc.get((n, c), 0.0) + w
    return [(n, c, w) for (n, c), w in acc.items() if w != 0.0]


# --------------------------------------------------------------------------- builder
def build_exudyn_gearbox(mbs, gearbox: Gearbox, shafts: str = "beam",
                         elements_per_shaft: int = 16,
                         modes_per_plane: int = DEFAULT_MODES_PER_PLANE,
                         basis: str = DEFAULT_BASIS, mesh_function: str = "python",
                         linear_mesh: bool = False, constant_mesh_stiffness: bool = False,
                         drive: str | None = None, speed_rpm: float | None = None,
                         sensor_rate_hz: float = 20000.0, sensors: bool = True,
                         shear_correction: float | None = None,
                         ancf: dict | None = None,
                         combine_python_meshes: bool = True,
                         analytic_jacobian: bool = True,
                         graphics: bool = True,
                         quantity_sensors: bool = True) -> ExudynGearbox:
    """Add a gearbox to an Exudyn ``MainSystem``.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        Target system (other items may already be there; ``Assemble`` is left to the caller).
    gearbox : Gearbox
        Description (:mod:`models.description.gearbox`).
    shafts : {"beam", "modal", "ancf"}
        Shaft model (module docstring).
    elements_per_shaft : int
        Beam elements per shaft (target; nodes are forced at attachment points).
    modes_per_plane : int
        Ritz functions per shaft and bending plane (modal model).
    basis : {"modes", "elastic", "enriched"}
        Ritz basis kind (:func:`models.shaft_basis.make_shaft_basis`).
    mesh_function : {"python", "symbolic", "linear"}
        Mesh force: Python user function, C++ symbolic function (auxiliary-node route; constant
        or sinusoidal stiffness at constant speed), or ``"linear"``: constant linear spring-
        dampers with the mean stiffness as GenericODE2 matrices (no user function; the engine's
        cost floor).
    linear_mesh : bool
        Ignore backlash (linear in-contact mesh; for linearization and eigenvalues).
    constant_mesh_stiffness : bool
        Use the mean mesh stiffness.
    drive : {"speed", "torque"}, optional
        Motor at prescribed speed (vibration angle held at 0) or torque driven (balancing the
        load torque); default the description's ``motor.drive``.
    speed_rpm : float, optional
        Motor speed; default the description's operating speed.
    sensor_rate_hz : float
        Sensor storage rate (Hz); set ``sim.solution.sensors.writePeriod`` accordingly
        (:func:`simulate_exudyn` does).
    sensors : bool
        Add node-coordinate sensors (``storeInternal``) for :meth:`ExudynGearbox.outputs`.
    shear_correction : float, optional
        Beam shear correction factor (default Cowper's).
    ancf : dict, optional
        Options of the ANCF shafts (:func:`models.exudyn.ancf.ancf_options`).
    combine_python_meshes : bool
        Python mesh function: one element (and one Python call per residual) for all
        meshes (default; ``mesh_objects`` then lists that element once per mesh), or one
        element per mesh.
    analytic_jacobian : bool
        Give the mesh elements their analytic ``jacobianUserFunction``
        (:mod:`models.exudyn.mesh`); otherwise Exudyn differentiates them numerically.
    graphics : bool
        Graphics data for gears (discs at the pitch radius) and bearings
        (:func:`models.exudyn.outputs.add_graphics`); nothing is rendered.
    quantity_sensors : bool
        With ``sensors``: also the ``SensorUserFunction`` sensors ``mesh_deflection``,
        ``mesh_force`` and ``bearing_force`` (:func:`models.exudyn.outputs.
        add_quantity_sensors`) for ``mbs.PlotSensor``; three Python calls per stored sample
        (measured ~50 us each, about the cost of the whole modal floor route at 20 kHz).

    Returns
    -------
    ExudynGearbox
    """
    import exudyn as exu
    import exudyn.itemInterface as eii  # noqa: N813

    if shafts not in SHAFT_MODELS:
        raise ValueError(f"shafts = {shafts!r}: expected one of {', '.join(SHAFT_MODELS)}")
    if mesh_function not in MESH_FUNCTIONS:
        raise ValueError(f"mesh_function = {mesh_function!r}: expected one of "
                         f"{', '.join(MESH_FUNCTIONS)}")
    gb = gearbox
    if mesh_function == "symbolic" and getattr(gb, "faults", ()):
        raise NotImplementedError(
            f"mesh_function='symbolic' does not model faults ({faults_note(gb)}): use "
            "mesh_function='python'")
    drive = gb.motor.drive if drive is None else drive
    if drive not in ("speed", "torque"):
        raise ValueError(f"drive = {drive!r}: expected 'speed' or 'torque'")
    speed = gb.operating.speed_rpm if speed_rpm is None else float(speed_rpm)
    h = ExudynGearbox(mbs=mbs, gearbox=gb, model=shafts, speed_rpm=speed)
    h.info["build_options"] = dict(elements_per_shaft=elements_per_shaft,
                                   modes_per_plane=modes_per_plane, basis=basis,
                                   shear_correction=shear_correction, ancf=ancf)
    h.mesh_frequencies_hz = mesh_frequencies_hz(gb, speed)
    h.fundamental_hz = (fault_fundamental_hz(gb, speed) if getattr(gb, "faults", ())
                        else fundamental_hz(gb, speed))
    senses = rotation_senses(gb)
    centres = shaft_centres(gb)

    if shafts == "beam":
        _build_beam(mbs, eii, h, elements_per_shaft, senses, centres, shear_correction)
    elif shafts == "ancf":
        from models.exudyn.ancf import build_ancf_shafts

        build_ancf_shafts(mbs, eii, h, elements_per_shaft, senses, centres, shear_correction,
                          ancf)
    else:
        _build_modal(mbs, eii, h, modes_per_plane, basis)

    # drive and load
    mnode, mc = h.dofs["theta.motor"][:2]
    lnode, lc, lsense = h.dofs["theta.load"]
    ratio = float(shaft_speed_ratios(gb)[gb.load.shaft])
    if gb.load.torque != 0.0:
        m = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=lnode, coordinate=lc))
        mbs.AddLoad(eii.LoadCoordinate(markerNumber=m, load=-lsense * gb.load.torque))
    if drive == "speed":
        _hold(mbs, eii, h, mnode, mc)
    elif gb.load.torque != 0.0:
        m = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=mnode, coordinate=mc))
        msense = h.dofs["theta.motor"][2]
        mbs.AddLoad(eii.LoadCoordinate(markerNumber=m, load=msense * gb.load.torque * ratio))

    # meshes
    symbolic_meshes = []
    combine_symbolic_meshes = mesh_function == "symbolic" and 1 <= len(gb.meshes) <= 7
    geos = mesh_geometry(gb)
    orders = mesh_orders(gb)
    for i, (mesh, geo) in enumerate(zip(gb.meshes, geos, strict=True)):
        model = mesh_stiffness_model(gb, i)
        law = MeshLaw(model, _phase_function(gb, float(orders[mesh.name]), speed),
                      damping=mesh_damping(gb, i), half_backlash=mesh.backlash / 2,
                      stiffness_ratio=mesh.stiffness_ratio,
                      linear=linear_mesh or mesh_function == "linear",
                      constant=constant_mesh_stiffness or mesh_function == "linear",
                      transmission_error=(None if mesh_function == "linear"
                                          else mesh_transmission_error(gb, i)))
        terms_a, terms_b = h.info["mesh_side_terms"](geo)
        terms = _merge_terms(terms_a + terms_b)
        h.mesh_terms.append(terms)
        h.mesh_laws.append(law)
        nodes = sorted({n for n, _, _ in terms}, key=int)
        sizes = {n: h.info["node_size"][n] for n in nodes}
        offs, o = {}, 0
        for n in nodes:
            offs[n] = o
            o += sizes[n]
        w = np.zeros(o)
        for n, c, wt in terms:
            w[offs[n] + c] += wt
        if mesh_function == "linear":
            obj = mbs.AddObject(eii.ObjectGenericODE2(
                nodeNumbers=nodes, massMatrix=np.zeros((o, o)),
                stiffnessMatrix=law.k_mean * np.outer(w, w),
                dampingMatrix=law.c * np.outer(w, w)))
        elif mesh_function == "python" and combine_python_meshes:
            obj = None  # one element for all meshes, added after the loop
        elif mesh_function == "python":
            obj = mbs.AddObject(eii.ObjectGenericODE2(
                nodeNumbers=nodes, massMatrix=np.zeros((o, o)),
                forceUserFunction=python_mesh_function(w, law),
                jacobianUserFunction=python_mesh_jacobian(w, law) if analytic_jacobian else 0))
        elif combine_symbolic_meshes:
            ref = np.concatenate([h.info["node_reference"].get(n, np.zeros(sizes[n]))
                                  for n in nodes])
            symbolic_meshes.append((nodes, w, ref, _symbolic_variation(mesh, gb, law),
                                    h.mesh_frequencies_hz[mesh.name]))
            obj = None  # added after the loop
        else:
            variation = _symbolic_variation(mesh, gb, law)
            parts = []
            for n in nodes:
                wv = w[offs[n]:offs[n] + sizes[n]]
                parts.append((n, wv, h.info["node_reference"].get(n)))
            res = add_symbolic_mesh(mbs, parts, law, h.mesh_frequencies_hz[mesh.name],
                                    variation)
            obj = res["object"]
            h.info.setdefault("symbolic", []).append(res)
        h.mesh_objects.append(obj)
    if mesh_function == "python" and combine_python_meshes and gb.meshes:
        # one GenericODE2 over the union of the meshes' nodes, one Python call per residual
        # evaluation for all meshes (half the calls and numpy operations of one element per
        # mesh on the two-stage testbed)
        nodes = sorted({n for terms in h.mesh_terms for n, _, _ in terms}, key=int)
        offs, o = {}, 0
        for n in nodes:
            offs[n] = o
            o += h.info["node_size"][n]
        W = np.zeros((len(gb.meshes), o))
        for i, terms in enumerate(h.mesh_terms):
            for n, c, wt in terms:
                W[i, offs[n] + c] += wt
        obj = mbs.AddObject(eii.ObjectGenericODE2(
            nodeNumbers=nodes, massMatrix=np.zeros((o, o)),
            forceUserFunction=python_meshes_function(W, h.mesh_laws),
            jacobianUserFunction=(python_meshes_jacobian(W, h.mesh_laws)
                                  if analytic_jacobian else 0)))
        h.mesh_objects = [obj] * len(gb.meshes)
        h.info["python_mesh_element"] = obj
    if symbolic_meshes:
        res = add_symbolic_meshes(mbs, [m[:3] for m in symbolic_meshes], h.mesh_laws,
                                  [m[4] for m in symbolic_meshes],
                                  [m[3] for m in symbolic_meshes],
                                  analytic_jacobian=analytic_jacobian)
        h.mesh_objects = [res["object"]] * len(gb.meshes)
        h.info["symbolic_meshes"] = res

    if sensors:
        period = 1.0 / float(sensor_rate_hz)
        for node in h.sensor_nodes:
            for key, var in (("q", exu.OutputVariableType.Coordinates),
                             ("v", exu.OutputVariableType.Coordinates_t)):
                h.sensors[f"{key}.{node}"] = mbs.AddSensor(eii.SensorNode(
                    nodeNumber=node, storeInternal=True, outputVariableType=var,
                    writeToFile=False))
        h.info["sensor_period"] = period
        if quantity_sensors:
            from models.exudyn.outputs import add_quantity_sensors

            add_quantity_sensors(h)
    if graphics:
        from models.exudyn.outputs import add_graphics

        add_graphics(h)
    return h


def _symbolic_variation(mesh, gb, law):
    if law.constant or mesh.stiffness.model == "constant":
        return 0.0
    if mesh.stiffness.model != "sinusoidal" or gb.operating.profile is not None:
        raise NotImplementedError(
            f"mesh_function='symbolic' supports constant or sinusoidal stiffness at constant "
            f"speed; mesh {mesh.name!r} has {mesh.stiffness.model!r}"
            + (" under a speed profile" if gb.operating.profile is not None else ""))
    return float(mesh.stiffness.variation)


def _add_node_bearings_and_rotors(mbs, eii, h, gb, shafts, ground, senses,
                                  theta_coordinate: int):
    """Bearings (Cartesian spring-dampers from ground to the shaft node at each bearing,
    the first bearing of each shaft also holding the axial motion) and the motor and load
    rotors (one coordinate each, the physical rotation about +x, coupled to the shaft
    node's rotation coordinate ``theta_coordinate``): shared by the beam and ANCF shafts,
    whose ``shafts[name].node_at(x)`` and ``.origin`` give the nodes."""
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
            _hold(mbs, eii, h, node, 0)
            held.add(b.shaft)
        h.bearing_terms.append(([(node, 1, 1.0)], [(node, 2, 1.0)],
                                (b.stiffness_y, b.stiffness_z), (b.damping_y, b.damping_z)))
    for key, part in (("motor", gb.motor), ("load", gb.load)):
        rn = _add_rotor(mbs, eii, part.inertia)
        h.info["node_size"][rn] = 1
        node = shafts[part.shaft].node_at(part.position)
        _coord_spring(mbs, eii, rn, 0, node, theta_coordinate, part.coupling_stiffness,
                      part.coupling_damping)
        h.dofs[f"theta.{key}"] = (rn, 0, senses[part.shaft])
        h.sensor_nodes.append(rn)


def _build_beam(mbs, eii, h, elements, senses, centres, shear_correction):
    gb = h.gearbox
    ground = mbs.AddObject(eii.ObjectGround())
    h.info["node_size"] = {}
    h.info["node_reference"] = {}
    beams = {}
    for s in gb.shafts:
        pts = [g.position for g in gb.gears if g.shaft == s.name]
        pts += [b.position for b in gb.bearings if b.shaft == s.name]
        if gb.motor.shaft == s.name:
            pts.append(gb.motor.position)
        if gb.load.shaft == s.name:
            pts.append(gb.load.position)
        yz = centres[s.name]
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
                _coord_spring(mbs, eii, b.node_at(xa), 3, b.node_at(xb), 3, 0.0,
                              s.torsional_damping)
        beams[s.name] = b
        h.shaft_nodes[s.name] = list(b.nodes)
        for n, xn in zip(b.nodes, b.x, strict=True):
            h.info["node_size"][n] = 6
            h.info["node_reference"][n] = np.array([xn, yz[0], yz[1], 0.0, 0.0, 0.0])
        h.sensor_nodes.extend(b.nodes)
    h.info["beams"] = beams
    # gears: rigid bodies sharing the beam node
    for g in gb.gears:
        b = beams[g.shaft]
        node = b.node_at(g.position)
        gm = gear_mass(gb, g.name)
        mbs.AddObject(eii.ObjectRigidBody(nodeNumber=node, mass=gm.mass,
                                          inertia=[gm.polar_inertia, gm.diametral_inertia,
                                                   gm.diametral_inertia, 0.0, 0.0, 0.0]))
        s = senses[g.shaft]
        h.gear_nodes[g.name] = node
        h.dofs[f"theta.{g.name}"] = (node, 3, s)
        h.dofs[f"{g.name}.y"] = (node, 1, 1)
        h.dofs[f"{g.name}.z"] = (node, 2, 1)
        h.gear_translation_terms[g.name] = ([(node, 1, 1.0)], [(node, 2, 1.0)])
    # bearings; axial restraint at each shaft's first bearing
    _add_node_bearings_and_rotors(mbs, eii, h, gb, beams, ground, senses, theta_coordinate=3)

    def side_terms(geo):
        la = geo.line_of_action
        na, nb = h.gear_nodes[geo.driver], h.gear_nodes[geo.driven]
        ta = [(na, 3, geo.sense_driver * geo.base_radius_driver), (na, 1, la[0]),
              (na, 2, la[1])]
        tb = [(nb, 3, -geo.sense_driven * geo.base_radius_driven), (nb, 1, -la[0]),
              (nb, 2, -la[1])]
        return ta, tb

    h.info["mesh_side_terms"] = side_terms


def _build_modal(mbs, eii, h, modes_per_plane, basis):
    gb = h.gearbox
    h.info["node_size"] = {}
    h.info["node_reference"] = {}
    # torsion: one node per torsional DOF, coordinate = angle in the nominal sense
    inertia = torsional_inertias(gb)
    tnode = {}
    for name in torsional_dofs(gb):
        n = _add_rotor(mbs, eii, inertia[name])
        tnode[name] = n
        h.info["node_size"][n] = 1
        h.dofs[f"theta.{name}"] = (n, 0, 1)
        h.sensor_nodes.append(n)
    for sp in torsion_springs(gb):
        _coord_spring(mbs, eii, tnode[sp.a], 0, tnode[sp.b], 0, sp.stiffness, sp.damping)
    # bending: one node per shaft with [y-plane coords, z-plane coords]
    bases, snode = {}, {}
    for s in gb.shafts:
        pts = [g.position for g in gb.gears if g.shaft == s.name]
        pts += [b.position for b in gb.bearings if b.shaft == s.name]
        B = make_shaft_basis(s.length, modes_per_plane, basis, pts)
        bases[s.name] = B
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
        snode[s.name] = n
        h.info["node_size"][n] = 2 * nf
        h.shaft_nodes[s.name] = [n]
        h.sensor_nodes.append(n)
        mbs.AddObject(eii.ObjectGenericODE2(nodeNumbers=[n], massMatrix=np.block([[Ms, Z],
                                                                                 [Z, Ms]]),
                                            stiffnessMatrix=np.block([[Ks, Z], [Z, Ks]])))
    h.info["bases"] = bases
    h.info["shaft_modal_nodes"] = snode

    def rows(shaft, x, d=0):
        B = bases[shaft]
        p = B.evaluate(np.array([x]), d)[0]
        nf = B.n_functions
        n = snode[shaft]
        return ([(n, k, float(p[k])) for k in range(nf)],
                [(n, nf + k, float(p[k])) for k in range(nf)])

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
    for b in gb.bearings:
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

    h.info["mesh_side_terms"] = side_terms


# --------------------------------------------------------------------------- analyses
def new_system():
    """A new Exudyn ``SystemContainer`` and its one ``MainSystem``: ``(SC, mbs)``."""
    import exudyn as exu

    SC = exu.SystemContainer()
    return SC, SC.AddSystem()


def exudyn_natural_frequencies(gearbox: Gearbox, model: str = "modal", fix_motor: bool = False,
                               rigid_tol_hz: float = 0.5, **build_options) -> dict:
    """Undamped natural frequencies (Hz) at mean mesh stiffness (linear, in contact).

    Parameters
    ----------
    gearbox : Gearbox
    model : {"modal", "beam", "exudyn-modal", "exudyn-beam"}
    fix_motor : bool
        Hold the motor angle (prescribed speed); otherwise the free drive train's rotation is
        a rigid-body mode (counted, left out).
    rigid_tol_hz : float
        Frequencies below this are rigid-body modes.
    **build_options
        Passed to :func:`build_exudyn_gearbox` (``elements_per_shaft``, ``modes_per_plane``,
        ``basis``...).

    Returns
    -------
    dict
        ``model``, ``frequencies_hz`` (ascending, ndarray), ``rigid_body_modes``, ``n_dof``.
    """
    shafts = model.removeprefix("exudyn-")
    SC, mbs = new_system()
    h = build_exudyn_gearbox(mbs, gearbox, shafts=shafts, mesh_function="linear",
                             drive="speed" if fix_motor else "torque", sensors=False,
                             **build_options)
    mbs.Assemble()
    cons = h.constrained_coordinates()
    f, _ = mbs.ComputeODE2Eigenvalues(constrainedCoordinates=cons, convert2Frequencies=True,
                                      ignoreAlgebraicEquations=bool(cons))
    f = np.sort(np.asarray(f))
    rigid = f < rigid_tol_hz
    return {"model": f"exudyn-{shafts}", "frequencies_hz": f[~rigid],
            "rigid_body_modes": int(rigid.sum()),
            "n_dof": int(mbs.systemData.ODE2Size()) - len(cons)}


def exudyn_periodic_system(gearbox: Gearbox, model: str = "modal", n_samples: int = 64,
                           fix_motor: bool = True, return_handle: bool = False,
                           **build_options):
    """The linear time-periodic system of an Exudyn gearbox model via ``floquet.from_exudyn``.

    The mesh is linear (in contact) with the description's periodic stiffness; the period is
    the common fundamental of the mesh frequencies.  Constrained coordinates (motor angle when
    ``fix_motor``, beam axial restraints) are left out.

    Returns
    -------
    floquet.PeriodicSystem, or (PeriodicSystem, ExudynGearbox, ExudynSamples)
    """
    from floquet.exudyn import from_exudyn

    if getattr(gearbox, "faults", ()):
        raise NotImplementedError(
            f"exudyn_periodic_system: the description has {faults_note(gearbox)}; sampling "
            "the Exudyn linearization over the faults' long period (and their transmission-"
            "error load) is not supported: use the AMM model (validation.faults.steady)")
    shafts = model.removeprefix("exudyn-")
    SC, mbs = new_system()
    h = build_exudyn_gearbox(mbs, gearbox, shafts=shafts, mesh_function="python",
                             linear_mesh=True, drive="speed" if fix_motor else "torque",
                             sensors=False, **build_options)
    mbs.Assemble()
    system, samples = from_exudyn(mbs, h.period, n_samples=n_samples, return_samples=True)
    h.info["system_container"] = SC
    return (system, h, samples) if return_handle else system


def default_simulation_settings(duration: float = 0.05, step: float | None = None,
                                sample_rate_hz: float = 20000.0,
                                newton_absolute_tolerance: float = 1e-4,
                                newton_relative_tolerance: float = 1e-8):
    """The ``exudyn.SimulationSettings`` that :func:`simulate_exudyn` uses by default.

    Fixed step (default a quarter of the output period), generalized-alpha with spectral
    radius 0.9, modified Newton with the tolerances explained in :func:`simulate_exudyn`,
    sensors stored every ``1 / sample_rate_hz``, no solution file.  Change what you need and
    pass it as ``simulation_settings``.

    Returns
    -------
    exudyn.SimulationSettings
    """
    import exudyn as exu

    sim = exu.SimulationSettings()
    _set_time_grid(sim, duration, step, sample_rate_hz)
    sim.timeIntegration.verboseMode = 0
    sim.solution.file.write = False
    sim.timeIntegration.newton.useModifiedNewton = True
    sim.timeIntegration.newton.absoluteTolerance = float(newton_absolute_tolerance)
    sim.timeIntegration.newton.relativeTolerance = float(newton_relative_tolerance)
    sim.timeIntegration.generalizedAlpha.spectralRadius = 0.9
    return sim


def _set_time_grid(sim, duration, step, sample_rate_hz):
    h_step = (0.25 / sample_rate_hz) if step is None else float(step)
    sim.timeIntegration.endTime = float(duration)
    sim.timeIntegration.numberOfSteps = max(1, int(round(duration / h_step)))
    sim.solution.sensors.writePeriod = 1.0 / sample_rate_hz


class AllocationCheck:
    """Exudyn's "large amount of memory allocations" check, raised for one solve.

    After each ``SolveDynamic`` Exudyn (``exudyn.solver.CheckSolverInfoStatistics``) counts
    the vectors and matrices allocated during the solve and warns when there are more than
    ``exudyn.solver.solverCheckMemoryAllocationsThreshold`` (1e5) and at least one per Newton
    iteration.  A Python user function allocates by design: every call converts ``q`` and
    ``q_t`` to numpy arrays and its returned array into an Exudyn vector, and so does each
    ``SensorUserFunction`` sample.  A 0.1 s run of the Python mesh route (8000 steps,
    ~2.5 Newton iterations each) passes the threshold although the count per call is
    constant (no leak).  The threshold is raised for the duration of the solve only and
    the count per Newton iteration is reported instead (``allocations_per_iteration``).
    """

    def __enter__(self):
        import exudyn as exu
        import exudyn.solver as exs

        self._exs = exs
        self._old = exs.solverCheckMemoryAllocationsThreshold
        exs.solverCheckMemoryAllocationsThreshold = float("inf")
        try:
            self._start = np.array(exu.special.InfoStat(False), float)
        except (AttributeError, RuntimeError, TypeError):
            self._start = None
        return self

    def count(self) -> float:
        """Vectors/arrays/matrices allocated since entering (NaN if Exudyn cannot tell)."""
        import exudyn as exu

        if self._start is None:
            return float("nan")
        stat = np.array(exu.special.InfoStat(False), float) - self._start
        return float(max(stat[0], stat[2], stat[4]))

    def __exit__(self, *exc):
        self._exs.solverCheckMemoryAllocationsThreshold = self._old
        return False


def simulate_exudyn(gearbox: Gearbox, model: str = "modal", duration: float = 0.05,
                    step: float | None = None, sample_rate_hz: float = 20000.0,
                    mesh_function: str = "python", solver: str = "GeneralizedAlpha",
                    static_start: bool = True, newton_absolute_tolerance: float = 1e-4,
                    newton_relative_tolerance: float = 1e-8, simulation_settings=None,
                    return_handle: bool = False, static_solve: bool = False,
                    **build_options) -> dict:
    """Time response of an Exudyn gearbox model on a uniform time grid.

    Parameters
    ----------
    gearbox : Gearbox
    model : {"modal", "beam", "exudyn-modal", "exudyn-beam"}
    duration : float
        Simulated time (s).
    step : float, optional
        Fixed time step (s); default a quarter of the sample period.
    sample_rate_hz : float
        Output rate (Hz), default 20 kHz.
    mesh_function : {"python", "symbolic", "linear"}
    solver : str
        Name of an ``exudyn.DynamicSolverType``.
    static_start : bool
        Start from the static deflection under the load torque with backlash and the mesh
        stiffness at t = 0 (:func:`static_initial_state`), so the meshes start loaded and
        near steady state.
    newton_absolute_tolerance : float
        ``timeIntegration.newton.absoluteTolerance`` (residual norm / number of coordinates,
        N and N m).  Exudyn's default 1e-10 lies below the round-off floor of the loaded
        gearbox's residual: near equilibrium Newton meets neither it nor the relative
        tolerance (1e-8 of a step's small initial residual), each failed step is halved and
        retried, and a run slows down by orders of magnitude.  Measured on the testbed with
        beam shafts: failures from t ~ 5 ms with 1e-10 and 1e-6, none with 1e-4, which is
        2e-7 of the static mesh forces (a deflection error below 1e-12 m through the mesh
        stiffness).  Looser is faster (``python -m validation.bench.exudyn --profile``; testbed,
        modal shafts, 12.5 us step): 1e-2 takes 1.94 (Python route) and 1.48 (symbolic)
        Newton iterations per step instead of 2.89 and 2.53, and moves the mesh deflections
        by 6e-5 and 5e-4 of their RMS variation, against a time-step error of 6e-3 (the
        difference from a run at half the step).  The symbolic route's residual holds the
        mesh law on the massless auxiliary node, where a residual r means a deflection error
        r / k rather than r / (M / (beta h^2)), hence its larger deviation.
    newton_relative_tolerance : float
        ``timeIntegration.newton.relativeTolerance`` (residual reduction per step).  With
        modified Newton (Jacobian kept from the start) a time-varying or backlash mesh
        converges linearly, ~3 orders of magnitude per iteration on the testbed at a
        10 us step: 1e-8 takes ~3.5 iterations per step, 1e-5 ~2.3.
    simulation_settings : exudyn.SimulationSettings, optional
        Solver settings to use instead of :func:`default_simulation_settings` (then the two
        Newton tolerances above are ignored).  Its ``timeIntegration.endTime``,
        ``numberOfSteps`` and ``solution.sensors.writePeriod`` are set from ``duration``,
        ``step`` and ``sample_rate_hz``; everything else is the caller's.
    static_solve : bool
        With ``static_start`` (ValueError without it): refine the static start by Exudyn's
        nonlinear static solver at t = 0 (:func:`solve_static_state`), the model's own
        equilibrium.  For beam shafts
        the linear static state (finite rotations included) is off it by second-order terms
        (2.6e-8 rad of tilt on the testbed, after :func:`static_initial_state`), which start
        free vibrations of that size: enough to move a weak free line by ~1 dB (V3).
    return_handle : bool
        Put the :class:`ExudynGearbox` handle (its ``mbs`` with the stored sensors, e.g. for
        ``mbs.PlotSensor(h.sensors["mesh_force"])``; the system container is kept in
        ``handle.info["system_container"]``) in the result under ``"handle"``.  The
        quantity sensors are built only then (unless ``quantity_sensors`` is given).
    **build_options
        Passed to :func:`build_exudyn_gearbox`.

    Returns
    -------
    dict
        :meth:`ExudynGearbox.outputs` plus ``faults`` (one line per fault applied, empty
        when healthy), with runout or pitch errors ``mesh_transmission_error`` ({mesh:
        (n_t,)} m), ``wall_time_s``, ``cpu_time_s`` (of this
        process, less sensitive to other load), ``realtime_factor`` (simulated seconds per
        wall second), ``model``, ``mesh_function``, ``n_ode2``, ``newton``
        (``iterations``, ``steps``, ``iterations_per_step``, ``jacobian_updates``,
        ``rejected_modified_newton``, ``allocations_per_iteration``) and, with
        ``return_handle``, ``handle``.
    """
    import exudyn as exu

    if static_solve and not static_start:
        raise ValueError("static_solve = True: needs static_start = True (the static "
                         "solver starts from the linear static state)")
    shafts = model.removeprefix("exudyn-")
    if mesh_function == "linear" and getattr(gearbox, "faults", ()):
        raise NotImplementedError(
            f"simulate_exudyn: mesh_function='linear' (constant mean springs) cannot carry "
            f"the description's {faults_note(gearbox)}: use mesh_function='python'")
    SC, mbs = new_system()
    # the quantity sensors repeat what outputs() computes afterwards: only for the handle
    build_options.setdefault("quantity_sensors", bool(return_handle))
    h = build_exudyn_gearbox(mbs, gearbox, shafts=shafts, mesh_function=mesh_function,
                             sensor_rate_hz=sample_rate_hz, **build_options)
    h.info["system_container"] = SC
    mbs.Assemble()
    if static_start:
        h.set_initial_state(static_initial_state(h))
        if static_solve:
            h.set_initial_state(solve_static_state(h))
    if simulation_settings is None:
        sim = default_simulation_settings(duration, step, sample_rate_hz,
                                          newton_absolute_tolerance,
                                          newton_relative_tolerance)
    else:
        sim = simulation_settings
        _set_time_grid(sim, duration, step, sample_rate_hz)
    with AllocationCheck() as alloc:
        t0, c0 = time.perf_counter(), time.process_time()
        mbs.SolveDynamic(sim, solverType=getattr(exu.DynamicSolverType, solver))
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        n_alloc = alloc.count()
    out = h.outputs()
    if any(law.transmission_error is not None for law in h.mesh_laws):
        t = np.asarray(out["t"])
        out["mesh_transmission_error"] = {
            m.name: np.array([law.e(float(ti)) for ti in t])
            for m, law in zip(gearbox.meshes, h.mesh_laws, strict=True)}
    out["faults"] = describe_faults(gearbox)
    for key in ("gear_angular_velocity", "mesh_deflection"):
        for v in out[key].values():
            if not np.all(np.isfinite(v)):
                raise FloatingPointError("Exudyn simulation diverged (non-finite output)")
    out.update(wall_time_s=wall, cpu_time_s=cpu, realtime_factor=duration / wall,
               model=f"exudyn-{shafts}",
               mesh_function=mesh_function, n_ode2=int(mbs.systemData.ODE2Size()),
               newton=_newton_statistics(mbs, n_alloc))
    if return_handle:
        out["handle"] = h
    return out


def solve_static_state(handle: ExudynGearbox, time: float = 0.0,
                       absolute_tolerance: float = 1e-6) -> np.ndarray:
    """The nonlinear static equilibrium at the mesh phase of ``time`` by Exudyn's static
    solver (Newton, one load step of negligible duration so the mesh laws stay at
    ``time``), started from the system's initial coordinates (e.g. those of
    :func:`static_initial_state`, which is its linear part).

    Parameters
    ----------
    handle : ExudynGearbox
        Built and assembled; its initial coordinates are the starting guess.
    time : float
        Time (s) of the mesh stiffness phase.
    absolute_tolerance : float
        Newton's residual bound per coordinate (N, N m); the loaded testbed's round-off
        floor is ~1e-7 (see :func:`simulate_exudyn` on tolerances).

    Returns
    -------
    ndarray, shape (n_ode2,)
        ODE2 coordinates of the equilibrium (for :meth:`ExudynGearbox.set_initial_state`).

    Raises
    ------
    RuntimeError
        The static solver did not converge.
    """
    import exudyn as exu

    sim = exu.SimulationSettings()
    st = sim.staticSolver
    st.numberOfLoadSteps = 1
    st.loadStepStart = float(time)
    st.loadStepDuration = 1e-9
    st.newton.relativeTolerance = 1e-10
    st.newton.absoluteTolerance = float(absolute_tolerance)
    st.newton.maxIterations = 25
    st.verboseMode = 0
    st.stabilizerODE2term = 0.0
    sim.solution.file.write = False
    try:
        ok = handle.mbs.SolveStatic(sim, updateInitialValues=True)
    except exu.SolverError as err:
        raise RuntimeError(f"solve_static_state: Exudyn's static solver failed ({err})") \
            from err
    if not ok:
        raise RuntimeError("solve_static_state: Exudyn's static solver did not converge")
    initial = exu.ConfigurationType.Initial
    return np.array(handle.mbs.systemData.GetODE2Coordinates(configuration=initial))


def _newton_statistics(mbs, n_alloc: float) -> dict:
    """Newton counters of the last implicit solve (empty for explicit solvers)."""
    s = mbs.sys.get("dynamicSolver")
    it = getattr(s, "it", None)
    if it is None or not hasattr(it, "newtonStepsCount"):
        return {}
    steps = max(int(it.currentStepIndex) - 1, 1)
    n = int(it.newtonStepsCount)
    return {"iterations": n, "steps": steps, "iterations_per_step": n / steps,
            "jacobian_updates": int(it.newtonJacobiCount),
            "rejected_modified_newton": int(it.rejectedModifiedNewtonSteps),
            "allocations_per_iteration": n_alloc / max(n, 1)}


def static_initial_state(handle: ExudynGearbox, time: float = 0.0,
                         max_iter: int = 50) -> np.ndarray:
    """Static deflection under the load torque, with backlash, at the mesh phase of ``time``.

    Solves ``K0 x + W^T (k(t) f(W x + e(t))) = f`` (Eq. 10: ``f(u) = u - (1 - lambda) u_c`` in
    contact, ``lambda u`` inside the dead zone) by an active-set iteration on the backlash
    branches, each branch being linear.  ``K0`` (structure without meshes) and the load
    vector ``f`` come from a linear copy of the gearbox (built with the handle's options, the
    motor angle held: a torque-driven drive train's free rotation is fixed at 0); ``W`` are
    the mesh deflection rows, ``k(t)`` the stiffness and ``e(t)`` the faults' transmission
    error of each mesh law at ``time`` (the copy is healthy: only its structure is used).  The
    loaded mesh deflection is thus ``u_c + F / k`` (``lambda = 0``), not ``F / k``.  The
    small rotations of the linear solution become finite ones where the shafts' coordinates
    are not rotation vectors: ANCF slopes (:func:`models.exudyn.ancf.finite_rotation_slopes`),
    beam nodes' Tait-Bryan angles (:func:`models.exudyn.shafts.finite_rotation_parameters`;
    without it the testbed's beam model starts 2.6e-6 rad off its equilibrium tilts, 1 % of
    them, which V3 saw as free lines off by up to 28 dB).

    Parameters
    ----------
    handle : ExudynGearbox
        Built and assembled; the user's own items (added before or after the gearbox) keep
        zero coordinates.
    time : float
        Start time (s): sets the mesh stiffness phase.
    max_iter : int
        Active-set iterations.

    Returns
    -------
    ndarray, shape (n_ode2,)
        Initial ODE2 coordinates of the handle's system (m, rad; auxiliary partial
        deflections of symbolic meshes included), for :meth:`ExudynGearbox.set_initial_state`.

    Raises
    ------
    RuntimeError
        The backlash branches did not settle.
    """
    opts = dict(handle.info.get("build_options", {}))
    SC, mbs = new_system()
    import dataclasses

    healthy = dataclasses.replace(handle.gearbox, faults=())
    h2 = build_exudyn_gearbox(mbs, healthy, shafts=handle.model, mesh_function="linear",
                              sensors=False, drive="speed", speed_rpm=handle.speed_rpm, **opts)
    mbs.Assemble()
    K = np.asarray(mbs.ComputeLinearizedSystem()[1])
    n = K.shape[0]
    W = h2.mesh_deflection_rows()
    laws = h2.mesh_laws
    K0 = K - W.T @ (np.array([law.k_mean for law in laws])[:, None] * W)
    f = np.zeros(n)
    for i in range(mbs.systemData.NumberOfLoads()):
        ld = mbs.GetLoad(i)
        mk = mbs.GetMarker(int(ld["markerNumber"]))
        f[h2.coordinate(int(mk["nodeNumber"]), int(mk["coordinate"]))] += float(ld["load"])
    keep = np.setdiff1d(np.arange(n), h2.constrained_coordinates())
    k = np.array([law.k(time) for law in handle.mesh_laws])
    uc = np.array([0.0 if law.linear else law.uc for law in handle.mesh_laws])
    lam = np.array([law.lam for law in handle.mesh_laws])
    e = np.array([law.e(time) for law in handle.mesh_laws])
    x = np.zeros(n)
    x[keep] = np.linalg.solve((K0 + W.T @ (k[:, None] * W))[np.ix_(keep, keep)],
                              (f - W.T @ (k * e))[keep])
    branch = np.sign(W @ x + e)
    for _ in range(max_iter):
        sl = np.where(branch == 0, lam, 1.0)
        off = np.where(branch > 0, -(1 - lam) * uc, np.where(branch < 0, (1 - lam) * uc, 0.0))
        Kb = K0 + W.T @ ((k * sl)[:, None] * W)
        rhs = f - W.T @ (k * (off + sl * e))
        x = np.zeros(n)
        x[keep] = np.linalg.lstsq(Kb[np.ix_(keep, keep)], rhs[keep], rcond=None)[0]
        u = W @ x + e
        new = np.where(u > uc, 1.0, np.where(u < -uc, -1.0, 0.0))
        if np.array_equal(new, branch):
            break
        branch = new
    else:
        raise RuntimeError(f"static_initial_state: backlash branches did not settle after "
                           f"{max_iter} iterations (u = {u} m)")
    # copy -> handle's system, node by node (both built in the same order)
    q = np.zeros(int(handle.mbs.systemData.ODE2Size()))
    for n1, n2 in zip(handle.info["node_size"], h2.info["node_size"], strict=True):
        size = handle.info["node_size"][n1]
        i1, i2 = handle.coordinate(n1, 0), h2.coordinate(n2, 0)
        q[i1:i1 + size] = x[i2:i2 + size]
    if handle.model == "ancf":
        from models.exudyn.ancf import finite_rotation_slopes

        q = finite_rotation_slopes(handle, q)  # slopes of exact rotations (wind-up)
    elif handle.model == "beam":
        q = finite_rotation_parameters(handle, q)  # tilts about the global axes (wind-up)
    return handle.consistent_coordinates(q)
