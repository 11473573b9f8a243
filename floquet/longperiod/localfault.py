"""Long periods from a periodic system and a local, piecewise-linear stiffness change.

A tooth fault changes the mesh stiffness only while the faulty tooth is in contact: a
short window once per revolution of its gear.  As a Fourier series over the long common
period that local change is spread over the whole period (Gibbs tails of a truncated
series), so no two stretches of the period have equal coefficients and the monodromy must
be integrated over all of it (:func:`floquet.longperiod.harmonic.long_period_monodromy`).  Kept as
what it is, it leaves most of the period healthy:

    M x'' + C x' + (K_b(t) + sum_i delta_i(t) w_i w_i^T) x = 0,

with ``K_b`` periodic in a short base period ``T_b`` (the healthy gearbox, given by its
harmonics) and each ``delta_i`` piecewise linear on a uniform grid of knots over the long
period ``T = N_rep T_b`` (a tabulated stiffness change, zero away from its windows).

:func:`local_fault_monodromy` cuts the long period at the knots.  On every knot interval the
coefficients are smooth (a Fourier series plus a linear function); a general-purpose
integrator through the kinks of the interpolated ``delta`` converges at first order only.
The intervals whose coefficients are equal -- the same base phase and the same ``delta``
end values, i.e. every healthy interval at a given phase of the base period -- are
integrated once: a healthy base period costs one set of ``N_b`` intervals, each faulty
interval one more.  Each interval's propagator comes from exponential Gauss collocation
(:class:`_Collocation`): the mean system exactly (its matrix exponential), the low-rank
time-varying part ``U S(t) V^T`` (one rank per mesh) by collocation of the variation-of-
constants integral at ``Q`` Gauss nodes, order ``2 Q``; the weights depend only on the
interval length, so an interval costs a ``Q r x Q r`` solve and one low-rank update.  The
monodromy is the ordered product; whole base periods of the same kind share one product
and runs of equal ones are powers (:func:`floquet.longperiod.harmonic.repeated_product`).  The
error estimate is the difference of the multipliers between ``Q`` and ``Q + 2`` nodes (the
error of the ``Q``-node solve: measured equal to it, the ``Q + 2`` result being far more
accurate).

Limits: the mean system's state matrix must be diagonalisable (deflate rigid-body motions
first); knot intervals ``h`` longer than :data:`MAX_LAMBDA_H` over the fastest mean-system
exponent ``|lambda|`` are cut into equal parts (the distinct intervals grow in proportion).
The propagators are computed and multiplied a few base phases at a time: memory holds one
``2n x 2n`` product per kind of base period plus :data:`CHUNK` propagators.

Nothing here is tied to gearboxes; :func:`validation.faults.floquet.local_fault_system`
and :func:`validation.spectrum.faulted_knots.knot_load_system` build such systems from a faulted
gearbox description.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from floquet.errors import ShapeError
from floquet.system import PeriodicSystem

__all__ = ["LocallyPerturbedSystem", "local_fault_monodromy"]

#: Relative resolution (of the largest ``|delta|``) at which knot values count as equal.
KEY_RTOL = 1e-13

#: Knot intervals whose propagators are computed together (memory: a few
#: ``CHUNK x 2n x 2n`` arrays).
CHUNK = 512

#: Largest ``|lambda| h`` (fastest mean-system exponent times the integration interval) of
#: the collocation: knot intervals longer than that are cut into equal parts
#: (:meth:`LocallyPerturbedSystem.subdivided`).  Measured on the unreduced faulted testbed
#: (5 modes per plane, no reduction, sinusoidal stiffness): the 3-node solve's error
#: estimate 5.0e-8 at 2.4, 8.7e-10 at 1.2 (cut in two).
MAX_LAMBDA_H = 1.5


@dataclass(frozen=True)
class LocallyPerturbedSystem:
    """``M x'' + C x' + (K_b(t) + sum_i delta_i(t) w_i w_i^T) x = 0`` over ``repeats``
    base periods.

    Attributes
    ----------
    base : PeriodicSystem
        Given by harmonics, period ``T_b`` (s).
    repeats : int
        ``N_rep``: the long period is ``T = N_rep T_b``.
    vectors : ndarray, shape (r, n)
        ``w_i`` (units such that ``delta_i w_i w_i^T`` is a stiffness).
    values : ndarray, shape (r, N)
        ``delta_i`` at the knots ``t_k = k T / N`` (periodic, linear in between); ``N`` a
        multiple of ``repeats`` (``N_b = N / N_rep`` knots per base period).
    """

    base: PeriodicSystem
    repeats: int
    vectors: np.ndarray = field(repr=False)
    values: np.ndarray = field(repr=False)

    def __post_init__(self):
        b = self.base
        if b.is_piecewise or b.K_function is not None or b.C_function is not None:
            raise ValueError("base: expected a PeriodicSystem given by its harmonics")
        if isinstance(self.repeats, bool) or not isinstance(self.repeats, int | np.integer) \
                or self.repeats < 1:
            raise ValueError(f"repeats: expected an integer >= 1, got {self.repeats!r}")
        w = np.atleast_2d(np.asarray(self.vectors, dtype=float))
        d = np.atleast_2d(np.asarray(self.values, dtype=float))
        if w.shape[1] != b.n:
            raise ShapeError("vectors", f"expected shape (r, {b.n}), got {w.shape}")
        if d.shape[0] != w.shape[0]:
            raise ShapeError("values", f"expected {w.shape[0]} rows (one per vector), got "
                             f"{d.shape}")
        if d.shape[1] % int(self.repeats):
            raise ShapeError("values", f"{d.shape[1]} knots is not a multiple of repeats = "
                             f"{self.repeats}")
        if not (np.isfinite(w).all() and np.isfinite(d).all()):
            raise ValueError("vectors/values: expected finite numbers")
        for a in (w, d):
            a.setflags(write=False)
        object.__setattr__(self, "vectors", w)
        object.__setattr__(self, "values", d)
        object.__setattr__(self, "repeats", int(self.repeats))

    @property
    def period(self) -> float:
        """Long period ``T = N_rep T_b`` (s)."""
        return self.repeats * self.base.period

    @property
    def n(self) -> int:
        return self.base.n

    @property
    def knots(self) -> int:
        """``N``: knot intervals over the long period."""
        return self.values.shape[1]

    def mean_system(self) -> PeriodicSystem:
        """The base with the mean of each ``delta_i w_i w_i^T`` added to its mean stiffness
        (same period ``T_b``): the reference of the unfolding."""
        K = dict(self.base.K_harmonics)
        dK = np.einsum("i,ij,ik->jk", self.values.mean(axis=1), self.vectors, self.vectors)
        K[0] = np.asarray(K.get(0, 0)) + dK
        return PeriodicSystem.from_harmonics(self.base.M, dict(self.base.C_harmonics), K,
                                             self.base.period)

    def base_average(self) -> LocallyPerturbedSystem:
        """The system over one base period (``repeats`` 1) with each ``delta_i`` averaged
        over the base periods at each phase."""
        Nb = self.knots // self.repeats
        avg = self.values.reshape(self.values.shape[0], self.repeats, Nb).mean(axis=1)
        return LocallyPerturbedSystem(self.base, 1, self.vectors, avg)

    def subdivided(self, s: int) -> LocallyPerturbedSystem:
        """The same system on ``s`` times as many knots (each interval cut into ``s``
        equal ones; ``delta`` linear in between, so the function is unchanged).  Equal
        stretches of knot values stay bit-identical (the same arithmetic on equal inputs)."""
        s = int(s)
        if s < 1:
            raise ValueError(f"s: expected an integer >= 1, got {s!r}")
        if s == 1:
            return self
        N = self.knots
        k = np.arange(N * s)
        idx, frac = k // s, (k % s) / s
        d = self.values
        vals = d[:, idx] * (1.0 - frac) + d[:, (idx + 1) % N] * frac
        return LocallyPerturbedSystem(self.base, self.repeats, self.vectors, vals)

    def project(self, E) -> LocallyPerturbedSystem:
        """Galerkin projection ``x = E z`` of the base and of the vectors (``E^T w_i``)."""
        E = np.asarray(E, dtype=float)
        return LocallyPerturbedSystem(self.base.project(E), self.repeats,
                                      self.vectors @ E, self.values)

    def stiffness_at(self, t) -> np.ndarray:
        """Total stiffness at time ``t`` (s), shape (n, n): for checks."""
        tb = float(t) % self.base.period
        K = np.asarray(self.base.K_at(tb), dtype=float)
        N = self.knots
        x = (float(t) % self.period) / self.period * N
        d = np.array([np.interp(x, np.arange(N + 1), np.append(v, v[0]))
                      for v in self.values])
        return K + np.einsum("i,ij,ik->jk", d, self.vectors, self.vectors)


def _intervals(sysm: LocallyPerturbedSystem, rtol_zero: float):
    """Distinct knot intervals: ``labels`` (N,) into ``keys`` (q, 1 + 2r): base-phase index,
    the ``delta`` at the start and at the end.  The values are first rounded to multiples of
    :data:`KEY_RTOL` times the largest ``|delta|`` (samples of the same stiffness computed
    at different times differ by round-off; the rounded values are the ones integrated), and
    values below ``rtol_zero`` times the largest are set to zero."""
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


def _time_varying(st, vectors):
    """``A(t) - A_0 = U S(t) V^T`` in the scaled state: ``U`` (m, r1 + r), ``V`` (m, r2 + r)
    and the base's harmonics of ``S`` (its first ``r1 x r2`` block; the last ``r x r`` block
    is ``diag(delta_i)``)."""
    from floquet.monodromy import _BatchedRHS

    f = _BatchedRHS(st, 1)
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


class _Collocation:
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


def _knot_block(st, sysm, keys, Q):
    """``(block, info)``: ``block(kk)`` the propagators (P, m, m) (scaled state) of the
    knot intervals ``kk`` (rows of ``keys``)."""
    N = sysm.knots
    h = sysm.period / N
    r = sysm.vectors.shape[0]
    U, V, f = _time_varying(st, sysm.vectors)
    A0 = f.A0
    col = _Collocation(A0, U, V, h, Q)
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


def _streamed_monodromy(block, keys, labels, Nb, repeats, m, per_period: int = 0,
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


def _per_period_samples(st, Nb: int, repeats: int, period: float) -> int:
    """Samples of ``Phi(t)`` per base period for the centroid unfolding: a divisor of ``Nb``
    giving at least ``4 k + 64`` over the period, ``k`` the largest carrier harmonic (mean
    system's ``|Im lambda| / omega``) of the modes whose multipliers can be determined
    (``Re(lambda) T > -30``); 0 when ``Nb`` has no divisor that large."""
    from floquet.monodromy import _mean_block

    lam = np.linalg.eigvals(_mean_block(st))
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


def _solve(sysm, Q, unfold, stable_tol, chunk, rtol_zero):
    from floquet.monodromy import _finish, _mean_block, _ScaledState
    from floquet.rigid import split_rigid_body

    mean = sysm.mean_system()
    split = split_rigid_body(mean)
    r, note = split.count, split.note
    sys_e = sysm
    if r:
        # rigid-body motions must not strain the local change either
        leak = np.abs(sysm.vectors @ split.R).max() / max(np.abs(sysm.vectors).max(), 1e-300)
        if leak > 1e-8:
            raise ValueError(f"vectors: not orthogonal to the rigid-body motions of the base "
                             f"(relative {leak:.1e}); cannot deflate them")
        sys_e = sysm.project(split.E)
    mean_e = sys_e.mean_system()
    st = _ScaledState(mean_e)
    # the delta term is applied relative to its mean (the mean is in st's A_0)
    centred = LocallyPerturbedSystem(mean_e, sys_e.repeats, sys_e.vectors,
                                     sys_e.values - sys_e.values.mean(axis=1, keepdims=True))
    # knot intervals cut so that |lambda| h of the fastest mean-system exponent stays below
    # MAX_LAMBDA_H (the collocation's accuracy is set by it)
    lam_h = float(np.abs(np.linalg.eigvals(_mean_block(st))).max(initial=0.0)) \
        * sysm.period / sysm.knots
    sub = max(1, int(np.ceil(lam_h / MAX_LAMBDA_H)))
    centred = centred.subdivided(sub)
    keys, labels = _intervals(centred, rtol_zero)
    block, info = _knot_block(st, centred, keys, Q)
    info["subdivision"] = sub
    Phi = None
    if info["success"]:
        Nb = centred.knots // centred.repeats
        S = (_per_period_samples(st, Nb, sysm.repeats, sysm.period)
             if isinstance(unfold, str) and unfold == "centroid" else 0)
        Phi, kinds, samples = _streamed_monodromy(block, keys, labels, Nb, sysm.repeats,
                                                  2 * st.n, S, chunk)
        info["base_period_kinds"] = kinds
        if samples is not None:
            info["samples"] = samples
    long = PeriodicSystem.from_harmonics(mean.M, mean.C_harmonic(0).real,
                                         {0: mean.K_harmonic(0).real}, sysm.period)
    long_e = PeriodicSystem.from_harmonics(mean_e.M, mean_e.C_harmonic(0).real,
                                           {0: mean_e.K_harmonic(0).real}, sysm.period)
    return _finish(long, long_e, st, Phi, info, r, note, unfold, stable_tol)


def local_fault_monodromy(system: LocallyPerturbedSystem, *, tol: float = 1e-8,
                          nodes: int = 3, unfold="base", stable_tol: float | None = None,
                          chunk: int = CHUNK, rtol_zero: float = 0.0):
    """Floquet exponents over the long period of a :class:`LocallyPerturbedSystem`, with an
    error estimate from a second solve with two more collocation nodes.

    Parameters
    ----------
    system : LocallyPerturbedSystem
        Rigid-body motions of its mean system are deflated here (the vectors ``w_i`` must
        not strain them); the remaining mean state matrix must be diagonalisable.
    tol : float
        Required error estimate of the determined multipliers (absolute, over the long
        period).  An exponent's error is about that over ``|mu| T``: the most damped
        determined modes (``|mu|`` down to ``1e2 eps`` of the largest) are the least
        accurate; the largest exponent difference between the two solves (1/s) is in the
        message and in ``result.integration["exponent_error_estimate"]``.
    nodes : int
        Gauss collocation nodes per knot interval of the first solve (order ``2 nodes``);
        the reference solve uses ``nodes + 2``.
    unfold : {"base", "centroid", "mean"} or exponents
        How the imaginary parts (known modulo ``2 pi / T``) are chosen.  ``"base"``
        (default): the member nearest an exponent of the *base-period average* system
        (each ``delta_i`` averaged over the ``repeats`` base periods at each phase: for a
        faulted gearbox, the fault spread evenly over the revolutions), itself unfolded by
        ``"centroid"`` over the base period; with ``repeats`` 1 this is ``"centroid"``.
        Over a long period the families are dense (spacing ``1 / T``), so the centroid rule
        applied there would shift a mode by whole multiples of ``1 / T`` wherever its
        base-period modulation moves the rounded centroid; a local change moves the
        exponents far less than ``1 / (2 T)`` from the averaged system's.  ``"centroid"``:
        Hill's eigenvector-centred member of each family, from ``Phi(t)`` sampled at
        ``4 k + 64`` times or more over the period, ``k`` the largest carrier harmonic of
        the determinable modes (the default route's rule; ``"mean"`` when the knots allow
        no such sampling); ``"mean"``: the member nearest an eigenvalue of the mean system.
    chunk : int
        Knot intervals processed together (memory).
    rtol_zero : float
        ``delta`` values below this fraction of the largest count as zero (default exact
        zeros only).

    Returns
    -------
    LongPeriodFloquet
        ``result`` (the reference solve; exponents over the long period, multipliers below
        round-off of the largest NaN and named), ``coarse``, ``error_estimate`` (the largest
        difference of the determined multipliers between the two solves), ``success`` when
        it is at most ``tol``.
    """
    from floquet.hill import match_exponents
    from floquet.longperiod.harmonic import LongPeriodFloquet
    from floquet.result import STABLE_TOL

    if not isinstance(system, LocallyPerturbedSystem):
        raise TypeError(f"system: expected a LocallyPerturbedSystem, got "
                        f"{type(system).__name__}")
    if isinstance(nodes, bool) or not isinstance(nodes, int | np.integer) or nodes < 1:
        raise ValueError(f"nodes: expected an integer >= 1, got {nodes!r}")
    stable_tol = STABLE_TOL if stable_tol is None else stable_tol
    tic = time.perf_counter()
    reference = None
    unfold_note = ""
    if isinstance(unfold, str) and unfold == "base":
        if system.repeats == 1:
            unfold = "centroid"
        else:
            reference = _solve(system.base_average(), int(nodes) + 2, "centroid",
                               stable_tol, int(chunk), rtol_zero)
            ex = np.asarray(reference.exponents)
            if not np.isfinite(ex).all():
                unfold = "mean"  # the averaged system lost multipliers itself
                unfold_note = (f"; unfolded on the mean system (the base-period average "
                               f"system lost {int(np.sum(~np.isfinite(ex)))} multipliers "
                               f"below round-off)")
            else:
                unfold = ex
    coarse = _solve(system, int(nodes), unfold, stable_tol, int(chunk), rtol_zero)
    fine = _solve(system, int(nodes) + 2, unfold, stable_tol, int(chunk), rtol_zero)
    a, b = np.asarray(coarse.multipliers), np.asarray(fine.multipliers)
    a, b = a[np.isfinite(a)], b[np.isfinite(b)]
    if a.size and a.size == b.size:
        ia, ib = match_exponents(a, b)
        err = float(np.abs(a[ia] - b[ib]).max())
        err_ex = float(np.abs(np.log(a[ia] / b[ib])).max()) / system.period
    else:
        err = err_ex = float("nan")
    ok = bool(np.isfinite(err) and err <= tol)
    n_all = np.asarray(fine.multipliers).size
    info = fine.integration
    info["exponent_error_estimate"] = err_ex
    msg = (f"{b.size} of {n_all} multipliers determined (the others below round-off); they "
           f"agree to {err:.2e} between {nodes} and {nodes + 2} collocation nodes"
           + ("" if ok else f" (required <= {tol:g})")
           + f" (exponents to {err_ex:.1e} 1/s)"
           + f"; {info.get('intervals')} distinct of {info.get('knots')} knot intervals"
           + (f" (each of the system's cut into {info['subdivision']})"
              if info.get("subdivision", 1) > 1 else "")
           + f", {info.get('base_period_kinds')} kinds of base period" + unfold_note)
    return LongPeriodFloquet(fine, coarse, err, tol, ok, msg, time.perf_counter() - tic)
