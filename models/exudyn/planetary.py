"""A stand-alone planetary stage in Exudyn: planar rigid bodies in the fixed frame.

Sun, ring, carrier and the N planets are ``ObjectRigidBody2D`` items on ``NodeRigidBody2D``
nodes (coordinates ``x, y, phi``: centre position and absolute angle, m and rad) in the
FIXED frame; nothing is written in the carrier frame:

* the planets orbit with the carrier: each planet bearing is a ``CartesianSpringDamper``
  (isotropic ``bearing_stiffness`` / ``bearing_damping``) between the planet centre and its
  pin, a ``MarkerBodyPosition`` at ``a e_r(psi_n)`` on the carrier body (``a`` the working
  centre distance), so the pin turns with the carrier's actual angle; its damper acts on the
  deflection rate seen from the carrier (a ``springForceUserFunction`` taking out the
  nominal rotation ``Omega e_z x s`` of the deflection ``s``: a bearing on the carrier);
* sun, ring and carrier sit on ``CartesianSpringDamper`` supports to ground
  (``support_stiffness`` / ``support_damping``, both directions; the housing's dampers act on
  the fixed-frame velocity) and on torsional
  ``CoordinateSpringDamper`` supports of their angle (``torsional_stiffness`` /
  ``torsional_damping``; for a member that turns at a nominal speed the spring acts on the
  angle relative to its nominal rotation, through a ``springForceUserFunction``);
* the 2N meshes are one ``ObjectGenericODE2`` (zero matrices) over all nodes with a Python
  ``forceUserFunction`` and its analytic ``jacobianUserFunction``: mesh ``j`` acts along its
  line of action, which turns with the carrier at the nominal carrier speed ``Omega``,
  sun-planet line tangent to the sun's base circle at ``psi_n - alpha_s + Omega t``,
  ring-planet line at ``psi_n + alpha_r + Omega t``; its compression is

      d_sn = (P_s - P_n) . t_sn(t) + a sin alpha_s + r_s (phi_s - Omega t) + r_p (phi_n - Omega t)
      d_rn = (P_r - P_n) . t_rn(t) - a sin alpha_r + r_r (phi_r - Omega t) - r_p (phi_n - Omega t)

  (``P`` centre positions, ``t(beta) = (-sin beta, cos beta)``, ``r`` base radii; zero in the
  nominal rigid motion, where the planets orbit at ``a`` and the members turn at the
  kinematic speeds), and the force is ``F_j = k_j(t) d_j + c_j d_j'`` with ``d_j'`` the total
  time derivative (the line's turning included).  These are the sun-driving flanks; when the
  carrier or the ring drives (``sun_drives`` False) the other flanks carry the load, the
  mirror image of :mod:`models.core.planetary`: ``d = -d(alpha -> -alpha)``, the sun line at
  ``psi_n + alpha_s + Omega t``, the ring line at ``psi_n - alpha_r + Omega t``, the
  translation and angle terms of both compressions negated (the constants unchanged).

What is shared with the lumped carrier-frame model (:mod:`models.core.planetary_ltp`): the
description, its working geometry (:func:`models.gears.planetary_phasing.planetary_mesh_geometry`)
and the 2N phased mesh laws (:func:`models.gears.planetary_phasing.phased_mesh_stiffnesses`).
Its matrices, rows and frame are not used here.  Two routes that share the mesh laws are not
independent in them: a comparison checks the bodies, springs, frames and the integration, not
the phasing or the laws themselves.

What the fixed-frame model has that Lin & Parker's linear equations do not: the carrier
rotation's Coriolis and centripetal terms come from the bodies' kinetic energy (their
``gyroscopic=True`` option), and the preload of each planet bearing (the centripetal force
``m_p Omega^2 a`` and the radial mesh-force components) adds a torsional stiffness
``-sum_n k_p d_rad,n / a`` on the carrier's ``u_c`` (``d_rad,n`` the static radial bearing
deflection, pin minus planet), because the pin turns on a circle.  At zero carrier speed and
without load both vanish: the linearization is Lin & Parker's model exactly.

Units: m, kg, N, s, rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from models.gears.planetary_kinematics import train_speed_ratios
from models.gears.planetary_mesh import stage_stiffness_laws
from models.gears.planetary_phasing import (
    PhasedStiffness,
    phased_mesh_stiffnesses,
    planetary_mesh_geometry,
)

__all__ = ["ExudynPlanetary", "PlanetaryKinematicsInput", "build_exudyn_planetary",
           "planetary_kinematics_input"]

#: Member order of the nodes (planets follow).
MEMBERS = ("sun", "ring", "carrier")


@dataclass(frozen=True)
class PlanetaryKinematicsInput:
    """Nominal rigid motion of a stage (the lumped model's positive sense: the sun's rotation
    relative to the carrier).

    Attributes
    ----------
    speeds : dict
        Nominal angular speed (rad/s) of ``"sun"``, ``"ring"``, ``"carrier"``.
    mesh_frequency_hz : float
        ``f_m`` (Hz) of the phased laws, ``Z_s |f_s - f_c|``.
    sun_drives : bool
        The flank in contact (working geometry and phases).
    """

    speeds: dict
    mesh_frequency_hz: float
    sun_drives: bool = True


def planetary_kinematics_input(gb, index: int = 0, speed_rpm: float | None = None):
    """The :class:`PlanetaryKinematicsInput` of stage ``index`` at the motor speed.

    Parameters
    ----------
    gb : Gearbox
    index : int
    speed_rpm : float, optional
        Motor speed (rpm); the description's when None.

    Raises
    ------
    ValueError
        The stage is not reached from the motor (named by its path).
    """
    _, stages = train_speed_ratios(gb)
    kin = stages[index]
    if kin is None:
        raise ValueError(f"planetary[{index}]: not reached from the motor; expected a stage "
                         "the motor drives")
    f_motor = float(gb.operating.speed_rpm if speed_rpm is None else speed_rpm) / 60.0
    sense = 1.0 if kin.sun - kin.carrier > 0 else -1.0
    speeds = {m: 2 * math.pi * f_motor * sense * float(getattr(kin, m)) for m in MEMBERS}
    return PlanetaryKinematicsInput(speeds, float(kin.mesh) * f_motor,
                                    kin.input_member == "sun")


@dataclass(eq=False)
class ExudynPlanetary:
    """Handle of a stage built by :func:`build_exudyn_planetary`.

    Attributes
    ----------
    mbs : exudyn.MainSystem
    nodes : dict
        Node number of ``"sun"``, ``"ring"``, ``"carrier"``, ``"planet0"``...
    planet_count : int
    psi : ndarray, shape (N,)
        Planet angles (rad, counter-clockwise from x at t = 0).
    radii : dict
        Base radii (m) of sun, ring, planet; ``"carrier"``: the centre distance ``a``.
    speeds : dict
        Nominal angular speed (rad/s) of every member and ``"planet"`` (absolute spin).
    carrier_speed : float
        ``Omega`` (rad/s).
    mesh_element : int
        The ``ObjectGenericODE2`` of the 2N meshes.
    info : dict
        Masses, laws, damping, what was built.
    """

    mbs: object
    nodes: dict
    planet_count: int
    psi: np.ndarray
    radii: dict
    speeds: dict
    carrier_speed: float
    mesh_element: int = -1
    info: dict = field(default_factory=dict)

    @property
    def body_names(self) -> tuple[str, ...]:
        return (*MEMBERS, *(f"planet{j}" for j in range(self.planet_count)))

    def nominal(self, name: str, t):
        """Nominal centre (m, shape (2, nt)) and angle (rad, (nt,)) of body ``name`` at times
        ``t`` (s): the rigid motion (planets orbiting at ``a``, members at their speeds)."""
        t = np.atleast_1d(np.asarray(t, float))
        om = self.carrier_speed
        if name.startswith("planet"):
            ang = self.psi[int(name[6:])] + om * t
            a = self.radii["carrier"]
            return np.vstack([a * np.cos(ang), a * np.sin(ang)]), self.speeds["planet"] * t
        return np.zeros((2, t.size)), self.speeds[name] * t

    def initial_state_from_carrier_frame(self, q, qdot=None) -> None:
        """Set the initial coordinates and velocities (t = 0) from Lin & Parker's carrier-frame
        coordinates ``q`` (9 + 3N, their order: carrier, ring, sun, planets ``zeta, eta, u``)
        and velocities ``qdot`` (default 0 in the carrier frame)."""
        q = np.asarray(q, float)
        qd = np.zeros_like(q) if qdot is None else np.asarray(qdot, float)
        om = self.carrier_speed
        for name in self.body_names:
            xy, xyd, u, ud = _carrier_frame_parts(self, name, q, qd)
            pos, _ = self.nominal(name, 0.0)
            p = pos[:, 0] + xy
            v = xyd + om * np.array([-p[1], p[0]])
            r = self.member_radius(name)
            self.mbs.SetNodeParameter(self.nodes[name], "initialCoordinates",
                                      [*xy, u / r])
            self.mbs.SetNodeParameter(self.nodes[name], "initialVelocities",
                                      [*v, self.member_speed(name) + ud / r])

    def member_radius(self, name: str) -> float:
        """``r`` of ``u = r phi`` (m): base radius, ``a`` for the carrier."""
        return self.radii["planet" if name.startswith("planet") else name]

    def member_speed(self, name: str) -> float:
        """Nominal angular speed (rad/s) of body ``name``."""
        return self.speeds["planet" if name.startswith("planet") else name]

    def to_carrier_frame(self, t, coords: dict) -> np.ndarray:
        """Lin & Parker's carrier-frame coordinates (9 + 3N, nt) from fixed-frame node
        displacements ``coords[name]`` (nt, 3: ``x, y, phi`` about the reference) at ``t``."""
        t = np.atleast_1d(np.asarray(t, float))
        om = self.carrier_speed
        c, s = np.cos(om * t), np.sin(om * t)
        out = np.zeros((9 + 3 * self.planet_count, t.size))
        for name in self.body_names:
            ref = self.reference(name)
            xy_abs = coords[name][:, :2].T + ref[:2, None]
            phi = coords[name][:, 2] + ref[2]
            pos, ang = self.nominal(name, t)
            dx, dy = xy_abs - pos
            xr, yr = c * dx + s * dy, -s * dx + c * dy  # R(-Omega t) (P - P_nominal)
            u = self.member_radius(name) * (phi - ang)
            if name.startswith("planet"):
                j = int(name[6:])
                ps = self.psi[j]
                z = 9 + 3 * j
                out[z] = math.cos(ps) * xr + math.sin(ps) * yr
                out[z + 1] = -math.sin(ps) * xr + math.cos(ps) * yr
                out[z + 2] = u
            else:
                z = 3 * ("carrier", "ring", "sun").index(name)
                out[z], out[z + 1], out[z + 2] = xr, yr, u
        return out

    def reference(self, name: str) -> np.ndarray:
        """Reference coordinates ``x, y, phi`` (m, m, rad) of body ``name``'s node."""
        if name.startswith("planet"):
            ps, a = self.psi[int(name[6:])], self.radii["carrier"]
            return np.array([a * math.cos(ps), a * math.sin(ps), 0.0])
        return np.zeros(3)


