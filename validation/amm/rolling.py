"""Rolling-element bearings in the AMM time integration (``docs/bearings.md``).

A bearing with ``[bearings.rolling]`` carries, instead of its spring, the nonlinear force of
its rolling elements (:mod:`models.bearings.load_zone`): at the shaft's bearing station
displacement ``u = (u_y, u_z)`` (m, rows :meth:`validation.amm.model.AMMModel.station_rows`)
element ``j`` at angle ``psi_j = theta_c(t) + 2 pi j / Z`` has the approach

    delta_j = cos(alpha) (u . e_j - c / 2) - beta_j(t)

(``c`` the radial clearance: contact is lost where ``delta_j <= 0``; ``beta_j`` the extra
clearance of a localized defect, :mod:`models.bearings.defects`) and carries ``Q_j = K
delta_j^n``; the force on the shaft is ``-cos(alpha) sum_j Q_j e_j``. The cage angle
``theta_c`` advances at the cage frequency FTF of the shaft (outer ring in the housing), with
optional random slip per cage revolution. The bearing's ``damping_y`` / ``damping_z`` stay a
linear damper.

How it is built: the AMM model is assembled from the *linearized description*
(:func:`linearized_description`: each rolling bearing a spring-damper with the diagonal of
its tangent stiffness at the static load), and :class:`RollingBearingForces` is the
``state_force`` of :func:`validation.amm.simulate.simulate`: it cancels those linear springs
(``+ R^T K_lin R x``) and adds the Hertzian forces, with its exact Jacobian. The start state
is the static equilibrium of the nonlinear model (:func:`rolling_static_state`, Newton steps
around :func:`validation.amm.simulate.static_state`).

The law is evaluated by a compiled kernel (:mod:`validation.amm.rolling_kernel`, numba; one
call per right-hand side adds ``M^-1 F`` to the accelerations in place); ``compiled=False``
evaluates the same equations in numpy, the reference the kernel is tested against (to 1e-12,
and records within the integrator's error: ``tests/test_rolling_kernel.py``).

Periods: the ball-pass frequencies are in general incommensurate with the mesh frequencies,
so a description with rolling bearings is analysed by time integration only; ``floquet``,
``spectrum`` and the other periodic analyses refuse it in one line naming the bearing
(:mod:`models.core.rolling`).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from floquet.resultstyle import ResultBunch
from models.bearings.defects import CageAngle, SpallTable, check_defect
from models.bearings.description import hertz_law, rolling_frequencies
from models.description.schema import BearingDefect, RollingElements
from models.gears.geometry import shaft_speed_ratios
from models.testbed import testbed
from validation.amm.antialias import (
    ATTENUATION_DB,
    OVERSAMPLE,
    PASS_FRACTION,
    antialias_decimate,
    antialias_note,
    filter_margin,
)
from validation.amm.drive import described_amm
from validation.amm.simulate import simulate, static_state
from validation.common.results import SimulateData

__all__ = ["SKF_6205", "BearingFaultRecord", "RollingBearingForces", "RollingSimulation",
           "has_rolling_bearings", "with_rolling_bearings", "linearized_description",
           "rolling_static_state", "simulate_rolling", "simulate_bearing_fault",
           "rolling_simulate_data", "spring_description"]

#: SKF 6205 deep-groove ball bearing (the Case Western Reserve drive-end bearing)
SKF_6205 = RollingElements(type="ball", elements=9, element_diameter=0.00794,
                           pitch_diameter=0.03904)


def has_rolling_bearings(gb) -> bool:
    """Whether any bearing of ``gb`` has ``[bearings.rolling]``."""
    return any(b.rolling is not None for b in gb.bearings)


def _bearing_index(gb, bearing) -> int:
    if isinstance(bearing, str):
        names = [b.name for b in gb.bearings]
        if bearing not in names:
            raise ValueError(f"bearing = {bearing!r}: expected a bearing name "
                             f"({', '.join(n for n in names if n)}) or an index")
        return names.index(bearing)
    if isinstance(bearing, bool) or not isinstance(bearing, int) \
            or not 0 <= bearing < len(gb.bearings):
        raise ValueError(f"bearing = {bearing!r}: expected an index 0 .. "
                         f"{len(gb.bearings) - 1} or a name")
    return bearing


def with_rolling_bearings(gb, geometry: RollingElements = SKF_6205, bearings=None):
    """``gb`` with ``[bearings.rolling] = geometry`` on the listed bearings (indices or
    names; None: every bearing without one). Bearings that have one keep it."""
    which = range(len(gb.bearings)) if bearings is None else \
        [_bearing_index(gb, b) for b in bearings]
    bs = list(gb.bearings)
    for i in which:
        if bs[i].rolling is None:
            bs[i] = dataclasses.replace(bs[i], rolling=geometry)
    return dataclasses.replace(gb, bearings=tuple(bs))


def _spring_description(gb, stiffness=None):
    """``gb`` with every rolling bearing a spring-damper (``stiffness``: index -> (k_y,
    k_z) N/m; default the description's ``stiffness_y`` / ``stiffness_z``)."""
    bs = []
    for i, b in enumerate(gb.bearings):
        if b.rolling is not None:
            ky, kz = (b.stiffness_y, b.stiffness_z) if stiffness is None else stiffness[i]
            b = dataclasses.replace(b, rolling=None, stiffness_y=float(ky),
                                    stiffness_z=float(kz))
        bs.append(b)
    return dataclasses.replace(gb, bearings=tuple(bs))


def spring_description(gb):
    """``gb`` with every rolling bearing its spring-damper (``stiffness_y`` /
    ``stiffness_z``): the same DOFs and sizes, e.g. for a request's size estimate."""
    return _spring_description(gb)


class RollingBearingForces:
    """The rolling bearings' generalized force ``(t, x, v) -> (n,)`` on an AMM model built
    from a description where they are spring-dampers (module docstring).

    Parameters
    ----------
    model : AMMModel
        Built from ``_spring_description(gb, ...)``: same DOFs as ``gb`` would give.
    gb : Gearbox
        The description with the rolling bearings.
    motor_angle : callable, optional
        ``t -> nominal motor angle (rad)``; default ``2 pi speed_rpm / 60 t`` at the
        model's speed.
    duration : float
        Simulated time (s) that the slip sequence must cover.
    load_angles : dict, optional
        Bearing index -> angle (rad) of its static load: the default centre of its defect
        and the cage's angle at ``t = 0``.
    compiled : bool
        Evaluate the law with the compiled kernel (:mod:`validation.amm.rolling_kernel`,
        default) or with numpy (the reference it is tested against): the same equations.
    """

    def __init__(self, model, gb, motor_angle=None, duration: float = 10.0,
                 load_angles: dict | None = None, compiled: bool = True):
        self.gb, self.model = gb, model
        self.indices = [i for i, b in enumerate(gb.bearings) if b.rolling is not None]
        if motor_angle is None:
            w = model.speed_rpm * 2 * math.pi / 60
            motor_angle = (lambda t: w * t)  # noqa: E731
        self.motor_angle = motor_angle
        load_angles = load_angles or {}
        ratio = shaft_speed_ratios(gb)
        rows, klin, self.parts = [], [], []
        for i in self.indices:
            b = gb.bearings[i]
            r, law = b.rolling, hertz_law(b.rolling, f"bearings[{i}].rolling")
            rows.append(model.station_rows(b.shaft, b.position))
            klin.append(np.diag(model.elements.support(i).stiffness))
            self.parts.append(self._part(i, r, law, abs(float(ratio[b.shaft])), duration,
                                         load_angles.get(i, 0.0)))
        self.R = np.concatenate(rows) if rows else np.zeros((0, model.n))
        kl = np.concatenate(klin) if klin else np.zeros(0)
        self.RtKlR = (self.R.T * kl) @ self.R
        self._stack()
        self.law = None
        if compiled and self.nb:
            from validation.amm.rolling_kernel import CompiledLaw  # numba: imported lazily
            self.law = CompiledLaw(self)

    @staticmethod
    def _part(i, r, law, shaft_ratio, duration, load_angle):
        d = r.defect
        if d is not None:
            check_defect(d, r.elements, r.element_diameter, f"bearings[{i}].rolling.defect")
        f = rolling_frequencies(r, 1.0)  # orders of the shaft frequency
        cage_order = f.ftf * shaft_ratio  # cage revolutions per motor revolution
        revs = int(math.ceil(duration * 1e3 * cage_order)) + 2  # generous: up to 60 krpm
        cage = CageAngle(0.0 if d is None else d.slip_percent / 100, revs,
                         0 if d is None else d.seed)
        spall = None
        if d is not None:
            centre = math.radians(d.angle_deg) if d.angle_deg is not None else \
                (0.0 if d.location == "element" else load_angle)
            spall = (d.location, d.depth, SpallTable(math.radians(d.width_deg)), centre)
        ratio_r = r.element_diameter / r.pitch_diameter * math.cos(
            math.radians(r.contact_angle_deg))
        return {"Z": r.elements, "K": law.constant, "n": law.exponent,
                "c2": r.radial_clearance / 2, "ca": math.cos(math.radians(r.contact_angle_deg)),
                "cage_order": cage_order, "shaft_ratio": shaft_ratio, "cage": cage,
                "offset": load_angle, "spall": spall,
                # ball spin per cage revolution: BSF / FTF = (D / d) (1 + r)
                "spin_per_cage": (1 + ratio_r) * r.pitch_diameter / r.element_diameter}

    def _stack(self):
        p = self.parts
        self.nb = len(p)
        self.bidx = np.concatenate([np.full(q["Z"], j) for j, q in enumerate(p)]).astype(int) \
            if p else np.zeros(0, int)
        self.j_off = np.concatenate([2 * np.pi * np.arange(q["Z"]) / q["Z"] for q in p]) \
            if p else np.zeros(0)
        self.first = np.concatenate([[0], np.cumsum([q["Z"] for q in p])[:-1]]).astype(int) \
            if p else np.zeros(0, int)
        for name in ("K", "n", "c2", "ca"):
            setattr(self, "e_" + name, np.array([p[b][name] for b in self.bidx]))
        self.e_Kca = self.e_K * self.e_ca
        ns = {q["n"] for q in p}
        self.exponent = ns.pop() if len(ns) == 1 else None
        self.Ry, self.Rz = self.R[2 * self.bidx], self.R[2 * self.bidx + 1]  # (n_e, n)
        self.RyT, self.RzT = self.Ry.T.copy(), self.Rz.T.copy()
        self.cage_orders = np.array([q["cage_order"] for q in p])
        self.offsets = np.array([q["offset"] for q in p])
        self.slipping = any(q["cage"].slip > 0 for q in p)
        self.defective = any(q["spall"] is not None for q in p)

    # -------------------------------------------------------------- kinematics
    def cage_angles(self, t: float) -> np.ndarray:
        """Cage angle (rad) of each rolling bearing at time ``t`` (s), (n_b,)."""
        nom = self.cage_orders * float(self.motor_angle(t))
        if self.slipping:
            nom = np.array([q["cage"].scalar(v) for q, v in zip(self.parts, nom, strict=True)])
        return self.offsets + nom

    def extra_clearance(self, t, psi: np.ndarray, cage: np.ndarray) -> np.ndarray:
        """The defects' extra clearance ``beta_j`` (m) of every element: at one time ``t``
        (s) with ``psi`` (n_e,) and ``cage`` (n_b,), or at times ``t`` (n_t,) with ``psi``
        (n_t, n_e) and ``cage`` (n_t, n_b)."""
        beta = np.zeros(psi.shape)
        for b, q in enumerate(self.parts):
            if q["spall"] is None:
                continue
            loc, depth, table, centre = q["spall"]
            sl = slice(self.first[b], self.first[b] + q["Z"])
            if loc == "outer":
                beta[..., sl] = depth * table(psi[..., sl] - centre)
            elif loc == "inner":
                shaft = q["shaft_ratio"] * np.asarray(self.motor_angle(t), float)
                beta[..., sl] = depth * table(psi[..., sl] - centre - shaft[..., None])
            else:  # element 0: spin angle relative to the cage, facing the outer race at 0
                gamma = centre + q["spin_per_cage"] * (cage[..., b] - q["offset"])
                beta[..., self.first[b]] = depth * (table(gamma) + table(gamma - np.pi))
        return beta

    def loads_over_time(self, t, x) -> np.ndarray:
        """:meth:`bearing_loads` (N, (n_t, n_b, 2)) at times ``t`` (s, (n_t,)) with the
        coordinates held at ``x`` (n,): the bearings' own excitation (the same law,
        vectorized over time)."""
        t = np.asarray(t, float)
        th = np.asarray(self.motor_angle(t), float)
        nom = th[:, None] * self.cage_orders[None, :]
        if self.slipping:
            nom = np.stack([q["cage"](nom[:, b]) for b, q in enumerate(self.parts)], axis=1)
        cage = self.offsets + nom
        psi = cage[:, self.bidx] + self.j_off
        cs, sn = np.cos(psi), np.sin(psi)
        x = np.asarray(x, float)
        delta = self.e_ca * ((self.Ry @ x) * cs + (self.Rz @ x) * sn - self.e_c2)
        if self.defective:
            delta -= self.extra_clearance(t, psi, cage)
        q = self._element_loads(np.maximum(delta, 0.0))
        out = np.zeros((t.size, self.nb, 2))
        for b in range(self.nb):
            sel = self.bidx == b
            out[:, b, 0] = (q[:, sel] * cs[:, sel]).sum(axis=1)
            out[:, b, 1] = (q[:, sel] * sn[:, sel]).sum(axis=1)
        return out

    def _contacts(self, t, x):
        """Per element: cos, sin of its angle and its compression (m, 0 without contact)."""
        cage = self.cage_angles(t)
        psi = cage[self.bidx] + self.j_off
        cs, sn = np.cos(psi), np.sin(psi)
        delta = self.e_ca * ((self.Ry @ x) * cs + (self.Rz @ x) * sn - self.e_c2)
        if self.defective:
            delta -= self.extra_clearance(t, psi, cage)
        return cs, sn, np.maximum(delta, 0.0)

    def _element_loads(self, d):
        n = self.exponent if self.exponent is not None else self.e_n
        return self.e_Kca * d ** n

    def bearing_loads(self, t: float, x) -> np.ndarray:
        """``F(u)`` (N, (n_b, 2)): the radial load each rolling bearing carries at ``t``."""
        if self.law is not None:
            return self.law.loads(t, self.R @ np.asarray(x, float)).reshape(self.nb, 2)
        cs, sn, d = self._contacts(t, np.asarray(x, float))
        q = self._element_loads(d)
        return np.stack([np.bincount(self.bidx, q * cs, self.nb),
                         np.bincount(self.bidx, q * sn, self.nb)], axis=1)

    def loads_along(self, t, x) -> np.ndarray:
        """:meth:`bearing_loads` (N, (n_t, n_b, 2)) at times ``t`` (s, (n_t,)) with the
        coordinates ``x`` (n_t, n) of each time (e.g. a simulation's output)."""
        t, x = np.asarray(t, float), np.asarray(x, float)
        if self.law is not None:
            return self.law.loads_along(t, x @ self.R.T).reshape(t.size, self.nb, 2)
        return np.array([self.bearing_loads(tk, xk) for tk, xk in zip(t, x, strict=True)]
                        ).reshape(t.size, self.nb, 2)

    def __call__(self, t, x, v):
        if self.law is not None:
            return self.RtKlR @ x - self.R.T @ self.law.loads(t, self.R @ x)
        cs, sn, d = self._contacts(t, x)
        q = self._element_loads(d)
        return self.RtKlR @ x - self.RyT @ (q * cs) - self.RzT @ (q * sn)

    def premultiplied(self, Minv, x_ref):
        """The compiled in-place terms of the first-order system in ``y = [x - x_ref, v]``
        (:meth:`validation.amm.rolling_kernel.CompiledLaw.premultiplied`), or None on the
        numpy path (:func:`validation.amm.state_force.with_state_force` then calls
        :meth:`__call__` and :meth:`jacobian`)."""
        return None if self.law is None else self.law.premultiplied(Minv, x_ref, self.RtKlR)

    def tangent(self, t: float, x) -> np.ndarray:
        """Block-diagonal tangent stiffness ``dF/du`` (N/m, (2 n_b, 2 n_b))."""
        if self.law is not None:
            return self.law.tangent(t, self.R @ np.asarray(x, float))
        cs, sn, d = self._contacts(t, np.asarray(x, float))
        w = self.e_n * self.e_K * d ** (self.e_n - 1) * self.e_ca ** 2 * (d > 0)
        kt = np.zeros((2 * self.nb, 2 * self.nb))
        yy, yz, zz = (np.bincount(self.bidx, w * a, self.nb) for a in (cs * cs, cs * sn, sn * sn))
        i = 2 * np.arange(self.nb)
        kt[i, i], kt[i, i + 1], kt[i + 1, i], kt[i + 1, i + 1] = yy, yz, yz, zz
        return kt

    def jacobian(self, t, x, v):
        """``(dF/dx, dF/dv)`` of :meth:`__call__` (each (n, n))."""
        dx = self.RtKlR - self.R.T @ self.tangent(t, x) @ self.R
        return dx, np.zeros_like(dx)


def rolling_static_state(model, forces: RollingBearingForces, t: float = 0.0,
                         tol: float = 1e-7, max_iter: int = 40) -> np.ndarray:
    """Static equilibrium x (n,) of the model with its rolling bearings at time ``t`` (s):
    Newton steps, each a :func:`validation.amm.simulate.static_state` of the model with the
    bearings' tangent stiffness (so the meshes' backlash branches are handled there).

    Raises
    ------
    RuntimeError
        No convergence (e.g. an unloaded bearing with clearance: no unique position).
    """
    phases = model.phases(t) if hasattr(model, "phases") else None
    x = static_state(model, phases)
    R = forces.R
    for _ in range(max_iter):
        kt = forces.tangent(t, x)
        corr = R.T @ kt @ R - forces.RtKlR
        m_t = dataclasses.replace(model, K0=model.K0 + corr)
        load = model.f + forces(t, x, None) + corr @ x
        x_new = static_state(m_t, phases, load=load)
        if np.max(np.abs(R @ (x_new - x))) <= tol * max(np.max(np.abs(R @ x_new)), 1e-12):
            return x_new
        x = x_new
    raise RuntimeError("rolling_static_state: no static equilibrium after "
                       f"{max_iter} Newton steps (a bearing without load inside its clearance?)")


def _healthy(gb):
    bs = tuple(b if b.rolling is None or b.rolling.defect is None else
               dataclasses.replace(b, rolling=dataclasses.replace(b.rolling, defect=None))
               for b in gb.bearings)
    return dataclasses.replace(gb, bearings=bs)


def _static_linearization(gb, modes_per_plane, basis, speed_rpm, compiled=True):
    """Per rolling bearing index: its static load (N, (2,)) and tangent stiffness (N/m,
    (2, 2)) with healthy bearings at ``t = 0``, from the model with the description's
    springs."""
    model = described_amm(_spring_description(gb), modes_per_plane, basis, speed_rpm=speed_rpm)
    forces = RollingBearingForces(model, _healthy(gb), duration=1.0, compiled=compiled)
    x = rolling_static_state(model, forces)
    loads, kt = forces.bearing_loads(0.0, x), forces.tangent(0.0, x)
    return {i: (loads[j], kt[2 * j:2 * j + 2, 2 * j:2 * j + 2])
            for j, i in enumerate(forces.indices)}


def linearized_description(gb, modes_per_plane=None, basis=None, speed_rpm=None):
    """``gb`` with every rolling bearing a spring-damper whose ``stiffness_y`` /
    ``stiffness_z`` are the diagonal of its tangent stiffness at the static load (healthy,
    cage at its ``t = 0`` angle; the off-diagonal term is dropped): the linear model the
    periodic analyses could use at a stated load, and the reference model of
    :func:`simulate_rolling`."""
    kw = {k: v for k, v in (("modes_per_plane", modes_per_plane), ("basis", basis))
          if v is not None}
    lin = _static_linearization(gb, kw.get("modes_per_plane", 3), kw.get("basis", "enriched"),
                                speed_rpm) if has_rolling_bearings(gb) else {}
    return _spring_description(gb, {i: (k[0, 0], k[1, 1]) for i, (_, k) in lin.items()})


class RollingSimulation(ResultBunch):
    """A time integration with rolling-element bearings (keys in :func:`simulate_rolling`)."""

    UNITS = {"t": "s", "bearing_load": "N", "bearing_displacement": "m",
             "housing_force": "N", "static_load": "N", "load_angle": "rad",
             "cage_angle": "rad"}

    def _summary(self) -> str:
        s = self.simulation
        return (f"{len(self.bearing_indices)} rolling bearings, {s.t[-1] - s.t[0]:g} s, "
                f"{s.t.size} samples, wall {s.wall_time:.2f} s")

    def housing_force(self, i: int) -> np.ndarray:
        """Force (N, (n_t, 2), y and z) that bearing ``gb.bearings[i]`` transmits to the
        housing: the Hertzian load plus the damper for a rolling bearing, the spring-damper
        rows otherwise."""
        if i in self.bearing_indices:
            return self.housing_forces[:, self.bearing_indices.index(i)]
        kr, cr = self.model.bearing_force_rows(i)
        s = self.simulation
        return s.x @ kr.T + s.v @ cr.T


def simulate_rolling(gb, duration: float, *, modes_per_plane: int = 3,
                     basis: str = "enriched", speed_rpm: float | None = None, profile=None,
                     compiled: bool = True, **options) -> RollingSimulation:
    """Integrate the AMM model of ``gb`` with its rolling bearings' nonlinear forces.

    Parameters
    ----------
    gb : Gearbox
        With at least one ``[bearings.rolling]`` (defects in ``[bearings.rolling.defect]``).
    duration : float
        Simulated time (s).
    modes_per_plane, basis
        As :func:`validation.amm.model.build_amm`.
    speed_rpm : float, optional
        Motor speed (default the description's).
    profile : SpeedProfile or True, optional
        Motor speed profile (``True``: the description's ``operating.profile``).
    compiled : bool
        The bearings' law compiled (default) or in numpy (the reference): see
        :class:`RollingBearingForces`.
    **options
        Other keywords of :func:`validation.amm.simulate.simulate` (``dt_out``, ``n_out``,
        ``rtol``, ``method``, ...).

    Returns
    -------
    RollingSimulation
        ``simulation`` (:class:`SimulationResult`), ``model`` (the AMM model of the
        linearized description), ``forces`` (:class:`RollingBearingForces`), ``t`` (s,
        (n_t,)), ``bearing_indices`` (list of the rolling bearings' indices),
        ``bearing_load`` (N, (n_t, n_b, 2): the Hertzian load each carries),
        ``bearing_displacement`` (m, (n_t, n_b, 2)), ``housing_forces`` (N, (n_t, n_b, 2):
        load plus damper), ``static_load`` (N, (n_b, 2)), ``load_angle`` (rad, (n_b,)),
        ``cage_angle`` (rad, (n_t, n_b)) and ``frequencies`` (list of
        :class:`models.bearings.BearingFrequencies` at each bearing's shaft speed).
    """
    if not has_rolling_bearings(gb):
        raise ValueError("gb: expected a description with a [bearings.rolling] table (the "
                         "spring-damper bearings are simulated by validation.amm.simulate)")
    if profile is True:
        profile = gb.operating.profile
        if profile is None:
            raise ValueError("profile = True: the description has no operating.profile")
    lin = _static_linearization(gb, modes_per_plane, basis, speed_rpm, compiled)
    gb_lin = _spring_description(gb, {i: (k[0, 0], k[1, 1]) for i, (_, k) in lin.items()})
    model = described_amm(gb_lin, modes_per_plane, basis, speed_rpm=speed_rpm)
    angles = {i: math.atan2(w[1], w[0]) for i, (w, _) in lin.items()}
    motor = None if profile is None else profile.angle
    t0 = float(options.get("t0", 0.0))
    forces = RollingBearingForces(model, gb, motor, t0 + float(duration), angles, compiled)
    x0 = rolling_static_state(model, forces, t0)
    sim = simulate(model, duration, profile=profile, x0=x0, state_force=forces, **options)
    loads = forces.loads_along(sim.t, sim.x)
    disp = (sim.x @ forces.R.T).reshape(sim.t.size, forces.nb, 2)
    damp = np.array([[gb.bearings[i].damping_y, gb.bearings[i].damping_z]
                     for i in forces.indices])
    vel = (sim.v @ forces.R.T).reshape(sim.t.size, forces.nb, 2)
    shaft_hz = {}
    speed = model.speed_rpm / 60
    ratio = shaft_speed_ratios(gb)
    for i in forces.indices:
        shaft_hz[i] = abs(float(ratio[gb.bearings[i].shaft])) * speed
    return RollingSimulation(
        simulation=sim, model=model, forces=forces, t=sim.t,
        bearing_indices=list(forces.indices), bearing_load=loads,
        bearing_displacement=disp, housing_forces=loads + damp[None] * vel,
        static_load=np.array([lin[i][0] for i in forces.indices]),
        load_angle=np.array([angles[i] for i in forces.indices]),
        cage_angle=np.array([forces.cage_angles(t) for t in sim.t]),
        frequencies=[rolling_frequencies(gb.bearings[i].rolling, shaft_hz[i])
                     for i in forces.indices])


class BearingFaultRecord(ResultBunch):
    """A simulated bearing record (keys in :func:`simulate_bearing_fault`)."""

    UNITS = {"t": "s", "signal": "N", "fs": "Hz", "shaft_hz": "Hz"}

    def _summary(self) -> str:
        lb = self.labels
        return (f"{lb['location'] or 'healthy'} bearing {lb['bearing']!r}, "
                f"{self.t.size} samples at {self.fs:g} Hz")


def simulate_bearing_fault(gb=None, *, bearing=0, location: str | None = "outer",
                           depth: float = 20e-6, width_deg: float = 10.0,
                           angle_deg: float | None = None, slip_percent: float = 0.0,
                           duration: float = 1.0, fs: float = 20000.0,
                           speed_rpm: float | None = None, geometry=None, seed: int = 0,
                           noise: float = 0.0, modes_per_plane: int = 3,
                           basis: str = "modes", rtol: float = 1e-7,
                           compiled: bool = True) -> BearingFaultRecord:
    """Simulate a record of a gearbox with a (faulted) rolling-element bearing.

    Parameters
    ----------
    gb : Gearbox, optional
        Description (default the embedded testbed). Bearings with ``[bearings.rolling]``
        carry the nonlinear Hertzian force; the bearing ``bearing`` is made a rolling one
        with ``geometry`` if it is not.
    bearing : int or str
        Index or name of the bearing that carries the defect (and whose housing force is
        the signal).
    location : {"outer", "inner", "element"} or None
        Defect location; None: healthy (the description's defect, if any, is removed).
    depth : float
        Spall depth (m, >= 0): the extra clearance of an element crossing it.
    width_deg : float
        Angular width of the spall (degrees, at most 360 / Z).
    angle_deg : float, optional
        Angular position of the spall's centre (degrees from +Y towards +Z: outer race in
        the housing; inner race on the shaft at t = 0; element: on the element's surface,
        0 facing the outer race, at t = 0); default the centre of the static load zone
        (element: 0).
    slip_percent : float
        Random slip (%): the cage speed of each cage revolution is multiplied by ``1 + s e``,
        ``e`` standard normal, ``s = slip_percent / 100`` (seeded by ``seed``).
    duration : float
        Record length (s).
    fs : float
        Sample rate (Hz) of the returned record: the integrator's output at those instants,
        no anti-alias filter (content above ``fs / 2`` folds into the band;
        :func:`validation.amm.bearing_record.bearing_fault_record` filters and decimates).
    speed_rpm : float, optional
        Motor speed (default the description's operating speed).
    geometry : RollingElements, optional
        Geometry given to bearings that have none (default :data:`SKF_6205`).
    seed : int
        Seed of the slip and of the measurement noise.
    noise : float
        Standard deviation (N) of white noise added to the signal.
    modes_per_plane, basis
        AMM basis (default the paper's 23-DOF ``modes`` basis: several times faster than
        the ``enriched`` default of the other analyses).
    rtol : float
        Integrator tolerance.
    compiled : bool
        The bearings' law compiled (default) or in numpy (the reference implementation of
        the same equations, :class:`RollingBearingForces`).

    Returns
    -------
    BearingFaultRecord
        ``t`` (s, (N,)), ``signal`` (N, (N,)): the force the bearing transmits to the
        housing along its static load direction (the rigid housing's acceleration times its
        mass), ``fs`` (Hz), ``shaft_hz`` (Hz), ``frequencies``
        (:class:`models.bearings.BearingFrequencies` of that bearing at its shaft speed),
        ``labels`` (dict: ``location``, ``depth``, ``width_deg``, ``slip_percent``,
        ``speed_rpm``, ``bearing``), ``simulation`` (the :class:`RollingSimulation`).

    Raises
    ------
    ValueError
        A bad argument, one line naming it (a spall wider than 360 / Z, a negative depth).
    """
    gb = testbed() if gb is None else gb
    i = _bearing_index(gb, bearing)
    gb = with_rolling_bearings(gb, SKF_6205 if geometry is None else geometry, [i])
    rol = gb.bearings[i].rolling
    defect = None
    if location is not None:
        defect = BearingDefect(location, float(depth), float(width_deg),
                               None if angle_deg is None else float(angle_deg),
                               float(slip_percent), int(seed))
        check_defect(defect, rol.elements, rol.element_diameter, "defect")
    bs = list(gb.bearings)
    bs[i] = dataclasses.replace(bs[i], rolling=dataclasses.replace(rol, defect=defect))
    gb = dataclasses.replace(gb, bearings=tuple(bs))
    if not (isinstance(fs, int | float) and math.isfinite(fs) and fs > 0):
        raise ValueError(f"fs = {fs!r}: expected a sample rate > 0 (Hz)")
    res = simulate_rolling(gb, duration, modes_per_plane=modes_per_plane, basis=basis,
                           speed_rpm=speed_rpm, dt_out=1.0 / fs, rtol=rtol, compiled=compiled)
    j = res.bearing_indices.index(i)
    a = res.load_angle[j]
    sig = res.housing_forces[:, j] @ np.array([math.cos(a), math.sin(a)])
    if noise > 0:
        sig = sig + np.random.default_rng(seed + 1).normal(0.0, noise, sig.size)
    freq = res.frequencies[j]
    speed = res.model.speed_rpm
    return BearingFaultRecord(
        t=res.t, signal=sig, fs=float(fs), shaft_hz=freq.shaft_hz, frequencies=freq,
        labels={"location": location, "depth": float(depth) if defect else 0.0,
                "width_deg": float(width_deg) if defect else 0.0,
                "slip_percent": float(slip_percent) if defect else 0.0,
                "speed_rpm": float(speed), "bearing": gb.bearings[i].name or f"bearing{i}"},
        simulation=res)


def rolling_simulate_data(gb, duration: float, sample_rate_hz: float, modes_per_plane: int,
                          basis: str, profile: bool, variant: dict):
    """The ``simulate`` command's signals (:func:`validation.analyses.simulate_data`, AMM)
    for a description with rolling bearings: the same names, the bearing forces those the
    bearings transmit to the housing (Hertzian load plus damper for the rolling ones).

    The signals are anti-aliased (:mod:`validation.amm.antialias`): the integration's output
    at :data:`OVERSAMPLE` times ``sample_rate_hz``, a Kaiser FIR low-pass flat to 0.45 of the
    rate and 100 dB down from half of it, every :data:`OVERSAMPLE`-th sample kept (the
    Hertzian contact's ball-pass harmonics above half the rate would fold into the band).
    The integration runs :func:`filter_margin` longer on each side; ``t`` starts there.

    Returns
    -------
    validation.common.results.SimulateData
        With ``antialias`` (the filter in words), ``passband_hz`` and ``stopband_db``.
    """
    fs_sim = float(sample_rate_hz) * OVERSAMPLE
    margin = filter_margin(sample_rate_hz)
    res = simulate_rolling(gb, duration + 2 * margin, modes_per_plane=modes_per_plane,
                           basis=basis, profile=True if profile else None, dt_out=1.0 / fs_sim)
    r, amm = res.simulation, res.model
    sig = {}
    for g in gb.gears:
        sig[f"{g.name}.angular_velocity"] = r.v[:, amm.index(f"theta.{g.name}")]
        ty, tz = amm.gear_translation_rows(g.name)
        sig[f"{g.name}.y"] = r.x @ ty
        sig[f"{g.name}.z"] = r.x @ tz
    for i, name in enumerate(r.mesh_names):
        sig[f"{name}.deflection"] = r.u_mesh[:, i]
        sig[f"{name}.force"] = r.f_mesh[:, i]
        if r.te_mesh is not None:
            sig[f"{name}.transmission_error"] = r.te_mesh[:, i]
    for i, b in enumerate(gb.bearings):
        fb = res.housing_force(i)
        label = b.name or f"bearing{i}"
        sig[f"{label}.force_y"] = fb[:, 0]
        sig[f"{label}.force_z"] = fb[:, 1]
    names = list(sig)
    y, skip = antialias_decimate(np.column_stack([sig[k] for k in names]), fs_sim, OVERSAMPLE)
    t = r.t[skip::OVERSAMPLE][:y.shape[0]]
    first = int(np.searchsorted(t, r.t[0] + margin - 0.5 / fs_sim))
    keep = slice(first, first + int(math.floor(duration * sample_rate_hz + 1e-9)) + 1)
    sig = {k: y[keep, j] for j, k in enumerate(names)}
    return SimulateData({"model": "amm", **variant, "t": t[keep], "signals": sig,
                         "antialias": antialias_note(OVERSAMPLE),
                         "passband_hz": PASS_FRACTION * sample_rate_hz,
                         "stopband_db": ATTENUATION_DB,
                         "wall_time_s": r.wall_time, "realtime_factor": r.simulated_per_wall,
                         "method": r.method,
                         "rolling_bearings": "nonlinear Hertzian force (time integration; "
                         "no periodic analysis: ball pass incommensurate with the meshes)"})
