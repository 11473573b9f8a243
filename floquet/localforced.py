"""Periodic steady state of a locally perturbed system under a load, stiffness kept exact.

The forced counterpart of :mod:`floquet.localfault`:

    M x'' + C x' + (K_b(t) + sum_i delta_i(t) w_i w_i^T) x = f_0 + sum_j F_j beta_j(t),

with the :class:`~floquet.localfault.LocallyPerturbedSystem` ``K_b`` (harmonics, period
``T_b``) and ``delta_i`` (piecewise linear on the uniform knot grid over ``T = N_rep T_b``),
a constant load ``f_0`` and, optionally, forcing patterns ``F_j`` whose amplitudes
``beta_j`` are piecewise linear on the same knots.  Nothing is expanded in a Fourier series.

Per knot interval the solution is an affine map ``y(t_{k+1}) = E_k y(t_k) + g_k`` of the
state.  Both come from the exponential Gauss collocation of :class:`floquet.localfault.
_Collocation` applied to the state augmented by a constant, ``[y, 1]``: the forcing is one
more column of the low-rank time-varying part (``U``: the patterns, ``V``: the constant),
its amplitude at the ``Q`` Gauss nodes in the collocation system.  A piecewise-linear
``beta`` is interpolated exactly by ``Q >= 2`` nodes, so the order stays ``2 Q``; the
intervals with equal coefficients (base phase, ``delta`` and ``beta`` at both ends) share
one map, as in the Floquet route.

The periodic boundary value ``y(0) = Phi(T) y(0) + g`` is one linear solve; ``Phi`` and
``g`` are the ordered product of the maps.  Base periods of the same kind share their
product, and a kind that differs from the most frequent one only on a stretch of knots
(a fault window) costs that stretch: ``F = S_{j1} W P_{j0}`` with the prefix and suffix
products ``P``, ``S`` of the most frequent kind.  The state is then swept over the knots
(all base periods side by side) and the outputs ``rows @ [x, x']`` sampled at the ``N``
knots; their discrete Fourier transform gives the harmonics of ``1 / T``.

Error estimates: ``error_estimate``, the largest change of a harmonic between ``Q`` and
``Q + 2`` nodes relative to the output's strongest harmonic (the error of the ``Q``-node
solve, an over-estimate of the returned ``Q + 2`` one); ``aliasing_estimate``, the same
between the ``N``-point transform and that of every other knot (``N / 2`` points; the
aliasing of the returned transform is smaller).  ``success`` when both are at most ``tol``.

Limits: as :mod:`floquet.localfault` (diagonalisable mean state matrix, ``|lambda| h <=
20``) and no rigid-body motions (a load would accelerate them): deflate first.  Cost: about
``2 N_b`` + (fault-window knots) products of ``(2n+1)`` matrices per solve, two solves;
memory ``O(q Q r n)`` for the ``q`` distinct intervals plus the sampled outputs.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .errors import ShapeError
from .localfault import KEY_RTOL, LocallyPerturbedSystem, _Collocation, _time_varying

__all__ = ["LocalPeriodicResponse", "local_periodic_response"]

#: The estimates' scale is not below this fraction of an output's mean.
FLOOR = 1e-8

#: Knot intervals whose collocation systems are solved together.
CHUNK = 256


@dataclass(frozen=True)
class LocalPeriodicResponse:
    """Periodic steady state sampled at the knots.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Knot times ``k T / N`` (s).
    y : ndarray, shape (N, p)
        Outputs ``rows @ [x, x']`` at the knots (``Q + 2`` collocation nodes).
    coarse : ndarray, shape (N, p)
        The same with ``Q`` nodes.
    fundamental_hz : float
        ``1 / T``.
    error_estimate, aliasing_estimate : float
        See the module docstring (relative to each output's strongest harmonic ``k >= 1``
        but at least :data:`FLOOR` times its mean, over the harmonics up to
        ``max_harmonic``).  An output that is zero in the steady state (a velocity under a
        constant load alone) has round-off harmonics and no meaningful relative estimate:
        leave it out of ``rows``.
    tol : float
    success : bool
    message : str
    wall_time_s : float
    info : dict
        ``knots``, ``intervals`` (distinct), ``base_period_kinds``, ``nodes``,
        ``max_harmonic``, ``state_size``.
    """

    t: np.ndarray = field(repr=False)
    y: np.ndarray = field(repr=False)
    coarse: np.ndarray = field(repr=False)
    fundamental_hz: float
    error_estimate: float
    aliasing_estimate: float
    tol: float
    success: bool
    message: str
    wall_time_s: float
    info: dict = field(repr=False)

    def harmonics(self, coarse: bool = False) -> np.ndarray:
        """Fourier coefficients ``Y_k`` (coefficient of ``exp(+i k 2 pi t / T)``) of the
        outputs, k = 0..N/2, shape (N//2 + 1, p); a line's amplitude is ``2 |Y_k|``."""
        y = self.coarse if coarse else self.y
        return np.fft.rfft(y, axis=0) / y.shape[0]


def _check(system, load, forcing_vectors, forcing_values, rows):
    if not isinstance(system, LocallyPerturbedSystem):
        raise TypeError(f"system: expected a LocallyPerturbedSystem, got "
                        f"{type(system).__name__}")
    n, N = system.n, system.knots
    f0 = np.asarray(load, dtype=float).reshape(-1)
    if f0.shape != (n,):
        raise ShapeError("load", f"expected shape ({n},), got {np.shape(load)}")
    if (forcing_vectors is None) != (forcing_values is None):
        raise ValueError("forcing_vectors/forcing_values: give both or neither")
    if forcing_vectors is None:
        F = np.zeros((0, n))
        b = np.zeros((0, N))
    else:
        F = np.atleast_2d(np.asarray(forcing_vectors, dtype=float))
        b = np.atleast_2d(np.asarray(forcing_values, dtype=float))
        if F.shape[1] != n:
            raise ShapeError("forcing_vectors", f"expected shape (q, {n}), got {F.shape}")
        if b.shape != (F.shape[0], N):
            raise ShapeError("forcing_values", f"expected shape ({F.shape[0]}, {N}) (one "
                             f"row per pattern, one value per knot), got {b.shape}")
    R = np.eye(2 * n) if rows is None else np.atleast_2d(np.asarray(rows, dtype=float))
    if R.shape[1] != 2 * n:
        raise ShapeError("rows", f"expected shape (p, {2 * n}) on [x, x'], got {R.shape}")
    for nm, a in (("load", f0), ("forcing_vectors", F), ("forcing_values", b), ("rows", R)):
        if not np.isfinite(a).all():
            raise ValueError(f"{nm}: expected finite numbers")
    return f0, F, b, R


def _rounded(a):
    """Rows of ``a`` rounded to multiples of :data:`KEY_RTOL` of the row's largest value
    (samples of the same function computed at different times differ by round-off)."""
    a = np.array(a, dtype=float)
    for row in a:
        scale = float(np.abs(row).max(initial=0.0))
        if scale > 0:
            q = KEY_RTOL * scale
            row[:] = np.round(row / q) * q
    return a


class _Maps:
    """The affine knot-interval maps of one solve, formed on demand:
    ``E_k = E0 + G SZ_k`` on the augmented scaled state ``[y_s, 1]``."""

    def __init__(self, st, sysm, beta_rows, B, Q):
        n, m = st.n, 2 * st.n
        N = sysm.knots
        Nb = N // sysm.repeats
        self.h = h = sysm.period / N
        r = sysm.vectors.shape[0]
        U, V, f = _time_varying(st, sysm.vectors)
        r1, r2 = f.rank
        nf = B.shape[1]
        ri, ro = U.shape[1] + nf, V.shape[1] + 1
        m1 = m + 1
        A0 = np.zeros((m1, m1))
        A0[:m, :m] = f.A0
        Ua = np.zeros((m1, ri))
        Ua[:m, :U.shape[1]] = U
        Ua[:m, U.shape[1]:] = B
        Va = np.zeros((m1, ro))
        Va[:m, :V.shape[1]] = V
        Va[m, -1] = 1.0
        col = _Collocation(A0, Ua, Va, h, Q)
        # distinct intervals: base phase, delta and beta at both ends
        d = _rounded(sysm.values)
        bt = _rounded(beta_rows)
        k = np.arange(N)
        key = np.column_stack([k % Nb, d.T, np.roll(d, -1, axis=1).T, bt.T,
                               np.roll(bt, -1, axis=1).T])
        keys, labels = np.unique(key, axis=0, return_inverse=True)
        self.labels = labels.ravel()
        q = len(keys)
        SZ = np.empty((q, Q * ri, m1))
        for a in range(0, q, CHUNK):
            kk = keys[a:a + CHUNK]
            P = len(kk)
            t = kk[:, 0:1] * h + col.nodes[None, :]
            S = np.zeros((P, Q, ri, ro))
            if f.jj.size:
                th = t[..., None] * f.jj * f.w
                S[:, :, :r1, :r2] = (np.cos(th) @ f.Sc + np.sin(th) @ f.Ss).reshape(
                    P, Q, r1, r2)
            frac = (col.nodes / h)[None, :, None]
            d0, d1 = kk[:, 1:1 + r], kk[:, 1 + r:1 + 2 * r]
            S[:, :, r1 + np.arange(r), r2 + np.arange(r)] = \
                d0[:, None, :] + (d1 - d0)[:, None, :] * frac
            b0 = kk[:, 1 + 2 * r:1 + 2 * r + nf]
            b1 = kk[:, 1 + 2 * r + nf:]
            S[:, :, U.shape[1]:, -1] = b0[:, None, :] + (b1 - b0)[:, None, :] * frac
            SZ[a:a + P] = self._factors(col, S)
        self.SZ, self.G, self.E0 = SZ, col.G, col.E0
        self.distinct = q

    @staticmethod
    def _factors(col, S):
        """``S Z`` (P, Q ri, m1) of the collocation (:meth:`_Collocation.propagators`
        without forming ``E0 + G S Z``)."""
        P, Q, ri, ro = S.shape
        KS = np.einsum("pqab,nqbc->npqac", col.K, S)
        Mb = -KS.transpose(0, 1, 3, 2, 4).reshape(P, Q * ro, Q * ro)
        Mb[:, np.arange(Q * ro), np.arange(Q * ro)] += 1.0
        Z = np.linalg.solve(Mb, np.broadcast_to(col.B, (P, *col.B.shape)))
        return np.einsum("nqab,nqbm->nqam", S, Z.reshape(P, Q, ro, -1)).reshape(P, Q * ri, -1)

    def E(self, lab):
        return self.E0 + self.G @ self.SZ[lab]


def _period_maps(maps, labels, Nb, repeats, Ra):
    """Affine base-period maps (augmented, (m1, m1)) of each kind of base period.

    Returns ``F`` (kind -> map), ``which`` (kind of every base period), ``kinds`` (labels
    per kind), ``ref`` (the most frequent kind), ``spans`` (kind -> the stretch ``[a, b)``
    of knots where it differs from ``ref``), ``prefix`` (``a`` -> the reference kind's
    product over ``[0, a)``) and ``RP`` (Nb, p, m1): the outputs at every phase ``j`` of a
    reference-kind base period as a function of its start state, ``Ra P_j``."""
    periods = labels.reshape(repeats, Nb)
    kinds, which, counts = np.unique(periods, axis=0, return_inverse=True,
                                     return_counts=True)
    which = which.ravel()
    ref = int(np.argmax(counts))
    m1 = maps.E0.shape[0]
    spans = {}
    for q in range(len(kinds)):
        if q != ref:
            diff = np.flatnonzero(kinds[q] != kinds[ref])
            spans[q] = (int(diff[0]), int(diff[-1]) + 1)
    starts = {a for a, _ in spans.values()}
    ends = {b for _, b in spans.values()}
    prefix, suffix = {}, {}
    RP = np.empty((Nb, Ra.shape[0], m1))
    Phi = np.eye(m1)
    for j, lab in enumerate(kinds[ref]):
        if j in starts:
            prefix[j] = Phi
        RP[j] = Ra @ Phi
        Phi = maps.E(lab) @ Phi
    F = {ref: Phi}
    if spans:
        S = np.eye(m1)
        if Nb in ends:
            suffix[Nb] = S
        for j in range(Nb - 1, -1, -1):
            S = S @ maps.E(kinds[ref][j])
            if j in ends:
                suffix[j] = S
        for q, (a, b) in spans.items():
            W = prefix[a]
            for lab in kinds[q][a:b]:
                W = maps.E(lab) @ W
            F[q] = suffix[b] @ W
    return F, which, kinds, ref, spans, prefix, RP


def _solve_once(sysm, f0, F, beta, R, Q):
    from .monodromy import _ScaledState
    from .rigid import split_rigid_body

    mean = sysm.mean_system()
    split = split_rigid_body(mean)
    if split.count:
        raise ValueError(f"system: {split.count} rigid-body motion(s) in the mean system; "
                         "project them out first (a load would accelerate them)")
    st = _ScaledState(mean)
    centred = LocallyPerturbedSystem(mean, sysm.repeats, sysm.vectors,
                                     sysm.values - sysm.values.mean(axis=1, keepdims=True))
    n, m = st.n, 2 * st.n
    # forcing in the scaled state: [0; L^-1 f / s]; column 0 the constant load
    pats = np.vstack([f0[None, :], F])  # (1 + nf, n)
    B = np.zeros((m, pats.shape[0]))
    B[n:] = st.Li @ pats.T / st.s
    beta_rows = np.vstack([np.ones((1, sysm.knots)), beta])
    maps = _Maps(st, centred, beta_rows, B, Q)
    N, reps = sysm.knots, sysm.repeats
    Nb = N // reps
    m1 = m + 1
    # outputs on [x, x'] = [L^-T y1, s L^-T y2]
    Ra = np.zeros((R.shape[0], m1))
    Ra[:, :n] = R[:, :n] @ st.Li.T
    Ra[:, n:m] = st.s * (R[:, n:] @ st.Li.T)
    Fk, which, kinds, ref, spans, prefix, RP = _period_maps(maps, maps.labels, Nb, reps, Ra)
    Phi = np.eye(m1)
    for q in which:
        Phi = Fk[q] @ Phi
    y0 = np.append(np.linalg.solve(np.eye(m) - Phi[:m, :m], Phi[:m, m]), 1.0)
    Y = np.empty((m1, reps))  # state at the start of every base period
    y = y0
    for p, q in enumerate(which):
        Y[:, p] = y
        y = Fk[q] @ y
    closure = float(np.abs(y - y0).max() / max(np.abs(y0[:m]).max(), 1e-300))
    # outputs: reference-kind stretches from Ra P_j, the rest swept state by state
    out = np.einsum("jpm,mr->rjp", RP, Y)  # (reps, Nb, p)
    E0, G, SZ = maps.E0, maps.G, maps.SZ
    for p, q in enumerate(which):
        if q == ref:
            continue
        a = spans[q][0]
        y = prefix[a] @ Y[:, p]
        for j in range(a, Nb):
            out[p, j] = Ra @ y
            lab = kinds[q][j]
            y = E0 @ y + G @ (SZ[lab] @ y)
    info = {"intervals": int(maps.distinct), "base_period_kinds": int(len(kinds)),
            "closure": closure}
    return out.reshape(N, R.shape[0]), info


def local_periodic_response(system: LocallyPerturbedSystem, load, *, forcing_vectors=None,
                            forcing_values=None, rows=None, nodes: int = 3,
                            tol: float = 1e-6, max_harmonic: int | None = None
                            ) -> LocalPeriodicResponse:
    """Periodic steady state of ``M x'' + C x' + K(t) x = f_0 + sum_j F_j beta_j(t)``
    over the long period of a :class:`~floquet.localfault.LocallyPerturbedSystem`.

    Parameters
    ----------
    system : LocallyPerturbedSystem
        Without rigid-body motions; ``N`` knots over ``T``.
    load : array_like, shape (n,)
        Constant load ``f_0`` (force units of the system).
    forcing_vectors : array_like, shape (q, n), optional
        Patterns ``F_j``.
    forcing_values : array_like, shape (q, N), optional
        ``beta_j`` at the knots ``k T / N`` (periodic, linear in between).
    rows : array_like, shape (p, 2n), optional
        Outputs ``rows @ [x, x']`` (default all of ``x`` then ``x'``).
    nodes : int
        Gauss nodes ``Q`` per knot interval of the coarse solve (>= 2: the forcing is
        linear on an interval); the returned solve uses ``Q + 2``.
    tol : float
        Required ``error_estimate`` and ``aliasing_estimate``.
    max_harmonic : int, optional
        Harmonics ``k <= max_harmonic`` of ``1 / T`` judged by the estimates (default all
        the transform resolves, ``N // 4`` for the aliasing one).

    Returns
    -------
    LocalPeriodicResponse
    """
    if isinstance(nodes, bool) or not isinstance(nodes, int | np.integer) or nodes < 2:
        raise ValueError(f"nodes: expected an integer >= 2, got {nodes!r}")
    f0, F, beta, R = _check(system, load, forcing_vectors, forcing_values, rows)
    tic = time.perf_counter()
    N = system.knots
    kmax = N // 4 if max_harmonic is None else int(min(max_harmonic, N // 4))
    yc, _ = _solve_once(system, f0, F, beta, R, int(nodes))
    y, info = _solve_once(system, f0, F, beta, R, int(nodes) + 2)
    Yf = np.fft.rfft(y, axis=0) / N
    Yc = np.fft.rfft(yc, axis=0) / N
    Yh = np.fft.rfft(y[::2], axis=0) / (N // 2) if N % 2 == 0 else None
    # relative to the strongest harmonic k >= 1, not below FLOOR of the mean (a constant
    # output's harmonics are round-off)
    top = np.maximum(np.abs(Yf[1:kmax + 1]).max(axis=0), FLOOR * np.abs(Yf[0]))
    scale = np.where(top > 0, top, 1.0)
    err = float((np.abs(Yf[1:kmax + 1] - Yc[1:kmax + 1]).max(axis=0) / scale).max())
    alias = (float((np.abs(Yf[1:kmax + 1] - Yh[1:kmax + 1]).max(axis=0) / scale).max())
             if Yh is not None else float("nan"))
    ok = bool(err <= tol and alias <= tol)
    info.update(knots=int(N), nodes=(int(nodes), int(nodes) + 2), max_harmonic=int(kmax),
                state_size=2 * system.n + 1)
    msg = (f"periodic steady state at {N} knots over {system.period:.6g} s "
           f"({info['intervals']} distinct intervals, {info['base_period_kinds']} kinds of "
           f"base period): harmonics 1..{kmax} change by {err:.1e} of the strongest between "
           f"{nodes} and {nodes + 2} collocation nodes, by {alias:.1e} with every other knot "
           f"(aliasing)" + ("" if ok else f"; required <= {tol:g}"))
    t = np.arange(N) * (system.period / N)
    return LocalPeriodicResponse(t, y, yc, 1.0 / system.period, err, alias, float(tol), ok,
                                 msg, time.perf_counter() - tic, info)