def _carrier_frame_parts(h, name, q, qd):
    """``(xy, xy', u, u')`` of one body from Lin & Parker's coordinates at t = 0 (fixed-frame
    components of the carrier-frame displacement: the frames coincide at t = 0)."""
    if name.startswith("planet"):
        j = int(name[6:])
        z = 9 + 3 * j
        ps = h.psi[j]
        er, et = np.array([math.cos(ps), math.sin(ps)]), np.array([-math.sin(ps), math.cos(ps)])
        return (q[z] * er + q[z + 1] * et, qd[z] * er + qd[z + 1] * et, q[z + 2], qd[z + 2])
    z = 3 * ("carrier", "ring", "sun").index(name)
    return q[z:z + 2], qd[z:z + 2], q[z + 2], qd[z + 2]


def _geometry(stage, sun_drives: bool) -> dict:
    geo = planetary_mesh_geometry(stage, sun_drives)
    alpha = math.radians(stage.pressure_angle_deg)
    radii = {m: stage.module * getattr(stage, m).teeth * math.cos(alpha) / 2
             for m in ("sun", "ring", "planet")}
    radii["carrier"] = float(geo.centre_distance)
    return {"radii": radii, "alpha_s": float(geo.alpha_sun), "alpha_r": float(geo.alpha_ring),
            "flank": 1.0 if sun_drives else -1.0}


