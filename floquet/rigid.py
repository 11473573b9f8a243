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

from .system import PeriodicSystem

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


def split_rigid_body(system: PeriodicSystem, rtol: float = 1e-10) -> RigidBodySplit:
    """Find the common null space of all K (and C) coefficients and project it out.

    Parameters
    ----------
    system : PeriodicSystem
    rtol : float
        Singular values below ``rtol * largest`` count as zero.

    Returns
    -------
    RigidBodySplit
    """
    n = system.n
    Ks = _coefficient_stack(system, "K", -1)
    Cs = _coefficient_stack(system, "C", -1)
    S = np.vstack(Ks + Cs)
    scale = np.abs(S).max()
    if scale == 0.0:
        R = np.eye(n)
    else:
        _, sv, Vh = np.linalg.svd(S)
        sv = np.concatenate([sv, np.zeros(n - sv.size)]) if sv.size < n else sv
        R = Vh[sv <= rtol * sv[0]].T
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
