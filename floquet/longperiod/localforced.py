"""Periodic steady state of a locally perturbed system under a load, stiffness kept exact.

The forced counterpart of :mod:`floquet.longperiod.localfault`:

    M x'' + C x' + (K_b(t) + sum_i delta_i(t) w_i w_i^T) x = f_0 + sum_j F_j beta_j(t),

with the :class:`~floquet.longperiod.localfault.LocallyPerturbedSystem` ``K_b`` (harmonics,
period ``T_b``) and ``delta_i`` (piecewise linear on the uniform knot grid over ``T = N_rep
T_b``), a constant load ``f_0`` and, optionally, forcing patterns ``F_j`` whose amplitudes
``beta_j`` are piecewise linear on the same knots, or products of two such functions
(``forcing_factors``).  Nothing is expanded in a Fourier series.

Per knot interval the solution is an affine map ``y(t_{k+1}) = E_k y(t_k) + g_k`` of the state.
Both come from the exponential Gauss collocation of
:class:`floquet.longperiod._knots.Collocation` applied to the state augmented by a constant,
``[y, 1]``: the forcing is one more column of the low-rank time-varying part (``U``: the
patterns, ``V``: the constant), its amplitude at the ``Q`` Gauss nodes in the collocation
system.  A piecewise-linear ``beta`` is interpolated exactly by ``Q >= 2`` nodes (a product of
two by ``Q >= 3``), so the order stays ``2 Q``; the intervals with equal coefficients (base
phase, ``delta`` and the forcing at both ends) share one map, as in the Floquet route.

The periodic boundary value ``y(0) = Phi(T) y(0) + g`` is one linear solve; ``Phi`` and
``g`` are the ordered product of the maps.  Base periods of the same kind share their
product, and a kind that differs from the most frequent one only on a stretch of knots
(a fault window) costs that stretch: ``F = S_{j1} W P_{j0}`` with the prefix and suffix
products ``P``, ``S`` of the most frequent kind.  The state is then swept over the knots
(all base periods side by side) and the outputs ``rows @ [x, x']`` sampled at the ``N``
knots and the ``N`` interval midpoints; their discrete Fourier transform gives the
harmonics of ``1 / T``.

Error estimates: ``error_estimate``, the largest change of a harmonic between ``Q + 2``
(returned) and ``Q`` nodes relative to the output's strongest harmonic: the error of the
``Q``-node solve, an over-estimate of the returned one.  The change is not taken as the
difference of two solves (that difference is round-off where the outputs carry a large
mean: 1e-10 of the lines of a statically loaded gearbox, against 1e-12 for the
collocation) but propagated directly, to first order in the map differences (their size,
1e-10 and less, makes the second order negligible): ``d_{k+1} = E_k d_k + (E^Q_k - E_k)
y_k``, periodic, by the same maps and solve.  Round-off is not in it.
``aliasing_estimate``: the same change between the returned transform of the ``2 N``
samples (knots and interval midpoints, the midpoints by the maps over half an interval)
and that of the ``N`` knots alone (the aliasing of the returned transform is smaller).
``success`` when both are at most ``tol``.

Limits: as :mod:`floquet.longperiod.localfault` (diagonalisable mean state matrix, ``|lambda| h
<= 20``) and no rigid-body motions (a load would accelerate them): deflate first.  Cost: about
``2 N_b`` + (fault-window knots) products of ``(2n+1)`` matrices, two sweeps of the ``N`` knots
with ``2 N_rep`` columns, the collocation of the ``q`` distinct intervals at ``Q`` and ``Q + 2``
nodes (and ``Q + 2`` over half intervals, to the midpoints); memory ``8 q (3 Q + 4) (r + 1 +
n_f) (2n + 1)`` bytes for their factors (460 MB on the 63-DOF testbed with a cracked gear, ``q``
= 11670) plus the sampled outputs.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from floquet._propagate import ScaledState
from floquet.errors import ShapeError
from floquet.longperiod._knots import KEY_RTOL, Collocation, time_varying_factors
from floquet.longperiod.localfault import LocallyPerturbedSystem
from floquet.rigid import split_rigid_body

__all__ = ["LocalPeriodicResponse", "local_periodic_response"]

#: The estimates' scale is not below this fraction of an output's mean.
FLOOR = 1e-8

#: Largest accepted closure of the periodic boundary value (``|y(T) - y(0)| / |y(0)|``):
#: far above round-off, far below any estimate the result is judged by.
CLOSURE_TOL = 1e-8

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
        The same with ``Q`` nodes (to first order in the change of the maps).
    mid : ndarray, shape (N, p)
        Outputs at the interval midpoints ``(k + 1/2) T / N`` (``Q + 2`` nodes).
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
        ``closure``: the periodic boundary value's closure (relative; ``success`` needs it
        at most :data:`CLOSURE_TOL`), distinct intervals, kinds of base period, sizes.
        ``knots``, ``intervals`` (distinct), ``base_period_kinds``, ``nodes``,
        ``max_harmonic``, ``state_size``.
    """

    t: np.ndarray = field(repr=False)
    y: np.ndarray = field(repr=False)
    coarse: np.ndarray = field(repr=False)
    mid: np.ndarray = field(repr=False)
    fundamental_hz: float
    error_estimate: float
    aliasing_estimate: float
    tol: float
    success: bool
    message: str
    wall_time_s: float
    info: dict = field(repr=False)

    def samples(self) -> np.ndarray:
        """Outputs at the knots and the midpoints in time order, shape (2N, p), at
        ``k T / (2N)``."""
        out = np.empty((2 * self.y.shape[0], self.y.shape[1]))
        out[0::2], out[1::2] = self.y, self.mid
        return out

    def harmonics(self, coarse: bool = False) -> np.ndarray:
        """Fourier coefficients ``Y_k`` (coefficient of ``exp(+i k 2 pi t / T)``) of the
        outputs from the 2N samples, k = 0..N, shape (N + 1, p); a line's amplitude is
        ``2 |Y_k|``.  ``coarse``: k = 0..N/2 with ``Q`` nodes (the change of the knot
        samples' transform added)."""
        y = self.samples()
        Y = np.fft.rfft(y, axis=0) / y.shape[0]
        if not coarse:
            return Y
        N = self.y.shape[0]
        d = (np.fft.rfft(self.coarse, axis=0) - np.fft.rfft(self.y, axis=0)) / N
        return Y[:d.shape[0]] + d


