"""Standalone assumed-mode (AMM) model of a multi-stage gearbox (Eqs. 1-12), numpy/scipy only.

Independent of the Exudyn builders: it reads the description from :mod:`models` and
assembles

    M x'' + C x' + K(t) x = f,    K(t) = K0 + sum_i k_i(p_i(t)) w_i w_i^T,

with x = [torsional angles (motor, gears, load; Eq. 1), then per shaft and bending plane
(Y, Z) the Ritz coordinates (Eq. 2)].  ``w_i`` (the mesh coupling vector of mesh i) gives
the deflection along the line of action u_i = w_i . x (Eqs. 6-9, derived from the gear
geometry in :mod:`models.geometry`), ``p_i`` is the mesh phase in cycles.  Mesh damping
enters as ``c_i w_i w_i^T`` (Eq. 12), backlash (Eqs. 10-11) is left to the nonlinear
integrator (:mod:`validation.simulate`); this object is the linear, in-contact model.

Shaft bending (Eq. 5) per plane: rho A int phi^T phi + rho I int phi'^T phi' (shaft
rotary inertia) + gear masses m phi^T phi and diametral inertias J_d phi'^T phi' at the
gears; EI int phi''^T phi'' + bearing springs k phi^T phi; bearing dampers c phi^T phi.
Torsion is lumped (see :func:`models.derived.torsion_springs`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from models.derived import (
    gear_mass,
    mesh_damping,
    mesh_stiffness_model,
    torsion_springs,
    torsional_dofs,
    torsional_inertias,
)
from models.description import Gearbox
from models.geometry import (
    fundamental_hz,
    mesh_geometry,
    mesh_orders,
    shaft_speed_ratios,
)
from models.shaft_basis import (
    BASIS_KINDS,
    DEFAULT_BASIS,
    DEFAULT_MODES_PER_PLANE,
    ShaftBasis,
    make_shaft_basis,
)

__all__ = ["AMMModel", "build_amm", "ModalResult"]


@dataclass(frozen=True)
class ModalResult:
    """Undamped natural frequencies at mean mesh stiffness."""

    frequencies_hz: np.ndarray  # (m,) ascending, rigid-body modes left out
    mode_shapes: np.ndarray  # (n, m) mass-normalised
    rigid_body_modes: int


@dataclass(frozen=True)
class AMMModel:
    """Linear time-periodic AMM gearbox model (see the module docstring).

    Attributes
    ----------
    M, C, K0 : (n, n) arrays
        Mass (kg, kg m^2), damping including mesh damping (N s/m), and stiffness without the
        meshes (N/m).
    W : (n_mesh, n) array
        Mesh coupling vectors: u = W @ x (m) along each line of action.
    f : (n,) array
        Static load vector: motor torque (balancing, unless the motor is fixed) and load
        torque (N m).
    harmonics : (n_mesh,) int array
        Each mesh frequency as a multiple of the common fundamental ``fundamental_hz``.
    """

    gearbox: Gearbox
    dof_names: tuple[str, ...]
    M: np.ndarray
    C: np.ndarray
    K0: np.ndarray
    W: np.ndarray
    f: np.ndarray
    mesh_names: tuple[str, ...]
    mesh_models: tuple
    mesh_damping: np.ndarray
    harmonics: np.ndarray
    mesh_orders: np.ndarray  # mesh frequency / motor rotation frequency
    backlash_half: np.ndarray  # u_c per mesh (m)
    stiffness_ratio: np.ndarray  # lambda per mesh
    fix_motor: bool
    bases: dict = field(repr=False, compare=False)
    speed_rpm: float = 1710.0

    # ----------------------------------------------------------------- sizes and names
    @property
    def n(self) -> int:
        return len(self.dof_names)

    @property
    def fundamental_hz(self) -> float:
        """Common fundamental of the mesh frequencies (Hz) at ``speed_rpm``."""
        return fundamental_hz(self.gearbox, self.speed_rpm)

    @property
    def period(self) -> float:
        return 1.0 / self.fundamental_hz

    @property
    def mesh_frequencies_hz(self) -> np.ndarray:
        return self.harmonics * self.fundamental_hz

    def index(self, name: str) -> int:
        return self.dof_names.index(name)

    # ----------------------------------------------------------------- stiffness
    def mesh_stiffness(self, phases) -> np.ndarray:
        """Mesh stiffnesses (N/m) at mesh phases (cycles): shape (..., n_mesh)."""
        phases = np.asarray(phases, float)
        return np.stack(
            [m.value(phases[..., i]) for i, m in enumerate(self.mesh_models)], axis=-1
        )

    def K_from_mesh(self, k) -> np.ndarray:
        """K0 + sum_i k_i w_i w_i^T for mesh stiffnesses k (n_mesh,)."""
        return self.K0 + (self.W.T * np.asarray(k, float)) @ self.W

    def phases(self, t) -> np.ndarray:
        """Mesh phases (cycles) at times t (s) at constant speed: (..., n_mesh)."""
        t = np.asarray(t, float)
        return t[..., None] * self.mesh_frequencies_hz

    def K(self, t) -> np.ndarray:
        """K(t) (n, n) at constant speed ``speed_rpm``; mesh phases are 0 at t = 0."""
        return self.K_from_mesh(self.mesh_stiffness(self.phases(t)))

    @property
    def K_mean(self) -> np.ndarray:
        return self.K_from_mesh([m.mean for m in self.mesh_models])

    def K_harmonics(self, n_harmonics: int | None = None) -> dict[int, np.ndarray]:
        """Fourier blocks of K(t) in the common fundamental: K(t) = sum_j K_j e^(i j w t).

        Mesh i contributes at multiples of its harmonic number h_i; harmonics up to
        ``n_harmonics`` of the fundamental (default: 4 mesh harmonics of the lowest mesh)
        are returned for j = -n..n (only nonzero blocks).
        """
        if n_harmonics is None:
            n_harmonics = 4 * int(self.harmonics.max())
        out: dict[int, np.ndarray] = {0: self.K0.astype(complex)}
        for i, (model, h) in enumerate(zip(self.mesh_models, self.harmonics, strict=True)):
            ww = np.outer(self.W[i], self.W[i])
            coef = model.coefficients(n_harmonics // h)
            for m, c in enumerate(coef):
                if c == 0:
                    continue
                j = int(m * h)
                pairs = [(j, c)] if m == 0 else [(j, c), (-j, np.conj(c))]
                for j, cj in pairs:
                    out[j] = out.get(j, 0) + cj * ww
        return {j: out[j] for j in sorted(out)}

    def to_periodic_system(self, n_harmonics: int | None = None):
        """A :class:`floquet.PeriodicSystem` in the common fundamental."""
        from floquet import PeriodicSystem

        return PeriodicSystem.from_harmonics(self.M, self.C, self.K_harmonics(n_harmonics),
                                             self.period)

    # ----------------------------------------------------------------- analyses
    def natural_frequencies(self, rigid_tol: float = 1e-6) -> ModalResult:
        """Undamped natural frequencies (Hz) at mean mesh stiffness; rigid-body modes
        (the free drive train's rotation: |f| < ``rigid_tol`` times the highest
        frequency) counted and left out."""
        lam, vec = scipy.linalg.eigh(self.K_mean, self.M)
        f = np.sqrt(np.abs(lam)) * np.sign(lam) / (2 * np.pi)
        rigid = np.abs(f) < rigid_tol * np.abs(f).max()
        return ModalResult(f[~rigid], vec[:, ~rigid], int(rigid.sum()))

    def static_deflection(self, phase=None) -> np.ndarray:
        """Static deflection x (n,) under the load vector at mesh phases ``phase``
        (default: mean stiffness).  The free drive train's rotation is fixed by holding
        the motor angle at zero (it carries no elastic energy)."""
        k = (
            [m.mean for m in self.mesh_models]
            if phase is None
            else self.mesh_stiffness(np.asarray(phase, float))
        )
        K = self.K_from_mesh(k)
        keep = np.arange(self.n)
        if not self.fix_motor:
            keep = keep[keep != self.index("theta.motor")]
        x = np.zeros(self.n)
        x[keep] = np.linalg.solve(K[np.ix_(keep, keep)], self.f[keep])
        return x

    # ----------------------------------------------------------------- output rows
    def gear_translation_rows(self, gear: str) -> np.ndarray:
        """(2, n): rows giving the (y, z) translation (m) of a gear centre."""
        g = self.gearbox.gear(gear)
        return self._point_rows(g.shaft, g.position)

    def _point_rows(self, shaft: str, x: float, d: int = 0) -> np.ndarray:
        rows = np.zeros((2, self.n))
        basis: ShaftBasis = self.bases[shaft]
        phi = basis.evaluate(np.array([x]), d)[0]
        for p, plane in enumerate("yz"):
            idx = [self.index(f"{shaft}.{plane}.{k}") for k in range(basis.n_functions)]
            rows[p, idx] = phi
        return rows

    def bearing_force_rows(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Rows (2, n) for displacement and velocity giving the (y, z) force (N) that
        bearing ``i`` transmits to the housing: F = K_b rows @ x + C_b rows @ v."""
        b = self.gearbox.bearings[i]
        r = self._point_rows(b.shaft, b.position)
        return (
            np.diag([b.stiffness_y, b.stiffness_z]) @ r,
            np.diag([b.damping_y, b.damping_z]) @ r,
        )


