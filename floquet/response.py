"""Response of a piecewise-constant periodic system by transition matrices (Eqs. 15-17).

On each piece ``A_i`` is constant, so the transition matrix over a sub-interval of length
``tau`` is ``expm(A_i tau)`` and the state is carried exactly from breakpoint to breakpoint
(the paper's modal decoupling ``S_i`` of Eqs. 15-16 is one way to evaluate the same
exponential; ``expm`` also covers non-proportional damping).  The forcing
``b(t) = [0, M^-1 f(t)]`` enters through the augmented-matrix exponential

    expm([[A, I, 0], [0, 0, I], [0, 0, 0]] tau) = [[e^{A tau}, G0, G1], ...],
    G0 = int_0^tau e^{A (tau - s)} ds,   G1 = int_0^tau e^{A (tau - s)} s ds,

so ``y(tau) = e^{A tau} y(0) + G0 b0 + G1 b1`` is exact for forcing ``b0 + b1 s`` that is
constant or linear on the sub-interval.  Constant and per-piece constant forcing are thus
exact; a callable ``f(t)`` is interpolated linearly between the output times and breakpoints.
The matrices are cached per (piece, length), so a uniform grid costs a few exponentials.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
from scipy.optimize import OptimizeResult

from floquet.errors import ShapeError
from floquet.system import PeriodicSystem, check_forcing

__all__ = ["ResponseResult", "floquet_response"]


class ResponseResult(OptimizeResult):
    """Response bunch: ``t`` (nt,), ``x`` and ``v`` (n, nt), ``y = [x; v]`` (2n, nt)."""


def _vector(a, name: str, n: int) -> np.ndarray:
    arr = np.asarray(a, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ShapeError(name, f"expected shape ({n},), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ShapeError(name, "contains NaN or inf")
    return arr


def floquet_response(system: PeriodicSystem, x0, v0, t, forcing=None) -> ResponseResult:
    """Response ``x(t), x'(t)`` of a piecewise-constant system from ``x(t[0]) = x0, x'(t[0]) = v0``.

    Parameters
    ----------
    system : PeriodicSystem
        Built with :meth:`PeriodicSystem.piecewise`; the stiffness phase is absolute time, so
        ``t[0]`` fixes where in the period the motion starts.
    x0, v0 : array_like, shape (n,)
        Initial displacements and velocities (scalars broadcast).
    t : array_like, shape (nt,)
        Increasing output times (s), typically a uniform grid; ``t[0]`` is the initial time.
    forcing : None, array (n,), array (m, n) or callable, optional
        Constant force, one constant force per piece, or ``f(t) -> (n,)`` (linear interpolation
        between output times and breakpoints).  Defaults to ``system.forcing``.

    Returns
    -------
    ResponseResult
        ``t``, ``x`` (n, nt), ``v`` (n, nt), ``y`` (2n, nt), ``n_expm`` (exponentials
        computed).
    """
    if not isinstance(system, PeriodicSystem):
        raise TypeError("system: expected a PeriodicSystem")
    if not system.is_piecewise:
        raise ValueError("system: floquet_response needs a piecewise-constant system "
                         "(PeriodicSystem.piecewise)")
    n = system.n
    m = len(system.pieces)
    x0 = _vector(x0, "x0", n)
    v0 = _vector(v0, "v0", n)
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 1 or not np.all(np.isfinite(t)):
        raise ShapeError("t", f"expected a finite 1-D array of times, got shape {t.shape}")
    if t.size > 1 and np.any(np.diff(t) <= 0):
        raise ShapeError("t", "times must be strictly increasing")
    f = system.forcing if forcing is None else check_forcing(forcing, n, m)
    T = system.period
    tb = system.breakpoints
    Minv = np.linalg.inv(system.M)

    A = []
    for p in system.pieces:
        a = np.zeros((2 * n, 2 * n))
        a[:n, n:] = np.eye(n)
        a[n:, :n] = -Minv @ p.K
        a[n:, n:] = -Minv @ p.C
        A.append(a)

    def force(time, i):
        if f is None:
            return np.zeros(n)
        if callable(f):
            return np.asarray(f(time), dtype=float).reshape(n)
        return f if f.ndim == 1 else f[i]

    def b_of(time, i):
        out = np.zeros(2 * n)
        out[n:] = Minv @ force(time, i)
        return out

    cache: dict = {}
    q = 2 * n

    def transition(i, tau):
        key = (i, round(tau / T * 1e12))
        hit = cache.get(key)
        if hit is None:
            aug = np.zeros((3 * q, 3 * q))
            aug[:q, :q] = A[i] * tau
            aug[:q, q:2 * q] = np.eye(q) * tau
            aug[q:2 * q, 2 * q:] = np.eye(q) * tau
            E = sla.expm(aug)
            hit = (E[:q, :q], E[:q, q:2 * q], E[:q, 2 * q:])
            cache[key] = hit
        return hit

    # all breakpoints inside [t0, t_end]
    t0, t1 = t[0], t[-1]
    k0 = int(np.floor(t0 / T)) - 1
    k1 = int(np.ceil(t1 / T)) + 1
    bps = (np.arange(k0, k1 + 1)[:, None] * T + tb[None, :-1]).ravel()
    bps = bps[(bps > t0) & (bps < t1)]
    events = np.union1d(t, bps)
    # drop breakpoints closer than round-off to an output time (no zero-length steps)
    tol = 1e-13 * max(T, abs(t1))
    keep = np.concatenate([[True], np.diff(events) > tol])
    events = events[keep]

    y = np.concatenate([x0, v0])
    Y = np.empty((q, t.size))
    Y[:, 0] = y
    j = 1
    ends = tb[1:]
    for a, b in zip(events[:-1], events[1:], strict=True):
        tau = b - a
        phase = ((a + b) / 2) % T
        i = min(int(np.searchsorted(ends, phase, side="right")), m - 1)
        E, G0, G1 = transition(i, tau)
        ba = b_of(a, i)
        if callable(f):
            bb = b_of(b, i)
            y = E @ y + G0 @ ba + G1 @ ((bb - ba) / tau)
        else:
            y = E @ y + G0 @ ba
        if j < t.size and b >= t[j] - tol:
            Y[:, j] = y
            j += 1
    return ResponseResult(t=t, x=Y[:n], v=Y[n:], y=Y, n_expm=len(cache))
