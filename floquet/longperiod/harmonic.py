"""Long periods: periodic steady states and Floquet exponents when the common period is long.

A gear fault makes the stiffness periodic in the faulty gear's revolution, so the common
fundamental of a gearbox drops from the mesh frequencies' gcd (182.4 Hz for the testbed) to
that of the shaft and mesh frequencies (5.7 Hz): thousands of harmonics up to the top mode.
Two tools for such systems, neither tied to gearboxes:

:func:`lowrank_periodic_response`
    The periodic steady state of ``M x'' + C x' + (K + sum_i dk_i(t) w_i w_i^T) x = f(t)``
    (low-rank periodic stiffness: one rank-one term per mesh) by harmonic balance in the
    unknown deflections ``u_i = w_i . x`` only.  With ``A_k = K - (k W)^2 M + i k W C``,
    ``G_k = W A_k^-1 W^T`` (m x m) and ``F = dk * u`` (convolution of the Fourier
    coefficients), harmonic k reads ``u_k + G_k F_k = W A_k^-1 f_k``: an ``m (2H + 1)``
    system solved by GMRES with FFT convolutions (never forming the dense Hill matrix),
    then ``x_k = A_k^-1 (f_k - W^T F_k)``.  The harmonic-balance residual of the truncated
    equations is returned; truncation in H is the caller's to check (result at H and 2H).
:func:`long_period_monodromy`
    The Floquet exponents over the long period from the monodromy matrix and an error
    estimate from a second solve at a 100 x tighter tolerance.  With ``intervals`` the
    period is cut into that many equal sub-intervals; those whose coefficients are equal
    (:func:`sub_interval_labels`: detected from sampled coefficients, or declared by the
    caller and then checked the same way) are integrated once, and the monodromy is the
    ordered product of the distinct propagators, runs of equal ones by repeated squaring
    (:func:`repeated_product`).

Where the repetition applies: a finite Fourier series equal on two sub-intervals is equal
everywhere (it is analytic), so a system given by harmonics repeats exactly only when its
true period is shorter, and to round-off only when its series has converged (a smooth,
local variation).  A local fault with sharp features over a long period (a cracked tooth
meshing once per revolution) repeats in its exact, function-defined coefficients
(:meth:`floquet.PeriodicSystem.from_function`), not in a series truncated at a few kHz:
the truncation spreads the fault over the whole period (Gibbs tails; 1e-4 of the mesh
stiffness for the faulted testbed).  The detection says so (the sub-intervals come out
distinct) and the route is then the plain sub-interval batching.  The exact coefficients
do not pay for the testbed either: its mesh stiffness is interpolated linearly between 256
samples per mesh cycle, and DOP853 through those kinks converges at first order (measured
on the reduced default model, 7 distinct of 32 sub-intervals: multipliers agree only to
9.5e-6 between rtol 1e-8 and 1e-10, in 189 s under load).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse.linalg as spla

from floquet._propagate import ScaledState, sub_interval_propagators
from floquet.hill import match_exponents
from floquet.monodromy import monodromy, monodromy_result
from floquet.result import STABLE_TOL
from floquet.resultstyle import ResultFields
from floquet.rigid import split_rigid_body

__all__ = [
    "LowRankResponse",
    "lowrank_periodic_response",
    "Repetition",
    "sub_interval_labels",
    "repeated_product",
    "LongPeriodFloquet",
    "long_period_monodromy",
]


@dataclass(frozen=True)
class LowRankResponse:
    """Periodic steady state in harmonics of ``omega``.

    Attributes
    ----------
    harmonics : (2H+1,) int array, -H..H
    X : (2H+1, n) complex array
        ``x(t) = sum_k X[k] exp(i k omega t)``.
    U : (2H+1, m) complex array
        Deflections ``u_i = w_i . x``.
    omega : float, rad/s
    residual : float
        Relative residual of the harmonic-balance equations.
    success : bool
    message : str
    """

    harmonics: np.ndarray
    X: np.ndarray
    U: np.ndarray
    omega: float
    residual: float
    success: bool
    message: str
    iterations: int = 0
    wall_time_s: float = 0.0

    def at(self, t, rows=None, derivative: int = 0) -> np.ndarray:
        """``x(t)`` (or ``rows @ x``; ``derivative`` 1 or 2 for velocity/acceleration):
        shape (len(t), n or n_rows), real."""
        t = np.atleast_1d(np.asarray(t, float))
        X = self.X if rows is None else self.X @ np.asarray(rows).T
        fac = (1j * self.harmonics * self.omega) ** derivative
        Y = fac[:, None] * X
        if t.size > 2:
            dt = t[1] - t[0]
            P = 2 * np.pi / (self.omega * dt) if dt > 0 else 0.0
            uniform = np.allclose(np.diff(t), dt, rtol=1e-12, atol=0.0)
            if uniform and P >= 1 and abs(P - round(P)) < 1e-9 * P:
                # samples on a grid of P per period: fold the harmonics into P bins, one FFT
                P = int(round(P))
                Yf = np.zeros((P, Y.shape[1]), complex)
                np.add.at(Yf, self.harmonics % P, Y * np.exp(1j * self.harmonics * self.omega
                                                             * t[0])[:, None])
                y = np.fft.ifft(Yf, axis=0) * P
                return np.real(y[np.arange(t.size) % P])
        E = np.exp(1j * np.outer(t, self.harmonics * self.omega))
        return np.real(E @ Y)

    def line_amplitudes(self, rows, derivative: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Frequencies (Hz, k >= 0) and single-sided amplitudes of ``rows @ x`` (or its
        derivatives): shapes (H+1,) and (H+1, n_rows)."""
        rows = np.atleast_2d(np.asarray(rows))
        fac = (1j * self.harmonics * self.omega) ** derivative
        Y = (fac[:, None] * self.X) @ rows.T
        H = (self.harmonics.size - 1) // 2
        amp = np.abs(Y[H:]).copy()
        amp[1:] *= 2
        return self.harmonics[H:] * self.omega / (2 * np.pi), amp