def build_amm(
    gb: Gearbox,
    modes_per_plane: int = DEFAULT_MODES_PER_PLANE,
    basis: str = DEFAULT_BASIS,
    fix_motor: bool = False,
    speed_rpm: float | None = None,
    lump_shaft_inertia: bool = True,
) -> AMMModel:
    """Assemble the AMM model of a gearbox description.

    Parameters
    ----------
    gb : Gearbox
    modes_per_plane : int
        Ritz functions per shaft and bending plane before enrichment (``modes``: two
        rigid-body + elastic free-free modes; ``elastic``: elastic modes only).
    basis : {"modes", "elastic", "enriched"}
        See :mod:`models.shaft_basis`.
    fix_motor : bool
        Remove the motor angle (prescribed motor speed) instead of keeping the free drive
        train with its zero (rigid-body) frequency.
    speed_rpm : float, optional
        Motor speed for the fundamental; default the description's operating speed.
    """
    if basis not in BASIS_KINDS:
        raise ValueError(f"basis = {basis!r}: expected one of {', '.join(BASIS_KINDS)}")
    tors = torsional_dofs(gb)
    names = [f"theta.{t}" for t in tors]
    bases = {}
    for s in gb.shafts:
        pts = [g.position for g in gb.gears if g.shaft == s.name]
        pts += [b.position for b in gb.bearings if b.shaft == s.name]
        bases[s.name] = make_shaft_basis(s.length, modes_per_plane, basis, pts)
        for plane in "yz":
            names += [f"{s.name}.{plane}.{k}" for k in range(bases[s.name].n_functions)]
    n = len(names)
    idx = {nm: i for i, nm in enumerate(names)}
    M = np.zeros((n, n))
    C = np.zeros((n, n))
    K = np.zeros((n, n))

    # torsion (Eq. 1)
    inertia = torsional_inertias(gb, lump_shaft_inertia)
    for t in tors:
        M[idx[f"theta.{t}"], idx[f"theta.{t}"]] = inertia[t]
    for sp in torsion_springs(gb):
        a, b = idx[f"theta.{sp.a}"], idx[f"theta.{sp.b}"]
        for mat, val in ((K, sp.stiffness), (C, sp.damping)):
            mat[a, a] += val
            mat[b, b] += val
            mat[a, b] -= val
            mat[b, a] -= val

    # bending (Eqs. 4-5)
    for s in gb.shafts:
        B = bases[s.name]
        x, w = B.quadrature()
        phi, dphi, ddphi = (B.evaluate(x, d) for d in range(3))
        rho_a = s.density * s.area
        rho_i = s.density * s.second_moment
        ei = s.youngs_modulus * s.second_moment
        Ms = rho_a * phi.T @ (w[:, None] * phi) + rho_i * dphi.T @ (w[:, None] * dphi)
        Ks = ei * ddphi.T @ (w[:, None] * ddphi)
        for g in gb.gears:
            if g.shaft != s.name:
                continue
            gm = gear_mass(gb, g.name)
            p0 = B.evaluate(np.array([g.position]), 0)[0]
            p1 = B.evaluate(np.array([g.position]), 1)[0]
            Ms = Ms + gm.mass * np.outer(p0, p0) + gm.diametral_inertia * np.outer(p1, p1)
        for plane in "yz":
            Kp, Cp = Ks.copy(), np.zeros_like(Ks)
            for b in gb.bearings:
                if b.shaft != s.name:
                    continue
                p0 = B.evaluate(np.array([b.position]), 0)[0]
                kb = b.stiffness_y if plane == "y" else b.stiffness_z
                cb = b.damping_y if plane == "y" else b.damping_z
                Kp += kb * np.outer(p0, p0)
                Cp += cb * np.outer(p0, p0)
            sl = [idx[f"{s.name}.{plane}.{k}"] for k in range(B.n_functions)]
            M[np.ix_(sl, sl)] += Ms
            K[np.ix_(sl, sl)] += Kp
            C[np.ix_(sl, sl)] += Cp

    # meshes (Eqs. 6-9, 12)
    geos = mesh_geometry(gb)
    W = np.zeros((len(geos), n))
    for i, geo in enumerate(geos):
        W[i, idx[f"theta.{geo.driver}"]] += geo.base_radius_driver
        W[i, idx[f"theta.{geo.driven}"]] -= geo.base_radius_driven
        for gear, shaft, sign in ((geo.driver, geo.driver_shaft, 1.0),
                                  (geo.driven, geo.driven_shaft, -1.0)):
            B = bases[shaft]
            p0 = B.evaluate(np.array([gb.gear(gear).position]), 0)[0]
            for plane, lc in zip("yz", geo.line_of_action, strict=True):
                sl = [idx[f"{shaft}.{plane}.{k}"] for k in range(B.n_functions)]
                W[i, sl] += sign * lc * p0
    cm = np.array([mesh_damping(gb, i) for i in range(len(geos))])
    C = C + (W.T * cm) @ W

    # loads: load torque resists the rotation; the motor torque balances it (power)
    f = np.zeros(n)
    ratio = shaft_speed_ratios(gb)
    f[idx["theta.load"]] = -gb.load.torque
    f[idx["theta.motor"]] = gb.load.torque * float(ratio[gb.load.shaft])

    if fix_motor:
        keep = [i for i in range(n) if names[i] != "theta.motor"]
        M, C, K = (A[np.ix_(keep, keep)] for A in (M, C, K))
        W, f = W[:, keep], f[keep]
        names = [names[i] for i in keep]

    orders = mesh_orders(gb)
    return AMMModel(
        gearbox=gb,
        dof_names=tuple(names),
        M=M,
        C=C,
        K0=K,
        W=W,
        f=f,
        mesh_names=tuple(g.name for g in geos),
        mesh_models=tuple(mesh_stiffness_model(gb, i) for i in range(len(geos))),
        mesh_damping=cm,
        harmonics=np.array([g.harmonic for g in geos]),
        mesh_orders=np.array([float(orders[g.name]) for g in geos]),
        backlash_half=np.array([m.backlash / 2 for m in gb.meshes]),
        stiffness_ratio=np.array([m.stiffness_ratio for m in gb.meshes]),
        fix_motor=fix_motor,
        bases=bases,
        speed_rpm=gb.operating.speed_rpm if speed_rpm is None else speed_rpm,
    )
