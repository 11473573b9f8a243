"""Static states of an Exudyn gearbox: the linear static deflection with backlash
(:func:`static_initial_state`) and Exudyn's nonlinear static solution
(:func:`solve_static_state`), the usual start of a time integration.  Units: m, rad, N, s.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from models.exudyn.ancf import finite_rotation_slopes
from models.exudyn.builder import build_exudyn_gearbox, new_system
from models.exudyn.handle import ExudynGearbox
from models.exudyn.shafts import finite_rotation_parameters

__all__ = ["STATIC_RELATIVE_TOLERANCE_PER_ELEMENT", "solve_static_state",
           "static_initial_state"]


#: Newton's relative tolerance of :func:`solve_static_state` per beam element of a shaft.
#: The residual stalls after the first Newton step at a round-off floor of the beam
#: elements' internal forces (strains from node positions: ~eps E A x / l_e, growing with
#: the number of elements); measured on the loaded testbed, relative to the initial
#: residual (1.6e3): 3.6e-10, 1.3e-9, 2.9e-9, 0.7-1.2e-8 at 8, 16, 32, 64 elements per
#: shaft, where a fixed 1e-10 fails from 16 elements.  1e-9 per element stays 5-22x above
#: the floor; the residual it accepts (<= 1e-4 N at 64 elements) moves the equilibrium by
#: less than 1e-11 m through the bearings and meshes (>= 1e7 N/m).
STATIC_RELATIVE_TOLERANCE_PER_ELEMENT = 1e-9


def _static_relative_tolerance(handle: ExudynGearbox) -> float:
    """Newton's relative tolerance of the static solve: 1e-10, or for beam shafts
    :data:`STATIC_RELATIVE_TOLERANCE_PER_ELEMENT` times the elements per shaft when larger
    (above the round-off floor)."""
    if handle.model != "beam":
        return 1e-10
    n = int(handle.info.get("build_options", {}).get("elements_per_shaft", 16))
    return max(1e-10, STATIC_RELATIVE_TOLERANCE_PER_ELEMENT * n)


def solve_static_state(handle: ExudynGearbox, time: float = 0.0,
                       absolute_tolerance: float = 1e-6,
                       relative_tolerance: float | None = None) -> np.ndarray:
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
    relative_tolerance : float, optional
        Newton's residual reduction from the initial residual (converged when either
        tolerance is met); default 1e-10, for beam shafts 1e-9 per element per shaft
        (:data:`STATIC_RELATIVE_TOLERANCE_PER_ELEMENT`: above the round-off floor).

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
    st.newton.relativeTolerance = float(relative_tolerance) if relative_tolerance \
        is not None else _static_relative_tolerance(handle)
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
    h2, K0, f = _linear_structure(handle)
    x = _active_set_solution(h2, K0, f, handle.mesh_laws, time, max_iter)
    q = _copy_node_coordinates(handle, h2, x)
    if handle.model == "ancf":
        q = finite_rotation_slopes(handle, q)  # slopes of exact rotations (wind-up)
    elif handle.model == "beam":
        q = finite_rotation_parameters(handle, q)  # tilts about the global axes (wind-up)
    return handle.consistent_coordinates(q)


def _linear_structure(handle: ExudynGearbox):
    """A healthy, linear copy of the handle's gearbox (mean mesh springs, motor angle held):
    its handle, the stiffness without meshes ``K0`` (n, n) and the load vector ``f`` (n,)."""
    opts = dict(handle.info.get("build_options", {}))
    SC, mbs = new_system()
    healthy = dataclasses.replace(handle.gearbox, faults=())
    h2 = build_exudyn_gearbox(mbs, healthy, shafts=handle.model, mesh_function="linear",
                              sensors=False, drive="speed", speed_rpm=handle.speed_rpm, **opts)
    mbs.Assemble()
    K = np.asarray(mbs.ComputeLinearizedSystem()[1])
    n = K.shape[0]
    W = h2.mesh_deflection_rows()
    K0 = K - W.T @ (np.array([law.k_mean for law in h2.mesh_laws])[:, None] * W)
    f = np.zeros(n)
    for i in range(mbs.systemData.NumberOfLoads()):
        ld = mbs.GetLoad(i)
        mk = mbs.GetMarker(int(ld["markerNumber"]))
        f[h2.coordinate(int(mk["nodeNumber"]), int(mk["coordinate"]))] += float(ld["load"])
    h2.info["system_container"] = SC
    return h2, K0, f


def _active_set_solution(h2: ExudynGearbox, K0, f, laws, time: float, max_iter: int):
    """The static coordinates (n,) of the copy ``h2`` with the mesh ``laws`` at ``time``:
    active-set iteration on the backlash branches (each branch linear)."""
    n = K0.shape[0]
    W = h2.mesh_deflection_rows()
    keep = np.setdiff1d(np.arange(n), h2.constrained_coordinates())
    k = np.array([law.k(time) for law in laws])
    uc = np.array([0.0 if law.linear else law.uc for law in laws])
    lam = np.array([law.lam for law in laws])
    e = np.array([law.e(time) for law in laws])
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
    return x


def _copy_node_coordinates(handle: ExudynGearbox, h2: ExudynGearbox, x) -> np.ndarray:
    """Coordinates ``x`` of the copy ``h2`` -> the handle's system, node by node (both built
    in the same order); the user's own items keep zeros."""
    q = np.zeros(int(handle.mbs.systemData.ODE2Size()))
    for n1, n2 in zip(handle.info["node_size"], h2.info["node_size"], strict=True):
        size = handle.info["node_size"][n1]
        i1, i2 = handle.coordinate(n1, 0), h2.coordinate(n2, 0)
        q[i1:i1 + size] = x[i2:i2 + size]
    return q