def lowrank_periodic_response(M, C, K, W, dk, omega: float, load, *, rtol: float = 1e-10,
                              maxiter: int = 400) -> LowRankResponse:
    """Periodic steady state of a system with low-rank periodic stiffness.

    Parameters
    ----------
    M, C, K : (n, n) arrays
        Mass, damping and the mean stiffness (including the mean of every rank-one term).
    W : (m, n) array
        Rank-one directions ``w_i`` (rows).
    dk : (m, 2H+1) complex array
        Fourier coefficients ``c_{i,j}``, j = -2H..2H of ``dk_i(t) = sum_j c_ij exp(i j w t)``
        (shape (m, 4H+1)); j = 0 should be 0 (mean in ``K``).  The response has harmonics
        -H..H.
    omega : float
        Fundamental (rad/s).
    load : dict {k: (n,) complex}
        Forcing harmonics ``f_k`` (k >= 0; the negative ones are the conjugates); e.g.
        ``{0: f}`` for a static load.

    Returns
    -------
    LowRankResponse
    """
    tic = time.perf_counter()
    M, C, K, W = (np.asarray(a, float) for a in (M, C, K, W))
    n = M.shape[0]
    m = W.shape[0]
    dk = np.atleast_2d(np.asarray(dk, complex))
    if dk.shape[0] != m or dk.shape[1] % 4 != 1:
        raise ValueError(f"dk: expected shape (m, 4H+1) with m = {m}, got {dk.shape}")
    H = (dk.shape[1] - 1) // 4
    ks = np.arange(-H, H + 1)
    F = np.zeros((2 * H + 1, n), complex)
    for k, fk in load.items():
        k = int(k)
        if abs(k) > H:
            continue
        F[k + H] += np.asarray(fk, complex)
        if k:
            F[-k + H] += np.conj(np.asarray(fk, complex))
    # A_k^-1 [W^T, f_k] for k >= 0, conjugates for k < 0 (real M, C, K)
    kp = np.arange(0, H + 1)
    w = kp * omega
    A = K[None] - (w**2)[:, None, None] * M[None] + 1j * w[:, None, None] * C[None]
    rhs = np.concatenate([np.broadcast_to(W.T, (H + 1, n, m)),
                          F[H:, :, None]], axis=2)
    sol = np.linalg.solve(A, rhs.astype(complex))  # (H+1, n, m+1)
    sol_all = np.concatenate([np.conj(sol[:0:-1]), sol], axis=0)  # k = -H..H
    # the forcing column of negative k: A_{-k}^-1 conj(f_k) = conj(A_k^-1 f_k): consistent
    AiWt = sol_all[:, :, :m]  # (2H+1, n, m)
    Aif = sol_all[:, :, m]  # (2H+1, n)
    G = np.einsum("in,knj->kij", W, AiWt)  # (2H+1, m, m)
    b = np.einsum("in,kn->ki", W, Aif)  # (2H+1, m)
    N = 1 << int(np.ceil(np.log2(4 * H + 2)))
    # dk on the grid: c_j at FFT index j mod N
    Dk = np.zeros((m, N), complex)
    jj = np.arange(-2 * H, 2 * H + 1)
    Dk[:, jj % N] = dk
    dk_t = np.fft.ifft(Dk, axis=1) * N  # dk_i(t_s)

    def conv(U):  # U (2H+1, m) -> (dk * u)_k, |k| <= H, exact for the truncated series
        Ug = np.zeros((m, N), complex)
        Ug[:, ks % N] = U.T
        ut = np.fft.ifft(Ug, axis=1) * N
        P = np.fft.fft(dk_t * ut, axis=1) / N
        return P[:, ks % N].T

    def matvec(v):
        U = v.reshape(2 * H + 1, m)
        return (U + np.einsum("kij,kj->ki", G, conv(U))).ravel()

    op = spla.LinearOperator((m * (2 * H + 1),) * 2, matvec=matvec, dtype=complex)
    count = [0]

    def cb(_):
        count[0] += 1

    u, info = spla.gmres(op, b.ravel(), rtol=rtol, atol=0.0, restart=200, maxiter=maxiter,
                         callback=cb, callback_type="pr_norm")
    U = u.reshape(2 * H + 1, m)
    res = float(np.linalg.norm(matvec(u) - b.ravel()) / max(np.linalg.norm(b), 1e-300))
    Fk = conv(U)
    X = Aif - np.einsum("knj,kj->kn", AiWt, Fk)
    ok = info == 0 and res <= 10 * rtol
    msg = (f"GMRES converged, residual {res:.2e}" if ok else
           f"GMRES did not converge (info {info}, residual {res:.2e})")
    return LowRankResponse(ks, X, U, float(omega), res, bool(ok), msg, count[0],
                           time.perf_counter() - tic)