def _check_members(stage) -> None:
    for name in (*MEMBERS, "planet"):
        member = getattr(stage, name)
        for fld in ("mass", "polar_inertia"):
            if getattr(member, fld) is None:
                raise ValueError(f"{stage.name}.{name}.{fld}: None; expected a value (kg or "
                                 "kg m^2) for the Exudyn planetary model")


def build_exudyn_planetary(mbs, stage, kinematics: PlanetaryKinematicsInput | None = None, *,
                           time_varying: bool = True, mesh_damping=(0.0, 0.0),
                           positions_rad=None, phases=None, laws=None,
                           torques: dict | None = None) -> ExudynPlanetary:
    """Add a stand-alone planetary stage to ``mbs`` (module docstring); not assembled.

    Parameters
    ----------
    mbs : exudyn.MainSystem
    stage : models.description.planetary.PlanetaryStage
    kinematics : PlanetaryKinematicsInput, optional
        Nominal speeds and mesh frequency; None: at rest (``Omega = 0``, ``f_m`` 1 Hz, the
        sun driving), for frequencies at mean stiffness.
    time_varying : bool
        The phased laws ``k_j(f_m t - gamma_j)``; False: each mesh at its law's mean.
    mesh_damping : (float, float)
        Viscous sun-planet and ring-planet mesh damping (N s/m).
    positions_rad : array_like, shape (N,), optional
        Planet angles instead of the description's (rows and phases follow them).
    phases : array_like, shape (2N,), optional
        Mesh phases (cycles) instead of Parker & Lin's.
    laws : (sun_law, ring_law), optional
        Stiffness laws instead of the description's.
    torques : dict, optional
        Constant torques (N m) on ``"sun"``, ``"ring"``, ``"carrier"``.

    Returns
    -------
    ExudynPlanetary

    Raises
    ------
    ValueError
        A member without mass or polar inertia, a wrong number of angles or phases.
    """
    import exudyn as exu
    import exudyn.itemInterface as ei  # noqa: N813

    _check_members(stage)
    kin = kinematics or PlanetaryKinematicsInput({m: 0.0 for m in MEMBERS}, 1.0, True)
    geo = _geometry(stage, kin.sun_drives)
    r, a = geo["radii"], geo["radii"]["carrier"]
    n_p = int(stage.planet.count)
    psi = np.asarray(stage.positions_rad() if positions_rad is None else positions_rad, float)
    if psi.shape != (n_p,):
        raise ValueError(f"positions_rad: {psi.size} angles; expected {n_p} (planet.count)")
    om = float(kin.speeds["carrier"])
    speeds = dict(kin.speeds)
    speeds["planet"] = om - r["sun"] / r["planet"] * (speeds["sun"] - om)
    sun_law, ring_law = laws if laws is not None else stage_stiffness_laws(stage, kin.sun_drives)
    meshes = phased_mesh_stiffnesses(stage, sun_law, ring_law, kin.sun_drives,
                                     positions_rad=None if positions_rad is None else psi)
    if phases is not None:
        ph = np.asarray(phases, float).reshape(-1)
        if ph.size != 2 * n_p:
            raise ValueError(f"phases: {ph.size} values; expected {2 * n_p} (2N)")
        meshes = [PhasedStiffness(m.name, m.law, float(g % 1.0))
                  for m, g in zip(meshes, ph, strict=True)]

    ground = mbs.AddObject(ei.ObjectGround())
    nodes, bodies = {}, {}
    for name in (*MEMBERS, *(f"planet{j}" for j in range(n_p))):
        member = getattr(stage, "planet" if name.startswith("planet") else name)
        ref = [0.0, 0.0, 0.0]
        if name.startswith("planet"):
            ps = psi[int(name[6:])]
            ref = [a * math.cos(ps), a * math.sin(ps), 0.0]
        nodes[name] = mbs.AddNode(ei.NodeRigidBody2D(referenceCoordinates=ref))
        bodies[name] = mbs.AddObject(ei.ObjectRigidBody2D(
            nodeNumber=nodes[name], mass=float(member.mass),
            inertia=float(member.polar_inertia)))
    h = ExudynPlanetary(mbs, nodes, n_p, psi, r, speeds, om)
    g_marker = mbs.AddMarker(ei.MarkerBodyPosition(bodyNumber=ground, localPosition=[0, 0, 0]))
    g_node = mbs.AddNode(ei.NodePointGround())
    g_coord = mbs.AddMarker(ei.MarkerNodeCoordinate(nodeNumber=g_node, coordinate=0))
    for name in MEMBERS:
        m = getattr(stage, name)
        centre = mbs.AddMarker(ei.MarkerBodyPosition(bodyNumber=bodies[name],
                                                     localPosition=[0, 0, 0]))
        ks, cs = float(m.support_stiffness), float(m.support_damping)
        mbs.AddObject(ei.CartesianSpringDamper(markerNumbers=[g_marker, centre],
                                               stiffness=[ks, ks, 0], damping=[cs, cs, 0]))
        angle = mbs.AddMarker(ei.MarkerNodeCoordinate(nodeNumber=nodes[name], coordinate=2))
        kt, ct, w = float(m.torsional_stiffness), float(m.torsional_damping), speeds[name]
        if kt or ct:
            mbs.AddObject(ei.CoordinateSpringDamper(
                markerNumbers=[g_coord, angle], stiffness=kt, damping=ct,
                springForceUserFunction=0 if w == 0 else _nominal_spring(w)))
    if getattr(stage.planet, "rolling", None) is not None:
        raise ValueError(f"{stage.name}.planet.rolling: a rolling planet bearing; expected the "
                         "spring-damper planet bearing in the Exudyn stage (the rolling "
                         "bearing's linearized stiffness is the lumped model's: --model amm)")
    kp, cp = float(stage.planet.bearing_stiffness), float(stage.planet.bearing_damping)
    for j, ps in enumerate(psi):
        pin = mbs.AddMarker(ei.MarkerBodyPosition(
            bodyNumber=bodies["carrier"], localPosition=[a * math.cos(ps), a * math.sin(ps), 0]))
        centre = mbs.AddMarker(ei.MarkerBodyPosition(bodyNumber=bodies[f"planet{j}"],
                                                     localPosition=[0, 0, 0]))
        mbs.AddObject(ei.CartesianSpringDamper(
            markerNumbers=[pin, centre], stiffness=[kp, kp, 0], damping=[cp, cp, 0],
            springForceUserFunction=0 if (cp == 0 or om == 0) else _carrier_bearing(om)))
    fn = _MeshForces(h, geo, meshes, kin.mesh_frequency_hz, time_varying, mesh_damping)
    h.mesh_element = mbs.AddObject(ei.ObjectGenericODE2(
        nodeNumbers=[nodes[nm] for nm in h.body_names],
        massMatrix=exu.MatrixContainer(), stiffnessMatrix=exu.MatrixContainer(),
        dampingMatrix=exu.MatrixContainer(),
        forceUserFunction=fn.force, jacobianUserFunction=fn.jacobian))
    for name, torque in (torques or {}).items():
        mk = mbs.AddMarker(ei.MarkerNodeCoordinate(nodeNumber=nodes[name], coordinate=2))
        mbs.AddLoad(ei.LoadCoordinate(markerNumber=mk, load=float(torque)))
    h.info.update({"mesh_function": fn, "meshes": tuple(meshes), "geometry": geo,
                   "time_varying": bool(time_varying), "mesh_damping": tuple(mesh_damping),
                   "bodies": bodies, "mesh_frequency_hz": float(kin.mesh_frequency_hz)})
    return h