def _check(system, load, forcing_vectors, forcing_values, rows, forcing_factors=None):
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
    c = np.ones_like(b)
    if forcing_factors is not None:
        if forcing_vectors is None:
            raise ValueError("forcing_factors: given without forcing_vectors/forcing_values")
        c = np.atleast_2d(np.asarray(forcing_factors, dtype=float))
        if c.shape != b.shape:
            raise ShapeError("forcing_factors", f"expected the shape of forcing_values "
                             f"{b.shape}, got {c.shape}")
    R = np.eye(2 * n) if rows is None else np.atleast_2d(np.asarray(rows, dtype=float))
    if R.shape[1] != 2 * n:
        raise ShapeError("rows", f"expected shape (p, {2 * n}) on [x, x'], got {R.shape}")
    for nm, a in (("load", f0), ("forcing_vectors", F), ("forcing_values", b),
                  ("forcing_factors", c), ("rows", R)):
        if not np.isfinite(a).all():
            raise ValueError(f"{nm}: expected finite numbers")
    return f0, F, b, c, R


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
    """The affine knot-interval maps, ``E_k = E0 + G SZ_k`` on the augmented scaled state
    ``[y_s, 1]``: the distinct intervals (``labels`` (N,) into them) once, the factors per
    number of nodes (:meth:`build`)."""

    def __init__(self, st, sysm, beta_rows, factor_rows, B):
        m = 2 * st.n
        N = sysm.knots
        Nb = N // sysm.repeats
        self.h = sysm.period / N
        self.r = sysm.vectors.shape[0]
        U, V, f = time_varying_factors(st, sysm.vectors)
        self.f = f
        self.nf = B.shape[1]
        self.ru = U.shape[1]
        ri, ro = U.shape[1] + self.nf, V.shape[1] + 1
        m1 = m + 1
        self.A0 = np.zeros((m1, m1))
        self.A0[:m, :m] = f.A0
        self.U = np.zeros((m1, ri))
        self.U[:m, :U.shape[1]] = U
        self.U[:m, U.shape[1]:] = B
        self.V = np.zeros((m1, ro))
        self.V[:m, :V.shape[1]] = V
        self.V[m, -1] = 1.0
        # distinct intervals: base phase, delta and beta at both ends
        d = _rounded(sysm.values)
        bt = _rounded(beta_rows)
        ct = _rounded(factor_rows)
        k = np.arange(N)
        key = np.column_stack([k % Nb, d.T, np.roll(d, -1, axis=1).T, bt.T,
                               np.roll(bt, -1, axis=1).T, ct.T, np.roll(ct, -1, axis=1).T])
        self.keys, labels = np.unique(key, axis=0, return_inverse=True)
        self.labels = labels.ravel()
        self.distinct = len(self.keys)

    def build(self, Q, length: float = 1.0):
        """``E0`` (m1, m1), ``G`` (m1, Q ri), ``SZ`` (q, Q ri, m1) for ``Q`` nodes; with
        ``length`` < 1 the maps over the first ``length`` of each interval."""
        f, h, r, nf, ru = self.f, self.h, self.r, self.nf, self.ru
        r1, r2 = f.rank
        ri, ro = self.U.shape[1], self.V.shape[1]
        col = Collocation(self.A0, self.U, self.V, h * length, Q)
        q = self.distinct
        SZ = np.empty((q, Q * ri, self.A0.shape[0]))
        for a in range(0, q, CHUNK):
            kk = self.keys[a:a + CHUNK]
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
            b0, b1, c0, c1 = (kk[:, 1 + 2 * r + i * nf:1 + 2 * r + (i + 1) * nf]
                              for i in range(4))
            S[:, :, ru:, -1] = ((b0[:, None, :] + (b1 - b0)[:, None, :] * frac)
                                * (c0[:, None, :] + (c1 - c0)[:, None, :] * frac))
            SZ[a:a + P] = self._factors(col, S)
        return col.E0, col.G, SZ

    @staticmethod
    def _factors(col, S):
        """``S Z`` (P, Q ri, m1) of the collocation
        (:meth:`floquet.longperiod._knots.Collocation.propagators` without forming
        ``E0 + G S Z``)."""
        P, Q, ri, ro = S.shape
        KS = np.einsum("pqab,nqbc->npqac", col.K, S)
        Mb = -KS.transpose(0, 1, 3, 2, 4).reshape(P, Q * ro, Q * ro)
        Mb[:, np.arange(Q * ro), np.arange(Q * ro)] += 1.0
        Z = np.linalg.solve(Mb, np.broadcast_to(col.B, (P, *col.B.shape)))
        return np.einsum("nqab,nqbm->nqam", S, Z.reshape(P, Q, ro, -1)).reshape(P, Q * ri, -1)