# --------------------------------------------------------------------------- repetition
@dataclass(frozen=True)
class Repetition:
    """Sub-intervals of the period with equal coefficients.

    Attributes
    ----------
    labels : (P,) int array
        ``labels[p]`` is the first sub-interval whose coefficients equal those of ``p``
        (``labels[p] == p`` for the first of each kind).
    distinct : (d,) int array
        The sub-intervals to integrate (``labels`` values, ascending).
    difference : float
        Largest sampled coefficient difference within a group (Frobenius norm relative to
        the largest coefficient entry; 0 for exact repetition, round-off for equal
        functions).
    separation : float
        Smallest sampled difference between two distinct kinds (inf when one kind).
    rtol : float
        Threshold of "equal".
    samples : int
        Sample times per sub-interval.
    """

    labels: np.ndarray
    distinct: np.ndarray
    difference: float
    separation: float
    rtol: float
    samples: int

    @property
    def n_intervals(self) -> int:
        return int(self.labels.size)


def _sample_times(P: int, h: float, samples: int) -> np.ndarray:
    """(P, S) sample times: the same offsets in every sub-interval, spread by the golden
    ratio (not on a regular grid: breakpoints of a piecewise coefficient at regular
    fractions of the sub-interval are not all missed)."""
    off = np.mod(0.5 + np.arange(samples) * 0.6180339887498949, 1.0)
    return (np.arange(P)[:, None] + off[None, :]) * h


