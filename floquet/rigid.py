"""Rigid-body (zero-exponent) modes of a periodic system and their deflation.

A free drive train has a rigid rotation ``r`` with ``K(t) r = 0`` for all ``t``; with
``C(t) r = 0`` too, ``x = r (a + b t)`` solves the free equations: a Jordan pair of zero
exponents.  In the Hill matrix and the monodromy this defective eigenvalue is ill-conditioned
(eigenvalues ``~ sqrt(eps)``), so it is removed exactly: for symmetric K and C with the common
null space ``R`` the coordinates split as ``x = R q + E z`` with ``E^T M R = 0`` and the elastic
part ``z`` obeys the projected system (``E^T M E``, ``E^T C E``, ``E^T K E``) alone.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from floquet.system import PeriodicSystem

__all__ = ["RigidBodySplit", "split_rigid_body"]


@dataclass(frozen=True, eq=False)
class RigidBodySplit:
    """Result of :func:`split_rigid_body`.

    Attributes
    ----------
    system : PeriodicSystem
        The elastic (projected) system with ``n - r`` DOF (the input when ``r == 0``).
    R : ndarray, shape (n, r)
        Rigid-body vectors (M-orthonormal).
    E : ndarray, shape (n, n - r)
        Elastic basis, ``E^T M R = 0``.
    count : int
        ``r``.
    note : str
        Why no deflation was done, when a null space was found but could not be removed.
    """

    system: PeriodicSystem
    R: np.ndarray
    E: np.ndarray
    count: int
    note: str = ""


def _coefficient_stack(system: PeriodicSystem, which: str, H: int) -> list[np.ndarray]:
    if system.is_piecewise:
        return [np.asarray(getattr(p, which), dtype=float) for p in system.pieces]
    harm = system.K_harmonics if which == "K" else system.C_harmonics
    out = []
    for j, v in harm.items():
        if abs(j) <= H or H < 0:
            out.append(v.real)
            out.append(v.imag)
    return out


def _structural_null(system: PeriodicSystem, V: np.ndarray, mats: list[np.ndarray],
                     refs: list[np.ndarray], struct_tol: float,
                     noise_rtol: float = 1e-10, size_floor: float = 1e-8) -> np.ndarray:
    """The part of ``span(V)`` annihilated by every matrix in ``mats`` row by row.

    Each row ``i`` of ``A V c`` is divided by ``(|A| w)_i``, ``w_j = ||V[j, :]||``: the size
    the row would have without cancellation.  An exact null vector leaves round-off
    (``~ n eps``) in every row, whatever the units and magnitudes of the rows (a 1e-3 N m/rad
    coupling next to 1e14 N/m bearings); a soft elastic mode leaves O(1) in the rows of its
    soft springs.  Returns the combinations ``V c`` with scaled residual below ``struct_tol``.

    ``w`` is floored at ``size_floor`` times its largest entry.  The candidates ``V`` come
    from a singular-value decomposition whose null vectors are accurate only to about
    ``eps ||S|| / gap`` (1e-13 of the largest entry on the sampled beam model, where the
    gap to the softest elastic mode is 3e-7): a DOF that the rigid motion leaves at rest
    carries that round-off, and a row that touches only such DOFs (a bearing's damping
    between two translations) would be divided by its own round-off, a ratio set by the
    BLAS kernel (measured 3e-5 to 8e-5 per row, enough to flip the verdict).  With the floor
    such a row's ratio is at most (round-off / floor), ~1e-5, whatever the kernel; a soft
    elastic mode still leaves O(1) in its soft springs' rows, whose DOFs move by far more
    than the floor.
    """
    w = np.linalg.norm(V, axis=1)
    w = np.maximum(w, size_floor * w.max(initial=0.0))
    rows = []
    # plus noise_rtol of the largest size of that row among the coefficients of the same
    # kind (``ref``): a row, or a whole coefficient (the imaginary part of a sampled
    # harmonic), that is only the noise of a sampled linearization (FFT, finite
    # differences) must not veto an exact null vector
    for A, ref in zip(mats, refs, strict=True):
        d = np.abs(A) @ w + noise_rtol * ref * w.max()
        live = d > 0
        if live.any():
            rows.append((A[live] @ V) / d[live, None])
    if not rows:
        return V
    B = np.vstack(rows)
    # full V only when B is wide (the U factor of a tall B would be huge and unused)
    _, sv, Vh = np.linalg.svd(B, full_matrices=B.shape[0] < B.shape[1])
    sv = np.concatenate([sv, np.zeros(V.shape[1] - sv.size)]) if sv.size < V.shape[1] else sv
    return V @ Vh[sv <= struct_tol].T


def split_rigid_body(system: PeriodicSystem, rtol: float = 1e-8,
                     struct_tol: float = 1e-4) -> RigidBodySplit:
    """Find the common null space of all K (and C) coefficients and project it out.

    Two steps, so that mixed units and magnitudes cannot turn a soft elastic mode into a
    rigid-body mode:

    1. candidates: the near-null space of the mass-normalized coefficients
       ``L^-1 K_j L^-T``, ``L^-1 C_j L^-T`` (``M = L L^T``, all in 1/s^2 or 1/s), singular
       values below ``rtol`` times the largest;
    2. the structural test: of that space, only the vectors that every coefficient matrix
       annihilates row by row (residual of each row below ``struct_tol`` times the row's
       size without cancellation, see :func:`_structural_null`).  An exact rigid-body motion
       (the free drive train's rotation) passes at round-off; the mode of a 1e-3 N m/rad
       coupling next to 1e14 N/m bearings (0.1 Hz, 1e-16 of the largest eigenvalue, below
       the round-off of any global eigen-solve) fails in the coupling's rows by O(1).

    Parameters
    ----------
    system : PeriodicSystem
    rtol : float
        Candidate threshold of step 1 (relative singular value).
    struct_tol : float
        Row-relative residual of step 2.

    Returns
    -------
    RigidBodySplit
    """
    n = system.n
    Ks = _coefficient_stack(system, "K", -1)
    Cs = _coefficient_stack(system, "C", -1)
    Ks_nz = [a for a in Ks if np.any(a)]
    Cs_nz = [a for a in Cs if np.any(a)]
    mats = Ks_nz + Cs_nz

    def row_ref(group):
        return np.max([np.abs(a).sum(axis=1) for a in group], axis=0) if group else None

    refs = [row_ref(Ks_nz)] * len(Ks_nz) + [row_ref(Cs_nz)] * len(Cs_nz)
    scale = max((float(np.abs(a).max()) for a in mats), default=0.0)
    if scale == 0.0:
        R = np.eye(n)
    else:
        L = np.linalg.cholesky(system.M)
        Li = sla.solve_triangular(L, np.eye(n), lower=True)
        S = np.vstack([Li @ a @ Li.T for a in mats])
        _, sv, Vh = np.linalg.svd(S, full_matrices=S.shape[0] < n)  # U unused
        sv = np.concatenate([sv, np.zeros(n - sv.size)]) if sv.size < n else sv
        Z = Vh[sv <= rtol * sv[0]].T  # mass-normalized coordinates z = L^T x
        R = Li.T @ Z
        if R.shape[1]:
            R = _structural_null(system, R, mats, refs, struct_tol)
    r = R.shape[1]
    empty = np.zeros((n, 0))
    if r == 0:
        return RigidBodySplit(system, empty, np.eye(n), 0)
    sym = all(np.allclose(a, a.T, rtol=1e-9, atol=1e-12 * scale) for a in Ks + Cs)
    if not sym or r == n:
        why = "non-symmetric K or C" if not sym else "no elastic DOF"
        note = f"{r} zero-stiffness direction(s) found but not deflated ({why})"
        return RigidBodySplit(system, R, np.eye(n), 0, note)
    M = system.M
    # M-orthonormal rigid vectors and an M-orthogonal elastic complement
    Lr = np.linalg.cholesky(R.T @ M @ R)
    R = R @ np.linalg.inv(Lr).T
    E = sla.null_space(R.T @ M)
    E = E / np.sqrt(np.einsum("ij,ik,kj->j", E, M, E))
    return RigidBodySplit(system.project(E), R, E, r)
