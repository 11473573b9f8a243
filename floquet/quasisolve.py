"""A matrix-free solve of the d-frequency harmonic balance for dense (modal) blocks.

The equations are those of :func:`floquet.quasiforced.quasi_forced_response`: for every
lattice vector ``k``

    sum_q [K_q + i (k - q).omega C_q] X_{k-q} - (k.omega)^2 M X_k = F_k.

Here the operator is never assembled: with the coefficients' harmonics ``q`` few (a
sinusoidal mesh law: ``0`` and ``+-e_a``), its product with the lattice's unknowns ``X`` (L, n)
is a handful of dense products ``X[shift(q)] @ K_q^T``; GMRES runs on it, preconditioned by
the inverses of the diagonal blocks (the mean system at each line frequency, inverted in
one batched call).  For a modal model (dense blocks of some tens of DOF) this is one to two
orders of magnitude faster than assembling the sparse matrix and solving block by block,
and gives the same coefficients (tested against :func:`quasi_forced_response` to round-off).

No rigid-body split: the mean system must be regular at every line frequency (a held motor
or supports; else ``ValueError``).  No truncation check: the caller compares two lattices.
"""

from __future__ import annotations

import time

import numpy as np
import scipy.sparse.linalg as spla

from floquet.quasiforced import QuasiForcedResponse
from floquet.quasiperiodic import QuasiPeriodicSystem, quasi_lattice

__all__ = ["quasi_forced_lattice"]


def _shifts(nodes: np.ndarray, harmonics) -> dict:
    """For each harmonic ``q``: (rows i, cols j) with ``nodes[j] = nodes[i] - q``."""
    index = {tuple(k): i for i, k in enumerate(nodes)}
    out = {}
    for q in harmonics:
        rows, cols = [], []
        for i, k in enumerate(nodes):
            j = index.get(tuple(k - np.asarray(q)))
            if j is not None:
                rows.append(i)
                cols.append(j)
        out[q] = (np.array(rows, int), np.array(cols, int))
    return out


def quasi_forced_lattice(system: QuasiPeriodicSystem, forcing: dict, harmonics, *,
                         lattice: str = "total", rtol: float = 1e-12,
                         maxiter: int = 400, start=None) -> QuasiForcedResponse:
    """Coefficients ``X_k`` of the quasi-periodic steady state on one lattice.

    Parameters
    ----------
    system : QuasiPeriodicSystem
        n DOF, d base frequencies (rad/s).
    forcing : dict {tuple of d int: array_like (n,)}
        Force harmonics ``F_k`` (N); the conjugates are completed.
    harmonics : int or sequence of d int
        Lattice truncation (:func:`floquet.quasiperiodic.quasi_lattice`).
    lattice : {"total", "box"}
    rtol : float
        GMRES relative residual asked.
    maxiter : int
        GMRES iterations at most (restart 60).
    start : QuasiForcedResponse, optional
        A solution on another lattice (e.g. ``H - 1``) as GMRES's initial guess (its lines
        where the lattices share them, zero elsewhere).

    Returns
    -------
    QuasiForcedResponse
        ``change`` NaN (not checked); ``success`` True when GMRES reached ``rtol``.

    Raises
    ------
    ValueError
        A singular diagonal block (a rigid-body mode), bad forcing.
    """
    t0 = time.perf_counter()
    d, n = system.d, system.n
    H = [int(harmonics)] * d if np.ndim(harmonics) == 0 else [int(h) for h in harmonics]
    nodes = quasi_lattice(H, lattice)
    L = nodes.shape[0]
    w = nodes @ system.omega
    M, C0, K0 = system.mean()
    z = (0,) * d
    D = (K0[None] + 1j * w[:, None, None] * C0[None] - (w ** 2)[:, None, None] * M[None])
    try:
        Dinv = np.linalg.inv(D)
    except np.linalg.LinAlgError:
        raise ValueError("system: a singular mean system at a line frequency (a rigid-body "
                         "mode?); expected a regular one") from None
    if not np.isfinite(Dinv).all() or np.linalg.cond(D[0]) > 1e14:
        raise ValueError("system: a singular mean system at a line frequency (a rigid-body "
                         "mode?); expected a regular one")
    harm = sorted((set(system.K_harmonics) | set(system.C_harmonics)) - {z})
    sh = _shifts(nodes, harm)
    zero = np.zeros((n, n), complex)
    Kq = {q: system.K_harmonics.get(q, zero) for q in harm}
    Cq = {q: system.C_harmonics.get(q, zero) for q in harm}
    b = np.zeros((L, n), complex)
    index = {tuple(k): i for i, k in enumerate(nodes)}
    for k, v in forcing.items():
        t = tuple(int(a) for a in np.atleast_1d(k))
        vv = np.asarray(v, complex).reshape(n)
        if t in index:
            b[index[t]] += vv
        neg = tuple(-a for a in t)
        if any(t) and neg not in forcing and neg in index:
            b[index[neg]] += vv.conj()

    def matvec(x):
        X = x.reshape(L, n)
        Y = np.matmul(D, X[:, :, None])[:, :, 0]
        for q in harm:
            i, j = sh[q]
            if i.size:
                Y[i] += X[j] @ Kq[q].T + (1j * w[j])[:, None] * (X[j] @ Cq[q].T)
        return Y.ravel()

    def prec(x):
        return np.matmul(Dinv, x.reshape(L, n)[:, :, None]).ravel()

    A = spla.LinearOperator((L * n, L * n), matvec=matvec, dtype=complex)
    P = spla.LinearOperator((L * n, L * n), matvec=prec, dtype=complex)
    x0 = None
    if start is not None:
        X0 = np.zeros((L, n), complex)
        for k, row in zip(np.asarray(start.nodes), np.asarray(start.X), strict=True):
            i = index.get(tuple(int(v) for v in k))
            if i is not None:
                X0[i] = row
        x0 = X0.ravel()
    x, info = spla.gmres(A, b.ravel(), x0=x0, M=P, rtol=rtol, atol=0.0, restart=60,
                         maxiter=maxiter)
    res = float(np.linalg.norm(matvec(x) - b.ravel()) / max(np.linalg.norm(b), 1e-300))
    ok = bool(info == 0 and res <= 10 * rtol)
    msg = (f"{d}-frequency harmonic balance, matrix-free GMRES on a {lattice}-degree "
           f"lattice, H = {H} ({L} lines x {n} DOF): residual {res:.1e}"
           f"{'' if ok else ' (NOT converged)'}; truncation not checked")
    return QuasiForcedResponse(
        method="d-frequency harmonic balance", success=ok, message=msg,
        frequencies=np.array(system.omega), nodes=nodes, X=x.reshape(L, n),
        line_frequencies=w, harmonics=H, lattice=lattice, lattice_size=int(L),
        change=np.nan, force_outside=np.nan, tol=np.nan, rigid_modes=0,
        seconds=time.perf_counter() - t0)