def _coefficient_samples(system, t: np.ndarray) -> np.ndarray:
    """Coordinates of K(t) and C(t) at times ``t`` (any shape): array (*t.shape, q) whose
    Euclidean distances are the Frobenius distances of the stacked [K, C] (K and C each
    divided by its largest entry).  A system given by harmonics is evaluated in the
    orthonormal basis of its coefficient blocks (an SVD: a few coordinates for a low-rank
    variation), other systems entry by entry."""
    flat = t.ravel()
    n = system.n
    parts = []
    if system.K_function is None and system.C_function is None and not system.is_piecewise:
        for harm in (system.K_harmonics, system.C_harmonics):
            js = [j for j in sorted(harm) if j >= 0]
            # K(t) = K_0 + sum_{j > 0} 2 (Re K_j cos(j w t) - Im K_j sin(j w t))
            rows = [np.real(harm[0]).ravel()] if 0 in harm else []
            trig = [np.ones_like(flat)] if 0 in harm else []
            for j in js:
                if j == 0:
                    continue
                rows += [2 * np.real(harm[j]).ravel(), -2 * np.imag(harm[j]).ravel()]
                th = j * system.omega * flat
                trig += [np.cos(th), np.sin(th)]
            R = np.array(rows)
            scale = max(float(np.abs(R).max(initial=0.0)), 1e-300)
            u, sv, _ = np.linalg.svd(R / scale, full_matrices=False)
            keep = sv > 1e-15 * max(sv.max(initial=0.0), 1e-300)
            # K(t) / scale = g(t) R / scale = (g(t) u sv) v^T with orthonormal v
            parts.append(np.array(trig).T @ (u[:, keep] * sv[keep]))
    else:
        X = np.array([[system.K_at(tk), system.C_at(tk)] for tk in flat])  # (N, 2, n, n)
        for k in range(2):
            scale = max(float(np.abs(X[:, k]).max(initial=0.0)), 1e-300)
            parts.append(X[:, k].reshape(flat.size, n * n) / scale)
    return np.concatenate(parts, axis=1).reshape(*t.shape, -1)


def sub_interval_labels(system, intervals: int, *, labels=None, rtol: float = 1e-10,
                        samples: int = 64) -> Repetition:
    """Which of the ``intervals`` equal sub-intervals of the period have equal coefficients.

    The stiffness and damping are sampled at ``samples`` times of each sub-interval (the
    same offsets in each); two sub-intervals are equal when at every sample the Frobenius
    norm of the difference of K (and of C), divided by the largest entry of K (of C), is at
    most ``rtol``.  Between the samples nothing is seen: a difference confined between two
    samples passes (raise ``samples``; a declared repetition is checked the same way).
    Measured on the faulted testbed's exact (interpolated) mesh stiffness: 64 samples per
    sub-interval miss a fault that touches only the end of one, 256 find all 9 kinds;
    round-off of the mesh phases at the stiffness steps differs by ~1e-12 between equal
    sub-intervals, hence the default ``rtol`` 1e-10.  Where the repetition is known (the
    faulty teeth), declare it.

    Parameters
    ----------
    system : PeriodicSystem
    intervals : int
        Number of sub-intervals ``P`` (the period ``T`` is cut into ``T / P`` each).
    labels : array_like of int, shape (P,), optional
        Declared repetition: ``labels[p]`` a sub-interval with the same coefficients as
        ``p`` (a label ``q`` must have ``labels[q] == q``).  Checked like a detected one;
        a wrong declaration raises ValueError naming the sub-interval.
    rtol : float
    samples : int

    Returns
    -------
    Repetition
    """
    if isinstance(intervals, bool) or not isinstance(intervals, int | np.integer) or (
            intervals < 1):
        raise ValueError(f"intervals: expected an integer >= 1, got {intervals!r}")
    P = int(intervals)
    S = int(samples)
    if S < 1:
        raise ValueError(f"samples: expected an integer >= 1, got {samples!r}")
    h = system.period / P
    X = _coefficient_samples(system, _sample_times(P, h, S))  # (P, S, q)

    def diff(p, q):
        return float(np.linalg.norm(X[p] - X[q], axis=-1).max())

    if labels is not None:
        lab = np.asarray(labels)
        if lab.shape != (P,) or not np.issubdtype(lab.dtype, np.integer):
            raise ValueError(f"labels: expected {P} integers (one per sub-interval), got "
                             f"{np.shape(labels)}")
        lab = lab.astype(int)
        if lab.min() < 0 or lab.max() >= P or np.any(lab[lab] != lab):
            raise ValueError("labels: each label must be a sub-interval 0..P-1 labelled "
                             "by itself")
        worst = 0.0
        for p in range(P):
            if lab[p] != p:
                d = diff(p, lab[p])
                if d > rtol:
                    raise ValueError(
                        f"labels[{p}] = {lab[p]}: the coefficients of sub-intervals {p} "
                        f"and {lab[p]} differ by {d:.2e} (relative), above rtol = {rtol:g}")
                worst = max(worst, d)
        reps = np.unique(lab)
    else:
        lab = np.empty(P, dtype=int)
        reps_l: list[int] = []
        worst = 0.0
        for p in range(P):
            for q in reps_l:
                d = diff(p, q)
                if d <= rtol:
                    lab[p] = q
                    worst = max(worst, d)
                    break
            else:
                lab[p] = p
                reps_l.append(p)
        reps = np.array(reps_l, dtype=int)
    sep = min((diff(a, b) for i, a in enumerate(reps) for b in reps[i + 1:]),
              default=float("inf"))
    lab.setflags(write=False)
    return Repetition(lab, reps, float(worst), float(sep), float(rtol), S)