def _period_maps(E, labels, Nb, repeats, m1):
    """Affine base-period maps (augmented, (m1, m1)) of each kind of base period; ``E(lab)``
    forms a knot-interval map.  Returns ``F`` (kind -> map) and ``which`` (the kind of
    every base period).  A kind differing from the most frequent one (``ref``) only on
    ``[a, b)`` costs that stretch: ``F = S_b W P_a`` with ``ref``'s prefix and suffix
    products."""
    periods = labels.reshape(repeats, Nb)
    kinds, which, counts = np.unique(periods, axis=0, return_inverse=True,
                                     return_counts=True)
    which = which.ravel()
    ref = int(np.argmax(counts))
    spans = {}
    for q in range(len(kinds)):
        if q != ref:
            diff = np.flatnonzero(kinds[q] != kinds[ref])
            spans[q] = (int(diff[0]), int(diff[-1]) + 1)
    starts = {a for a, _ in spans.values()}
    ends = {b for _, b in spans.values()}
    prefix, suffix = {}, {}
    Phi = np.eye(m1)
    for j, lab in enumerate(kinds[ref]):
        if j in starts:
            prefix[j] = Phi
        Phi = E(lab) @ Phi
    F = {ref: Phi}
    if spans:
        S = np.eye(m1)
        if Nb in ends:
            suffix[Nb] = S
        for j in range(Nb - 1, -1, -1):
            S = S @ E(kinds[ref][j])
            if j in ends:
                suffix[j] = S
        for q, (a, b) in spans.items():
            W = prefix[a]
            for lab in kinds[q][a:b]:
                W = E(lab) @ W
            F[q] = suffix[b] @ W
    return F, which, len(kinds)


