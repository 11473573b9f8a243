"""Shift-invert of the Hill matrix through the mean system's modes (low-rank variation).

The Hill matrix of :mod:`floquet.hill` is ``blockdiag_j(A_0 - i j w I) + T(dA)``: the mean
state matrix on every harmonic block plus the block-Toeplitz coupling of the time-varying
parts ``dA_d`` (``d != 0``).  For a gearbox the variation is the mesh stiffness (and mesh
damping) along the lines of action: all ``dA_d = U S_d W^H`` share one column space ``U``
(``m x r1``) and one row space ``W`` (``m x r2``), ``r1, r2`` = number of meshes (twice that
with periodic mesh damping).  In the modal coordinates of ``A_0 = X Lambda X^-1`` the Hill
matrix is diagonal plus a rank ``(2H + 1) r`` update, so by the Woodbury identity

    (Hill - sigma)^-1 = D^-1 - D^-1 P T (I + G T)^-1 Q^H D^-1,
    D = blockdiag_j(Lambda - i j w - sigma),  P = I (x) X^-1 U,  Q = I (x) X^H W,
    G = Q^H D^-1 P  (block-diagonal, r2 x r1 per harmonic),

a shift costs one LU of the ``(2H + 1) r2`` capacitance matrix ``I + G T`` (instead of a sparse
LU of the whole banded matrix) and a shift-inverted product ``O(N r)``.  ARPACK
(:func:`scipy.sparse.linalg.eigs`) then finds the eigenvalues nearest each shift.  The
eigenvalues are those of the Hill matrix exactly (a similarity transform); the eigenvectors are
returned in the scaled state of :mod:`floquet.hill`.

Used by :func:`floquet.hill` (``method="sparse"``) when the variation is of low rank and the
mean system's modes are well conditioned (:func:`lowrank_parts` returns None otherwise; then
the general sparse LU route is taken).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse.linalg as spla

from floquet._linalg import range_bases

__all__ = ["LowRankParts", "lowrank_parts", "modal_apply", "rayleigh_eigs"]

#: Largest condition number of the mean system's eigenvector matrix ``X`` accepted.
MAX_COND = 1e8


@dataclass(frozen=True, eq=False)
class LowRankParts:
    """The mean system's modes and the low-rank factors of the variation.

    Attributes
    ----------
    H : int
    m : int
        State size per harmonic block.
    lam0 : complex ndarray, shape (m,)
        Eigenvalues of ``A_0``.
    X : complex ndarray, shape (m, m)
        Eigenvectors of ``A_0`` (columns).
    P : complex ndarray, shape (m, r1)
        ``X^-1 U``.
    Q : complex ndarray, shape (m, r2)
        ``X^H W``.
    T : complex ndarray, shape ((2H + 1) r1, (2H + 1) r2)
        Block-Toeplitz ``T[j, k] = S_{j-k}``.
    rank : tuple of int
        ``(r1, r2)``.
    """

    H: int
    m: int
    lam0: np.ndarray
    X: np.ndarray
    P: np.ndarray
    Q: np.ndarray
    T: np.ndarray
    rank: tuple

    def shift_invert(self, omega: float, sigma: complex) -> spla.LinearOperator:
        """``(Hill - sigma)^-1`` in modal coordinates, as a LinearOperator of size N."""
        nb, m = 2 * self.H + 1, self.m
        r1, r2 = self.rank
        j = np.arange(-self.H, self.H + 1)
        den = self.lam0[None, :] - 1j * omega * j[:, None] - sigma
        # a shift on an eigenvalue of the mean system (D singular, the Hill matrix need not
        # be): move it off by a relative 1e-8, far inside ARPACK's window
        tiny = 1e-8 * (abs(sigma) + omega)
        den = np.where(np.abs(den) < tiny, den - tiny * (1 + 1j), den)
        Dinv = 1.0 / den  # (nb, m)
        Qh = self.Q.conj().T  # (r2, m)
        # G_j = Q^H diag(Dinv_j) P, (nb, r2, r1)
        G = np.matmul(Qh[None, :, :] * Dinv[:, None, :], self.P)  # (nb, r2, r1)
        Tb = self.T.reshape(nb, r1, nb * r2)
        GT = np.matmul(G, Tb).reshape(nb * r2, nb * r2)
        cap = sla.lu_factor(np.eye(nb * r2) + GT, check_finite=False)
        P, T = self.P, self.T

        def matvec(b):
            b = np.asarray(b).reshape(nb, m)
            z = Dinv * b
            t = (z @ Qh.T).reshape(-1)  # Q^H z per block: (nb, r2)
            s = sla.lu_solve(cap, t, check_finite=False)
            c = (T @ s).reshape(nb, r1) @ P.T  # P T s per block: (nb, m)
            return (z - Dinv * c).reshape(-1)

        N = nb * m
        return spla.LinearOperator((N, N), matvec=matvec, dtype=complex)

    def to_state(self, Y: np.ndarray) -> np.ndarray:
        """Modal eigenvectors (N, q) to the scaled state of :mod:`floquet.hill` (N, q)."""
        nb, m = 2 * self.H + 1, self.m
        q = Y.shape[1]
        return np.matmul(self.X, Y.reshape(nb, m, q)).reshape(nb * m, q)


def lowrank_parts(blocks: dict, H: int, max_rank_fraction: float = 0.25,
                  tol: float = 1e-10) -> LowRankParts | None:
    """Factor the Hill problem of ``blocks`` (``{d: A_d}``, scaled state) for shift-invert.

    The rank of the variation counts singular values above ``tol`` times the largest: a
    system sampled from an engine (FFT of linearized matrices) carries round-off of
    ~1e-13 of the variation in every entry, which would otherwise make the variation full
    rank; the part dropped moves the exponents by ~``tol |dA|``, far below the Hill
    tolerances.

    Returns None when the variation's rank exceeds ``max_rank_fraction`` of the state size
    (no gain over a sparse LU) or the mean system's eigenvector matrix is ill-conditioned
    (condition number above :data:`MAX_COND`, e.g. a nearly defective mean system).
    """
    A0 = blocks[0]
    m = A0.shape[0]
    var = {d: A for d, A in blocks.items() if d != 0 and abs(d) <= 2 * H and np.any(A)}
    if var:
        U, W = range_bases(var.values(), tol)
    else:
        U = np.zeros((m, 0), complex)
        W = np.zeros((m, 0), complex)
    r1, r2 = U.shape[1], W.shape[1]
    if max(r1, r2) > max_rank_fraction * m:
        return None
    lam0, X = np.linalg.eig(A0)
    if not np.all(np.isfinite(X)) or np.linalg.cond(X) > MAX_COND:
        return None
    Xi = np.linalg.inv(X)
    nb = 2 * H + 1
    T = np.zeros((nb, r1, nb, r2), dtype=complex)
    for d, A in var.items():
        S = U.conj().T @ A @ W
        jj = np.arange(max(0, d), min(nb, nb + d))
        T[jj, :, jj - d, :] = S
    return LowRankParts(H, m, lam0, X, Xi @ U, X.conj().T @ W,
                        T.reshape(nb * r1, nb * r2), (r1, r2))


def modal_apply(lr: LowRankParts, omega: float):
    """``b -> Hill b`` in modal coordinates (diagonal + low rank), b of shape (N,)."""
    nb, m = 2 * lr.H + 1, lr.m
    r1, _ = lr.rank
    D0 = lr.lam0[None, :] - 1j * omega * np.arange(-lr.H, lr.H + 1)[:, None]
    Qh = lr.Q.conj().T

    def apply(b):
        b = np.asarray(b).reshape(nb, m)
        t = (b @ Qh.T).reshape(-1)
        c = (lr.T @ t).reshape(nb, r1) @ lr.P.T
        return (D0 * b + c).reshape(-1)

    return apply


def rayleigh_eigs(lr: LowRankParts, omega: float, modes, tol: float = 1e-12,
                  maxiter: int = 40, start=None):
    """One Hill eigenpair per mean-system mode by Rayleigh-quotient iteration.

    Starts from mode ``i`` of the mean system on harmonic 0 (its eigenvalue ``lam0[i]`` as
    the first shift) and iterates ``y = (Hill - sigma)^-1 x``, ``sigma <- y^H Hill y / y^H y``
    with the Woodbury shift-invert (one small LU per step), until the residual
    ``||Hill x - sigma x||`` is below ``tol (|sigma| + omega)``.  This is the basis
    exponent continued from the mean mode (one representative per exponent); where the
    variation is strong it may converge to another eigenpair: the caller checks the
    selected basis and falls back to ARPACK.

    start : tuple (sigma0 (q,), X0 (N, q)), optional
        Start shifts and vectors (modal coordinates) instead of the mean modes.

    Returns
    -------
    lam : complex ndarray, shape (q,)
    Y : complex ndarray, shape (N, q)
        Unit eigenvectors in modal coordinates.
    converged : bool ndarray, shape (q,)
    """
    nb, m = 2 * lr.H + 1, lr.m
    apply = modal_apply(lr, omega)
    modes = np.atleast_1d(np.asarray(modes if modes is not None else [], dtype=int))
    lam = np.empty(modes.size, complex)
    Y = np.empty((nb * m, modes.size), complex)
    conv = np.zeros(modes.size, dtype=bool)
    if start is not None:
        lam = np.empty(len(start[0]), complex)
        Y = np.empty((nb * m, lam.size), complex)
        conv = np.zeros(lam.size, dtype=bool)
    for q in range(lam.size):
        if start is None:
            x = np.zeros(nb * m, complex)
            x[lr.H * m + modes[q]] = 1.0
            sigma = complex(lr.lam0[modes[q]])
        else:
            sigma = complex(start[0][q])
            x = start[1][:, q] / np.linalg.norm(start[1][:, q])
        for _ in range(maxiter):
            y = lr.shift_invert(omega, sigma).matvec(x)
            yy = np.vdot(y, y).real
            if not np.isfinite(yy) or yy == 0.0:
                break
            sigma = sigma + np.vdot(y, x) / yy
            x = y / np.sqrt(yy)
            res = np.linalg.norm(apply(x) - sigma * x)
            if res <= tol * (abs(sigma) + omega):
                conv[q] = True
                break
        lam[q], Y[:, q] = sigma, x
    return lam, Y, conv