def _nominal_spring(speed: float):
    """``springForceUserFunction`` of a torsional support of a member turning at ``speed``:
    the spring acts on the angle relative to the nominal rotation."""
    def force(mbs, t, itemNumber, deltaL, deltaL_t, stiffness, damping, offset):
        return stiffness * (deltaL - speed * t - offset) + damping * (deltaL_t - speed)
    return force


def _carrier_bearing(omega: float):
    """``springForceUserFunction`` of a planet bearing: the damper acts on the deflection's
    rate seen from the carrier (turning at ``omega``), ``s' - omega e_z x s``, not on the
    fixed-frame rate (which would add the circulatory force ``c omega e_z x s``)."""
    def force(mbs, t, itemNumber, displacement, velocity, stiffness, damping, offset):
        s, v = displacement, velocity
        return [stiffness[0] * s[0] + damping[0] * (v[0] + omega * s[1]),
                stiffness[1] * s[1] + damping[1] * (v[1] - omega * s[0]), 0.0]
    return force


class _MeshForces:
    """The 2N mesh forces on the stacked node coordinates ``[sun, ring, carrier, planets]``
    (3 each: ``x, y, phi`` about the reference); see the module docstring."""

    def __init__(self, h: ExudynPlanetary, geo: dict, meshes, f_m: float, time_varying: bool,
                 damping) -> None:
        n_p = h.planet_count
        self.n = 3 * (3 + n_p)
        r, a = geo["radii"], geo["radii"]["carrier"]
        self.om = h.carrier_speed
        self.f_m = float(f_m)
        self.meshes = list(meshes)
        self.time_varying = bool(time_varying)
        self.k_mean = np.array([m.mean for m in self.meshes])
        self.c = np.array([damping[0]] * n_p + [damping[1]] * n_p, float)
        self.ref = np.concatenate([h.reference(nm) for nm in h.body_names])
        # line angles at t = 0 (the direction is flank (-sin, cos) of the angle + Omega t)
        fl = self.flank = float(geo.get("flank", 1.0))
        self.beta = np.concatenate([h.psi - fl * geo["alpha_s"], h.psi + fl * geo["alpha_r"]])
        self.const = np.array([a * math.sin(geo["alpha_s"])] * n_p
                              + [-a * math.sin(geo["alpha_r"])] * n_p)
        central = {"sun": 0, "ring": 1}
        self.first = np.array([central["sun"]] * n_p + [central["ring"]] * n_p)
        self.planet = np.array([3 + j for j in range(n_p)] * 2)
        self.rows_idx = np.arange(2 * n_p)
        self.rot = np.zeros((2 * n_p, self.n))  # the angle rows (constant)
        for j in range(n_p):
            self.rot[j, 2] = fl * r["sun"]
            self.rot[j, 3 * (3 + j) + 2] = fl * r["planet"]
            self.rot[n_p + j, 5] = fl * r["ring"]
            self.rot[n_p + j, 3 * (3 + j) + 2] = -fl * r["planet"]
        self.rot_rate = self.om * (self.rot.sum(axis=1))  # d/dt of the -Omega t terms

        # the distinct laws, each evaluated once per call at its meshes' delayed phases
        groups: dict[int, list[int]] = {}
        for j, m in enumerate(self.meshes):
            groups.setdefault(id(m.law), []).append(j)
        self.groups = [(self.meshes[idx[0]].law, np.array(idx),
                        np.array([self.meshes[j].phase for j in idx])) for idx in groups.values()]

    def stiffness(self, t: float) -> np.ndarray:
        """Mesh stiffnesses ``k_j(f_m t - gamma_j)`` (N/m), shape (2N,)."""
        if not self.time_varying:
            return self.k_mean
        k = np.empty(len(self.meshes))
        for law, idx, ph in self.groups:
            k[idx] = law.value(self.f_m * t - ph)
        return k

    def _directions(self, t: float):
        """``(t_x, t_y)`` (2N each) of the lines at time ``t``, signed by the flank."""
        ang = self.beta + self.om * t
        if self.flank == 1.0:
            return -np.sin(ang), np.cos(ang)
        return self.flank * -np.sin(ang), self.flank * np.cos(ang)

    def rows(self, t: float):
        """``W(t)`` (2N, n) of the translations and angles and ``W'(t)``."""
        tx, ty = self._directions(t)
        W = self.rot.copy()
        Wd = np.zeros_like(W)
        i, b, p = self.rows_idx, 3 * self.first, 3 * self.planet
        W[i, b], W[i, b + 1], W[i, p], W[i, p + 1] = tx, ty, -tx, -ty
        om = self.om
        Wd[i, b], Wd[i, b + 1], Wd[i, p], Wd[i, p + 1] = -om * ty, om * tx, om * ty, -om * tx
        return W, Wd

    def deflections(self, t: float, q, q_t):
        """Mesh compressions ``d`` (2N,), their rates ``d'`` (2N,) and the line directions
        ``(t_x, t_y)`` at time ``t`` from the stacked coordinates and velocities."""
        x = (np.asarray(q, float) + self.ref).reshape(-1, 3)
        v = np.asarray(q_t, float).reshape(-1, 3)
        tx, ty = self._directions(t)
        rel = x[self.first, :2] - x[self.planet, :2]
        vrel = v[self.first, :2] - v[self.planet, :2]
        d = (self.rot @ x.reshape(-1) + self.const - t * self.rot_rate
             + tx * rel[:, 0] + ty * rel[:, 1])
        dd = (self.rot @ v.reshape(-1) - self.rot_rate + tx * vrel[:, 0] + ty * vrel[:, 1]
              + self.om * (tx * rel[:, 1] - ty * rel[:, 0]))
        return d, dd, tx, ty

    def force(self, mbs, t, itemNumber, q, q_t):
        d, dd, tx, ty = self.deflections(t, q, q_t)
        F = self.stiffness(t) * d + self.c * dd
        out = -(self.rot.T @ F).reshape(-1, 3)
        n_p = len(F) // 2
        for sl, body in ((slice(0, n_p), 0), (slice(n_p, None), 1)):
            out[body, 0] -= F[sl] @ tx[sl]
            out[body, 1] -= F[sl] @ ty[sl]
        fx, fy = F * tx, F * ty
        out[3:, 0] += fx[:n_p] + fx[n_p:]
        out[3:, 1] += fy[:n_p] + fy[n_p:]
        return out.reshape(-1)

    def jacobian(self, mbs, t, itemNumber, q, q_t, fODE2, fODE2_t):
        W, Wd = self.rows(t)
        k = self.stiffness(t)
        return W.T @ ((fODE2 * k)[:, None] * W + (fODE2 * self.c)[:, None] * Wd
                      + (fODE2_t * self.c)[:, None] * W)