def _sweep(fine, coarse, labs, Y, D, Ra=None, half=None):
    """All base periods side by side over their ``Nb`` knots: the states ``Y`` (m1, reps)
    by the fine maps, and ``D`` (m1, reps), the first-order change of the state from the
    fine to the coarse maps, ``D <- E D + (E_c - E) Y``.  Returns the end values and, with
    ``Ra`` and the ``half`` maps (to the interval midpoints), the outputs (reps, Nb, p) of
    ``Y`` and of ``D`` at every knot and of ``Y`` at every midpoint."""
    E0, G, SZ = fine
    _, Gc, SZc = coarse
    reps, Nb = labs.shape
    outs = tuple(np.empty((reps, Nb, Ra.shape[0])) for _ in range(3)) \
        if Ra is not None else None
    for j in range(Nb):
        col = labs[:, j]
        common = np.bincount(col).argmax()
        if outs is not None:
            outs[0][:, j] = (Ra @ Y).T
            outs[1][:, j] = (Ra @ D).T
            E0h, Gh, SZh = half
            SYh = SZh[common] @ Y
            for p in np.flatnonzero(col != common):
                SYh[:, p] = SZh[col[p]] @ Y[:, p]
            outs[2][:, j] = (Ra @ (E0h @ Y + Gh @ SYh)).T
        YD = np.hstack([Y, D])
        SYD = SZ[common] @ YD
        SYc = SZc[common] @ Y
        for p in np.flatnonzero(col != common):
            SYD[:, [p, reps + p]] = SZ[col[p]] @ YD[:, [p, reps + p]]
            SYc[:, p] = SZc[col[p]] @ Y[:, p]
        YD = E0 @ YD + G @ SYD
        Y = YD[:, :reps]
        D = YD[:, reps:] + Gc @ SYc - G @ SYD[:, :reps]
    return Y, D, outs


def _solve(sysm, f0, F, beta, factors, R, Q):
    """Outputs at the knots (N, p) with ``Q + 2`` nodes and their first-order change to
    ``Q`` nodes, and info."""
    mean = sysm.mean_system()
    split = split_rigid_body(mean)
    if split.count:
        raise ValueError(f"system: {split.count} rigid-body motion(s) in the mean system; "
                         "project them out first (a load would accelerate them)")
    st = ScaledState(mean)
    centred = sysm.centred()
    n, m = st.n, 2 * st.n
    m1 = m + 1
    # forcing in the scaled state: [0; L^-1 f / s]; column 0 the constant load
    pats = np.vstack([f0[None, :], F])  # (1 + nf, n)
    B = np.zeros((m, pats.shape[0]))
    B[n:] = st.Li @ pats.T / st.s
    one = np.ones((1, sysm.knots))
    maps = _Maps(st, centred, np.vstack([one, beta]), np.vstack([one, factors]), B)
    fine, coarse = maps.build(Q + 2), maps.build(Q)
    E0, G, SZ = fine
    N, reps = sysm.knots, sysm.repeats
    Nb = N // reps
    Fk, which, nkinds = _period_maps(lambda lab: E0 + G @ SZ[lab], maps.labels, Nb, reps,
                                     m1)
    Phi = np.eye(m1)
    for q in which:
        Phi = Fk[q] @ Phi
    lu = scipy.linalg.lu_factor(np.eye(m) - Phi[:m, :m])
    y0 = np.append(scipy.linalg.lu_solve(lu, Phi[:m, m]), 1.0)
    Y = np.empty((m1, reps))  # state at the start of every base period
    y = y0
    for p, q in enumerate(which):
        Y[:, p] = y
        y = Fk[q] @ y
    closure = float(np.abs(y - y0).max() / max(np.abs(y0[:m]).max(), 1e-300))
    labs = maps.labels.reshape(reps, Nb)
    # the change to Q nodes: per base period from zero, then the periodic starts
    _, d, _ = _sweep(fine, coarse, labs, Y, np.zeros((m1, reps)))
    delta = np.zeros(m1)
    for p, q in enumerate(which):
        delta = Fk[q] @ delta + d[:, p]
    D = np.empty((m1, reps))
    delta = np.append(scipy.linalg.lu_solve(lu, delta[:m]), 0.0)
    for p, q in enumerate(which):
        D[:, p] = delta
        delta = Fk[q] @ delta + d[:, p]
    # outputs on [x, x'] = [L^-T y1, s L^-T y2]
    Ra = np.zeros((R.shape[0], m1))
    Ra[:, :n] = R[:, :n] @ st.Li.T
    Ra[:, n:m] = st.s * (R[:, n:] @ st.Li.T)
    half = maps.build(Q + 2, 0.5)
    _, _, (out, dout, mid) = _sweep(fine, coarse, labs, Y, D, Ra, half)
    info = {"intervals": int(maps.distinct), "base_period_kinds": int(nkinds),
            "closure": closure}
    return out.reshape(N, -1), dout.reshape(N, -1), mid.reshape(N, -1), info


