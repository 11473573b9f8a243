"""Knot-interval propagators of a locally perturbed system (private module, public names).

Shared by :mod:`floquet.longperiod.localfault` (Floquet exponents), :mod:`.localforced` (the
periodic steady state) and :mod:`.localmodal` (transient lines): the distinct knot intervals
(:func:`knot_intervals`), the low-rank time-varying part of the scaled state
(:func:`time_varying_factors`), their propagators by exponential Gauss collocation
(:class:`Collocation`, :func:`knot_block`) and the ordered product over the long period
computed a few base phases at a time (:func:`streamed_monodromy`).
"""

from __future__ import annotations

import numpy as np

from floquet._propagate import BatchedRHS

__all__ = ["CHUNK", "KEY_RTOL", "Collocation", "knot_block", "knot_intervals",
           "per_period_samples", "smallest_divisor_at_least", "streamed_monodromy",
           "time_varying_factors"]

#: Relative resolution (of the largest ``|delta|``) at which knot values count as equal.
KEY_RTOL = 1e-13

#: Knot intervals whose propagators are computed together (memory: a few
#: ``CHUNK x 2n x 2n`` arrays).
CHUNK = 512


def knot_intervals(sysm, rtol_zero: float):
    """Distinct knot intervals of ``sysm`` (a
    :class:`~floquet.longperiod.localfault.LocallyPerturbedSystem`): ``labels`` (N,) into
    ``keys`` (q, 1 + 2r): base-phase index, the ``delta`` at the start and at the end.  The
    values are first rounded to multiples of :data:`KEY_RTOL` times the largest ``|delta|``
    (samples of the same stiffness computed at different times differ by round-off; the
    rounded values are the ones integrated), and values below ``rtol_zero`` times the
    largest are set to zero."""
    d = sysm.values.copy()
    scale = float(np.abs(d).max(initial=0.0))
    if scale > 0:
        q = KEY_RTOL * scale
        d = np.round(d / q) * q
    d[np.abs(d) <= rtol_zero * scale] = 0.0
    N = sysm.knots
    Nb = N // sysm.repeats
    k = np.arange(N)
    key = np.column_stack([k % Nb, d.T, np.roll(d, -1, axis=1).T])  # (N, 1 + 2 r)
    uniq, labels = np.unique(key, axis=0, return_inverse=True)
    return uniq, labels.ravel()


def time_varying_factors(st, vectors):
    """``A(t) - A_0 = U S(t) V^T`` in the scaled state: ``U`` (m, r1 + r), ``V`` (m, r2 + r)
    and the base's harmonics of ``S`` (its first ``r1 x r2`` block; the last ``r x r`` block
    is ``diag(delta_i)``)."""
    f = BatchedRHS(st, 1)
    n, m = st.n, 2 * st.n
    z = (st.Li @ np.asarray(vectors, float).T) / np.sqrt(st.s)  # (n, r)
    r = z.shape[1]
    r1, r2 = f.rank
    U = np.zeros((m, r1 + r))
    V = np.zeros((m, r2 + r))
    U[n:, :r1] = f.U
    U[n:, r1:] = -z
    V[:, :r2] = f.W
    V[:n, r2:] = z
    return U, V, f


