"""Sample the linearization of an Exudyn system over one period.

:func:`from_exudyn` turns any assembled Exudyn ``MainSystem`` whose stiffness (and possibly
damping) varies periodically in time into a :class:`floquet.PeriodicSystem`.  Exudyn evaluates
user functions during a linearization at the time
``simulationSettings.staticSolver.loadStepStart`` (not ``timeIntegration.startTime``), so each
phase ``t_k = t0 + k * period / n_samples`` is sampled by setting that value and calling
``mbs.ComputeLinearizedSystem``.  The linearization is taken at the system's initial state
(for the gearbox models: the nominal rigid rotation, vibration coordinates zero).

Exudyn is imported lazily: importing :mod:`floquet` never needs Exudyn.

``ComputeLinearizedSystem`` ignores algebraic constraints, so a coordinate held by a
``CoordinateConstraint`` to ground (a motor at prescribed speed, a clamped support) would
appear as a *free* coordinate.  Such coordinates are detected and dropped by default
(``drop_constrained=True``); other coordinates can be kept or dropped by index.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from floquet.system import PeriodicSystem

__all__ = ["from_exudyn", "sample_exudyn", "constrained_coordinates", "ExudynSamples"]


@dataclass
class ExudynSamples:
    """Linearized matrices of an Exudyn system sampled over one period.

    Attributes
    ----------
    times : ndarray, shape (n_samples,)
        Evaluation times t_k in s.
    M : ndarray, shape (n, n)
        Mass matrix (kg, kg m^2) of the kept coordinates.
    K_samples : ndarray, shape (n_samples, n, n)
        Stiffness matrices at ``times``.
    C_samples : ndarray, shape (n_samples, n, n)
        Damping matrices at ``times``.
    coordinates : ndarray of int, shape (n,)
        Global ODE2 coordinate indices kept, in the order of the matrices.
    dropped : ndarray of int
        Global ODE2 coordinate indices left out.
    period : float
        Period in s.
    """

    times: np.ndarray
    M: np.ndarray
    K_samples: np.ndarray
    C_samples: np.ndarray
    coordinates: np.ndarray
    dropped: np.ndarray
    period: float
    info: dict = field(default_factory=dict)

    @property
    def damping_is_periodic(self) -> bool:
        """True if the damping matrix changes noticeably over the period."""
        return _varies(self.C_samples)

    @property
    def C(self) -> np.ndarray:  # noqa: N802
        """Mean damping matrix, shape (n, n)."""
        return self.C_samples.mean(axis=0)


def _varies(samples: np.ndarray, rtol: float = 1e-10) -> bool:
    scale = float(np.max(np.abs(samples))) if samples.size else 0.0
    if scale == 0.0:
        return False
    return bool(np.max(np.abs(samples - samples[0])) > rtol * scale)


_COORDINATE_CONSTRAINT_TYPES = ("ConnectorCoordinate", "CoordinateConstraint")


def constrained_coordinates(mbs) -> list[int]:
    """Global ODE2 indices of coordinates fixed to ground by ``CoordinateConstraint``.

    A ``CoordinateConstraint`` whose one marker is a ``MarkerNodeCoordinate`` on a ground node
    (``NodePointGround``) prescribes the coordinate of its other marker (constant or through an
    ``offsetUserFunction``); for a linearization in the constraint's nullspace that coordinate is
    removed.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        Assembled system.

    Returns
    -------
    list of int
        Sorted global ODE2 coordinate indices.
    """
    fixed = set()
    n_obj = mbs.systemData.NumberOfObjects()
    for i in range(n_obj):
        obj = mbs.GetObject(i)
        if obj.get("objectType") not in _COORDINATE_CONSTRAINT_TYPES:
            continue
        if not obj.get("activeConnector", True):
            continue
        markers = [mbs.GetMarker(int(m)) for m in obj["markerNumbers"]]
        if any(m.get("markerType") != "NodeCoordinate" for m in markers):
            continue
        ground = [_is_ground_node(mbs, int(m["nodeNumber"])) for m in markers]
        if ground[0] == ground[1]:
            continue
        if ground[0] and float(obj.get("factor1", 1.0)) == 0.0:
            continue
        free = markers[1] if ground[0] else markers[0]
        node = int(free["nodeNumber"])
        idx = _node_ode2_index(mbs, node)
        if idx is None:
            continue
        fixed.add(idx + int(free["coordinate"]))
    return sorted(fixed)


def _is_ground_node(mbs, node: int) -> bool:
    node_type = str(mbs.GetNode(node).get("nodeType", ""))
    return "Ground" in node_type


def _node_ode2_index(mbs, node: int) -> int | None:
    try:
        return int(mbs.GetNodeODE2Index(node))
    except (RuntimeError, ValueError, TypeError):
        return None


def sample_exudyn(
    mbs,
    period: float,
    n_samples: int = 64,
    coordinates=None,
    exclude=None,
    drop_constrained: bool = True,
    simulation_settings=None,
    start_time: float = 0.0,
) -> ExudynSamples:
    """Sample ``mbs.ComputeLinearizedSystem`` at ``t_k = start_time + k * period / n_samples``.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system; assembled here if needed.
    period : float
        Period of the stiffness variation in s, > 0.
    n_samples : int, optional
        Number of equally spaced phases over one period (>= 1).  Harmonics up to
        ``n_samples // 2 - 1`` of K(t) are resolved without aliasing.
    coordinates : sequence of int, optional
        Global ODE2 coordinate indices to keep (in this order).  Default: all.
    exclude : sequence of int, optional
        Global ODE2 coordinate indices to drop (applied after ``coordinates``).
    drop_constrained : bool, optional
        Drop coordinates fixed to ground by ``CoordinateConstraint``
        (see :func:`constrained_coordinates`).  Default True.
    simulation_settings : exudyn.SimulationSettings, optional
        Settings for the Jacobian computation (numerical differentiation of user functions);
        ``staticSolver.loadStepStart`` is set per sample and restored afterwards.
    start_time : float, optional
        Time t_0 of the first sample in s.

    Returns
    -------
    ExudynSamples
    """
    import exudyn as exu

    period = float(period)
    if not np.isfinite(period) or period <= 0.0:
        raise ValueError(f"period must be a positive finite number, got {period!r}")
    n_samples = int(n_samples)
    if n_samples < 1:
        raise ValueError(f"n_samples must be >= 1, got {n_samples}")
    if not mbs.systemIsConsistent:
        mbs.Assemble()
    sim = simulation_settings if simulation_settings is not None else exu.SimulationSettings()

    n_total = int(mbs.systemData.ODE2Size())
    keep = np.arange(n_total) if coordinates is None else np.asarray(coordinates, dtype=int)
    if keep.ndim != 1 or (keep.size and (keep.min() < 0 or keep.max() >= n_total)):
        raise ValueError(f"coordinates must be indices in [0, {n_total}), got {keep!r}")
    drop = set() if exclude is None else {int(i) for i in np.atleast_1d(exclude)}
    if drop_constrained:
        drop |= set(constrained_coordinates(mbs))
    keep = np.array([i for i in keep if int(i) not in drop], dtype=int)
    if keep.size == 0:
        raise ValueError("no coordinates left after applying coordinates/exclude")
    dropped = np.array(sorted(set(range(n_total)) - set(keep.tolist())), dtype=int)

    times = start_time + period * np.arange(n_samples) / n_samples
    ix = np.ix_(keep, keep)
    K_s = np.empty((n_samples, keep.size, keep.size))
    C_s = np.empty_like(K_s)
    M = None
    old_start = sim.staticSolver.loadStepStart
    try:
        for k, t in enumerate(times):
            sim.staticSolver.loadStepStart = float(t)
            Mk, Kk, Dk = (np.asarray(a, dtype=float) for a in mbs.ComputeLinearizedSystem(sim)[:3])
            if M is None:
                M = Mk[ix]
            K_s[k] = Kk[ix]
            C_s[k] = Dk[ix]
    finally:
        sim.staticSolver.loadStepStart = old_start
    if not (np.all(np.isfinite(K_s)) and np.all(np.isfinite(C_s)) and np.all(np.isfinite(M))):
        raise FloatingPointError("ComputeLinearizedSystem returned non-finite entries")
    return ExudynSamples(times=times, M=M, K_samples=K_s, C_samples=C_s, coordinates=keep,
                         dropped=dropped, period=period, info={"n_total": n_total})


def from_exudyn(
    mbs,
    period: float,
    n_samples: int = 64,
    coordinates=None,
    exclude=None,
    drop_constrained: bool = True,
    simulation_settings=None,
    start_time: float = 0.0,
    return_samples: bool = False,
):
    """Periodic linear system ``M x'' + C(t) x' + K(t) x = 0`` sampled from an Exudyn system.

    Samples ``mbs.ComputeLinearizedSystem`` at ``t_k = start_time + k * period / n_samples``
    (see :func:`sample_exudyn` for the parameters) and returns
    ``PeriodicSystem.from_samples(M, C, K_samples, period)``.  If the damping varies over the
    period (mesh damping) the damping samples are passed instead of a constant ``C``.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system (its initial state is the linearization point).
    period : float
        Period in s.
    n_samples : int, optional
        Samples per period, default 64.
    coordinates, exclude : sequence of int, optional
        Global ODE2 coordinate indices to keep / to drop.
    drop_constrained : bool, optional
        Drop coordinates fixed to ground by ``CoordinateConstraint`` (default True).
    simulation_settings : exudyn.SimulationSettings, optional
        Settings for the linearization.
    start_time : float, optional
        Time of the first sample in s; phase 0 of the returned system is this time.
    return_samples : bool, optional
        Also return the :class:`ExudynSamples` (coordinate indices, sampled matrices).

    Returns
    -------
    PeriodicSystem or (PeriodicSystem, ExudynSamples)
    """
    s = sample_exudyn(mbs, period, n_samples=n_samples, coordinates=coordinates,
                      exclude=exclude, drop_constrained=drop_constrained,
                      simulation_settings=simulation_settings, start_time=start_time)
    C = s.C_samples if s.damping_is_periodic else s.C
    system = PeriodicSystem.from_samples(s.M, C, s.K_samples, s.period)
    return (system, s) if return_samples else system