def local_periodic_response(system: LocallyPerturbedSystem, load, *, forcing_vectors=None,
                            forcing_values=None, forcing_factors=None, rows=None,
                            nodes: int = 3,
                            tol: float = 1e-6, max_harmonic: int | None = None
                            ) -> LocalPeriodicResponse:
    """Periodic steady state of ``M x'' + C x' + K(t) x = f_0 + sum_j F_j beta_j(t)``
    over the long period of a :class:`~floquet.longperiod.localfault.LocallyPerturbedSystem`.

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
    forcing_factors : array_like, shape (q, N), optional
        A second piecewise-linear factor ``c_j`` on the knots: the amplitude is then
        ``beta_j(t) c_j(t)``, quadratic on each interval (a stiffness times a
        transmission error), interpolated exactly by ``Q >= 3`` nodes.
    rows : array_like, shape (p, 2n), optional
        Outputs ``rows @ [x, x']`` (default all of ``x`` then ``x'``).
    nodes : int
        Gauss nodes ``Q`` per knot interval of the coarse solve (>= 2: the forcing is
        linear on an interval); the returned solve uses ``Q + 2``.
    tol : float
        Required ``error_estimate`` and ``aliasing_estimate``.
    max_harmonic : int, optional
        Harmonics ``k <= max_harmonic`` of ``1 / T`` judged by the estimates (default and
        at most ``N // 4``).

    Returns
    -------
    LocalPeriodicResponse
    """
    if isinstance(nodes, bool) or not isinstance(nodes, int | np.integer) or nodes < 2:
        raise ValueError(f"nodes: expected an integer >= 2, got {nodes!r}")
    f0, F, beta, factors, R = _check(system, load, forcing_vectors, forcing_values, rows,
                                     forcing_factors)
    if forcing_factors is not None and nodes < 3:
        raise ValueError(f"nodes: expected >= 3 with forcing_factors (a product of two "
                         f"linear functions per interval), got {nodes!r}")
    tic = time.perf_counter()
    N = system.knots
    kmax = N // 4 if max_harmonic is None else int(min(max_harmonic, N // 4))
    y, dy, mid, info = _solve(system, f0, F, beta, factors, R, int(nodes))
    yc = y + dy
    t = np.arange(N) * (system.period / N)
    res = LocalPeriodicResponse(t, y, yc, mid, 1.0 / system.period, 0.0, 0.0, float(tol),
                                False, "", 0.0, info)
    Yf = res.harmonics()  # 2N points
    Yc = res.harmonics(coarse=True)
    Yh = np.fft.rfft(y, axis=0) / N  # the knots alone
    # relative to the strongest harmonic k >= 1, not below FLOOR of the mean (a constant
    # output's harmonics are round-off)
    top = np.maximum(np.abs(Yf[1:kmax + 1]).max(axis=0), FLOOR * np.abs(Yf[0]))
    scale = np.where(top > 0, top, 1.0)
    err = float((np.abs(Yf[1:kmax + 1] - Yc[1:kmax + 1]).max(axis=0) / scale).max())
    alias = float((np.abs(Yf[1:kmax + 1] - Yh[1:kmax + 1]).max(axis=0) / scale).max())
    # the periodic boundary value solved: its closure (the state after one period minus
    # the start, relative to the start) is round-off times the conditioning of I - Phi
    closure = float(info["closure"])
    ok = bool(err <= tol and alias <= tol and closure <= CLOSURE_TOL)
    info.update(knots=int(N), nodes=(int(nodes), int(nodes) + 2), max_harmonic=int(kmax),
                state_size=2 * system.n + 1)
    msg = (f"periodic steady state at {N} knots over {system.period:.6g} s "
           f"({info['intervals']} distinct intervals, {info['base_period_kinds']} kinds of "
           f"base period): harmonics 1..{kmax} change by {err:.1e} of the strongest between "
           f"{nodes} and {nodes + 2} collocation nodes, by {alias:.1e} without the interval "
           f"midpoints (aliasing); periodicity closure {closure:.1e}"
           + ("" if ok else f"; required <= {tol:g} (closure <= {CLOSURE_TOL:g})"))
    return dataclasses.replace(res, error_estimate=err, aliasing_estimate=alias, success=ok,
                               message=msg, wall_time_s=time.perf_counter() - tic)