class Collocation:
    """Propagators of knot intervals of length ``h`` by exponential Gauss collocation.

    On an interval ``x' = (A_0 + U S(tau) V^T) x``; with ``Z(tau) = V^T Phi(tau)`` and
    ``S Z`` interpolated through the ``Q`` Gauss nodes ``tau_q``, the variation of
    constants gives ``Phi(tau) = e^{A_0 tau} + sum_q W_q(tau) U S_q Z_q``, ``W_q(tau) =
    int_0^tau e^{A_0 (tau - s)} l_q(s) ds`` (``l_q`` the Lagrange polynomials).  Collocation
    at the nodes is a ``Q (r2 + r)`` linear system per interval; the weights depend on
    ``h`` and ``A_0`` only and are computed once (eigen-decomposition of ``A_0``, Gauss
    quadrature of the scalar integrals).  Order ``2 Q`` in ``h`` (Gauss collocation).
    """

    def __init__(self, A0, U, V, h, Q, quad: int = 40):
        lam, X = np.linalg.eig(A0)
        cond = np.linalg.cond(X)
        if not np.isfinite(cond) or cond > 1e10:
            raise ValueError(f"system: the mean system's state matrix is not safely "
                             f"diagonalisable (eigenvector condition {cond:.1e}); deflate "
                             f"rigid-body motions first (floquet.split_rigid_body)")
        if np.abs(lam).max() * h > 20:
            raise ValueError(f"knots: |lambda| h = {np.abs(lam).max() * h:.1f} > 20 for the "
                             f"fastest mean-system exponent; use more knots")
        Xi = np.linalg.inv(X)
        c, _ = np.polynomial.legendre.leggauss(Q)
        c = (c + 1) / 2  # nodes on [0, 1]
        xg, wg = np.polynomial.legendre.leggauss(quad)
        xg, wg = (xg + 1) / 2, wg / 2

        def lagrange(q, x):
            out = np.ones_like(x)
            for k in range(Q):
                if k != q:
                    out = out * (x - c[k]) / (c[q] - c[k])
            return out

        def weights(p):  # W_q(p h), q = 0..Q-1, each (m, m) real
            s = p * xg  # quadrature nodes on [0, p] (units of h)
            ex = np.exp(np.outer(lam, (p - s) * h))  # (m, quad)
            out = []
            for q in range(Q):
                phi = ex @ (wg * p * h * lagrange(q, s))  # (m,)
                out.append(((X * phi) @ Xi).real)
            return out

        def expA(t):
            return ((X * np.exp(lam * t)) @ Xi).real

        self.Q, self.h, self.nodes = Q, float(h), c * h
        ro = V.shape[1]
        # collocation blocks K[p, q] = V^T W_q(tau_p) U, right-hand side B_p = V^T e^{A0 tau_p}
        self.K = np.array([[V.T @ Wq @ U for Wq in weights(cp)] for cp in c])  # (Q,Q,ro,ri)
        self.B = np.concatenate([V.T @ expA(cp * h) for cp in c])  # (Q ro, m)
        self.G = np.concatenate([Wq @ U for Wq in weights(1.0)], axis=1)  # (m, Q ri)
        self.E0 = expA(h)
        self.ro, self.ri = ro, U.shape[1]

    def propagators(self, S):
        """``S`` (P, Q, ri, ro): the interval's ``S(tau_q)``; returns (P, m, m)."""
        P, Q, ri, ro = S.shape
        KS = np.einsum("pqab,nqbc->npqac", self.K, S)  # (P, Q, Q, ro, ro)
        Mb = -KS.transpose(0, 1, 3, 2, 4).reshape(P, Q * ro, Q * ro)
        Mb[:, np.arange(Q * ro), np.arange(Q * ro)] += 1.0
        Z = np.linalg.solve(Mb, np.broadcast_to(self.B, (P, *self.B.shape)))  # (P, Q ro, m)
        SZ = np.einsum("nqab,nqbm->nqam", S, Z.reshape(P, Q, ro, -1)).reshape(P, Q * ri, -1)
        return self.E0 + self.G @ SZ


def knot_block(st, sysm, keys, Q):
    """``(block, info)``: ``block(kk)`` the propagators (P, m, m) (scaled state) of the
    knot intervals ``kk`` (rows of ``keys``)."""
    N = sysm.knots
    h = sysm.period / N
    r = sysm.vectors.shape[0]
    U, V, f = time_varying_factors(st, sysm.vectors)
    A0 = f.A0
    col = Collocation(A0, U, V, h, Q)
    r1, r2 = f.rank

    def block(kk):
        P = len(kk)
        t = kk[:, 0:1] * h + col.nodes[None, :]  # (P, Q) base-phase times of the nodes
        S = np.zeros((P, Q, r1 + r, r2 + r))
        if f.jj.size:
            th = t[..., None] * f.jj * f.w  # (P, Q, nh)
            S[:, :, :r1, :r2] = (np.cos(th) @ f.Sc + np.sin(th) @ f.Ss).reshape(P, Q, r1, r2)
        d0, d1 = kk[:, 1:1 + r], kk[:, 1 + r:1 + 2 * r]
        dq = d0[:, None, :] + (d1 - d0)[:, None, :] * (col.nodes / h)[None, :, None]
        idx = np.arange(r)
        S[:, :, r1 + idx, r2 + idx] = dq
        return col.propagators(S)

    return block, {"method": f"exponential Gauss collocation, {Q} nodes per knot interval",
                   "success": True, "intervals": int(len(keys)), "knots": int(N),
                   "rank": (int(U.shape[1]), int(V.shape[1]))}