def repeated_product(propagators, labels) -> np.ndarray:
    """``E[labels[P-1]] ... E[labels[1]] E[labels[0]]`` with runs of equal labels raised to
    their power by repeated squaring (:func:`numpy.linalg.matrix_power`).

    Parameters
    ----------
    propagators : mapping label -> (m, m) array
    labels : (P,) int array, in time order

    Returns
    -------
    (m, m) array
    """
    labels = [int(v) for v in labels]
    m = np.asarray(propagators[labels[0]]).shape[0]
    Phi = np.eye(m)
    i = 0
    while i < len(labels):
        j = i
        while j + 1 < len(labels) and labels[j + 1] == labels[i]:
            j += 1
        E = np.asarray(propagators[labels[i]])
        Phi = (np.linalg.matrix_power(E, j - i + 1) if j > i else E) @ Phi
        i = j + 1
    return Phi


# --------------------------------------------------------------------------- Floquet
@dataclass(frozen=True, repr=False)
class LongPeriodFloquet(ResultFields):
    """Floquet exponents over a long period with an error estimate.

    ``error_estimate``: max over the determined multipliers of ``|mu - mu_ref|`` between
    the solve at ``rtol`` and the reference at ``rtol / 100`` (matched one-to-one): the
    error of the looser solve, so (the method converging) a bound of the error of the
    reference result ``result``; NaN when the two determine different numbers of
    multipliers.  Multipliers below round-off of the largest (heavily damped modes over a
    long period) are NaN in ``result`` (its ``unreliable``): their exponents need
    :func:`floquet.hill`.  ``success`` when the estimate is at most ``tol``.
    ``repetition``: the sub-intervals found equal (None without ``intervals``).
    """

    result: object  # FloquetResult of the tighter solve
    coarse: object
    error_estimate: float
    tol: float
    success: bool
    message: str
    wall_time_s: float
    repetition: Repetition | None = None

    UNITS = {"error_estimate": "-", "tol": "-", "wall_time_s": "s"}
    DESCRIPTIONS = {"error_estimate": "max |mu - mu_ref| of the determined multipliers"}


def _repeated_monodromy(system, rep: Repetition, rtol: float, atol: float, unfold,
                        rigid_body: str, stable_tol: float):
    """FloquetResult of the monodromy assembled from the distinct sub-intervals."""
    note, r = "", 0
    system_e = system
    if rigid_body == "deflate":
        split = split_rigid_body(system)
        system_e, r, note = split.system, split.count, split.note
    st = ScaledState(system_e)
    h = system.period / rep.n_intervals
    E, info = sub_interval_propagators(st, rep.distinct * h, h, rtol, atol)
    if E is None:
        Phi = None
    else:
        Phi = repeated_product(dict(zip(rep.distinct.tolist(), E, strict=True)), rep.labels)
    info["repetition"] = {"intervals": rep.n_intervals, "distinct": int(rep.distinct.size),
                          "difference": rep.difference}
    return monodromy_result(system, system_e, st, Phi, info, r, note, unfold, stable_tol)


