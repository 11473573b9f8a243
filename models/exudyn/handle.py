"""The handle of a gearbox built into an Exudyn system: :class:`ExudynGearbox`.

The builder (:func:`models.exudyn.builder.build_exudyn_gearbox`) fills it while it adds the
gearbox's items; afterwards it maps named DOFs, mesh deflections, bearing terms and the node
sensors to global ODE2 coordinates and time series.  Units: m, kg, N, s, rad.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from models.description.gearbox import Gearbox
from models.exudyn.outputs import axial_outputs

__all__ = ["ExudynGearbox"]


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
    model : {"beam", "modal", "ancf"}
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
        ``theta.<motor|gear|load>``, ``<shaft>.<y|z>.<k>`` (k-th Ritz function) or a
        distributed-torsion shaft's ``<shaft>.t.<k>``."""
        if name.startswith("theta.") or name in self.dofs:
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
            Coordinates (m, rad), e.g. :func:`models.exudyn.static.static_initial_state`.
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
            corr = self.info.get("bearing_force_corrections", {}).get(i)
            if corr is not None:  # a rolling-element bearing: Hertzian load for the spring
                f = f + corr(t, Q @ ry, Q @ rz)
            out["bearing_force"][gb.bearings[i].name or f"bearing{i}"] = f
        out.update(axial_outputs(self, Q, V))  # thrust bearings: gear_axial, bearing_force_x
        return out