def streamed_monodromy(block, keys, labels, Nb, repeats, m, per_period: int = 0,
                        chunk: int = CHUNK, rows=None):
    """Ordered product over the ``N`` knot intervals of the propagators
    ``block(keys[...])``, computed a few consecutive base phases at a time (``keys`` are
    sorted by phase first, so a phase's distinct intervals are consecutive labels): memory
    ``(kinds + chunk) m^2``, not one ``m x m`` per distinct interval.  Whole base periods
    made of the same labels (kinds) share one product.  With ``per_period`` (a divisor of
    ``Nb``): also ``Phi(t_k)`` at ``per_period`` equally spaced times of every base period,
    shape (repeats * per_period, m, m), ``Phi(0) = I`` first; with ``rows`` (a callable of
    the sample index array giving the rows ``C_k`` (len, p, m) at those times) only
    ``C_k Phi(t_k)``, shape (repeats * per_period, p, m).  Returns ``(Phi, kinds,
    samples)``."""
    periods = labels.reshape(repeats, Nb)
    kinds, which = np.unique(periods, axis=0, return_inverse=True)
    which = which.ravel()
    step = Nb // per_period if per_period else 0
    start = np.searchsorted(keys[:, 0], np.arange(Nb + 1))  # phase j: labels start[j]:start[j+1]
    prods = [np.eye(m) for _ in range(len(kinds))]
    partial = [[] for _ in range(len(kinds))]
    j0 = 0
    while j0 < Nb:
        j1 = j0 + 1
        while j1 < Nb and start[j1 + 1] - start[j0] <= chunk:
            j1 += 1
        lo = int(start[j0])
        E = block(keys[lo:start[j1]])
        for j in range(j0, j1):
            for q in range(len(kinds)):
                if step and j % step == 0:
                    partial[q].append(prods[q])
                prods[q] = E[kinds[q, j] - lo] @ prods[q]
        j0 = j1
    Phi = np.eye(m)
    samples = None
    for p, q in enumerate(which):
        if per_period:
            sl = slice(p * per_period, (p + 1) * per_period)
            part = np.asarray(partial[q])
            if rows is not None:
                part = rows(np.arange(sl.start, sl.stop)) @ part
            part = part @ Phi
            if samples is None:
                samples = np.empty((repeats * per_period, part.shape[1], m))
            samples[sl] = part
        Phi = prods[q] @ Phi
    return Phi, int(len(kinds)), samples


def per_period_samples(st, Nb: int, repeats: int, period: float) -> int:
    """Samples of ``Phi(t)`` per base period for the centroid unfolding: a divisor of ``Nb``
    giving at least ``4 k + 64`` over the period, ``k`` the largest carrier harmonic (mean
    system's ``|Im lambda| / omega``) of the modes whose multipliers can be determined
    (``Re(lambda) T > -30``); 0 when ``Nb`` has no divisor that large."""
    lam = np.linalg.eigvals(st.mean_block())
    lam = lam[lam.real * period > -30]
    k = float(np.abs(lam.imag).max(initial=0.0)) * period / (2 * np.pi)
    return smallest_divisor_at_least(Nb, -(-int(4 * k + 64) // repeats))


def smallest_divisor_at_least(Nb: int, want: int) -> int:
    """The smallest divisor of ``Nb`` that is at least ``want`` (0 if none): a sample count
    per base period that lands on knots."""
    for S in range(max(int(want), 1), Nb + 1):
        if Nb % S == 0:
            return S
    return 0