def long_period_monodromy(system, *, tol: float = 1e-8, rtol: float = 1e-9,
                          n_steps: int | None = None, intervals: int | None = None,
                          labels=None, repeat_rtol: float = 1e-10,
                          repeat_samples: int = 64, **kw) -> LongPeriodFloquet:
    """Monodromy-matrix Floquet exponents over the (long) period of ``system`` with an error
    estimate from a second solve at ``rtol / 100``.

    Parameters
    ----------
    system : PeriodicSystem
    tol : float
        Required error estimate of the multipliers (absolute; they are O(1)).
    rtol : float
        Integration tolerance of the first solve (atol ``rtol / 100`` unless given in
        ``kw``); the reference runs at ``rtol / 100``.
    n_steps : int, optional
        Without ``intervals``: the sub-intervals of :func:`floquet.monodromy`'s batched
        route (default about one per period of the highest harmonic, at least 64).
    intervals : int, optional
        Cut the period into ``intervals`` sub-intervals and integrate only the distinct
        ones (:func:`sub_interval_labels`, threshold ``repeat_rtol``, ``repeat_samples``
        per sub-interval; ``labels`` declares the repetition instead, checked the same
        way).  When none repeats, a system given by harmonics takes the plain batched
        route with ``n_steps`` sub-intervals.
    **kw
        ``atol``, ``unfold``, ``rigid_body``, ``stable_tol`` as in
        :func:`floquet.monodromy`.

    Returns
    -------
    LongPeriodFloquet
    """
    tic = time.perf_counter()
    atol = kw.pop("atol", None)
    rep = None
    if intervals is not None:
        rep = sub_interval_labels(system, intervals, labels=labels, rtol=repeat_rtol,
                                  samples=repeat_samples)
    by_harmonics = system.K_function is None and system.C_function is None
    if rep is None or (rep.distinct.size == rep.n_intervals and by_harmonics):
        # nothing repeats: the plain batched route (its own sub-interval count)
        if n_steps is None:
            n_steps = max(64, int(system.max_harmonic or 64))

        def solve(rt):
            return monodromy(system, method="batched", n_steps=n_steps, rtol=rt,
                             atol=(rt / 100 if atol is None else atol), **kw)
    else:
        unfold = kw.pop("unfold", "mean")
        rigid_body = kw.pop("rigid_body", "deflate")
        stable_tol = kw.pop("stable_tol", STABLE_TOL)
        if kw:
            raise TypeError(f"unexpected keyword(s) {sorted(kw)}")

        def solve(rt):
            return _repeated_monodromy(system, rep, rt, rt / 100 if atol is None else atol,
                                       unfold, rigid_body, stable_tol)
    coarse = solve(rtol)
    fine = solve(rtol / 100)
    # multipliers below round-off of the largest are NaN (``unreliable``): over a long
    # period the heavily damped ones are; the estimate covers the determined ones
    a, b = np.asarray(coarse.multipliers), np.asarray(fine.multipliers)
    a, b = a[np.isfinite(a)], b[np.isfinite(b)]
    if a.size and a.size == b.size:
        ia, ib = match_exponents(a, b)
        err = float(np.abs(a[ia] - b[ib]).max())
    else:
        err = float("nan")
    # integration succeeded (the results' own ``success`` is False whenever multipliers are
    # below round-off, which is the rule over long periods: counted in the message)
    integrated = all(bool((r.integration or {}).get("success", r.success))
                     for r in (coarse, fine))
    ok = bool(integrated and np.isfinite(err) and err <= tol)
    n_all = np.asarray(fine.multipliers).size
    msg = (f"{b.size} of {n_all} multipliers determined (the others below round-off); they "
           f"agree to {err:.2e} between rtol {rtol:g} and {rtol / 100:g}"
           + ("" if ok else f" (required <= {tol:g})"))
    if rep is not None and rep.distinct.size < rep.n_intervals:
        msg += (f"; {rep.distinct.size} distinct of {rep.n_intervals} sub-intervals "
                f"integrated (coefficients equal to {rep.difference:.1e} within a kind, "
                f"distinct kinds differ by >= {rep.separation:.1e})")
    elif rep is not None:
        msg += (f"; no two of the {rep.n_intervals} sub-intervals have equal coefficients "
                f"(closest differ by {rep.separation:.1e} relative, threshold "
                f"{rep.rtol:g}): all integrated"
                + (f" ({n_steps} batched)" if by_harmonics else ""))
    return LongPeriodFloquet(fine, coarse, err, tol, ok, msg, time.perf_counter() - tic, rep)
