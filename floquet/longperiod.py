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
    The Floquet exponents over the long period with :func:`floquet.monodromy` (its batched
    sub-interval route) and an error estimate from a second solve at a tighter tolerance.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse.linalg as spla

__all__ = [
    "LowRankResponse",
    "lowrank_periodic_response",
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


@dataclass(frozen=True)
class LongPeriodFloquet:
    """Floquet exponents over a long period with an error estimate.

    ``error_estimate``: max over the determined multipliers of ``|mu - mu_ref|`` between
    the solve at ``rtol`` and the reference at ``rtol / 100`` (matched one-to-one), which
    bounds the error of the reference result ``result``; NaN when the two determine
    different numbers of multipliers.  Multipliers below round-off of the largest (heavily
    damped modes over a long period) are NaN in ``result`` (its ``unreliable``): their
    exponents need :func:`floquet.hill`.  ``success`` when the estimate is at most
    ``tol``.
    """

    result: object  # FloquetResult of the tighter solve
    coarse: object
    error_estimate: float
    tol: float
    success: bool
    message: str
    wall_time_s: float


def long_period_monodromy(system, *, tol: float = 1e-8, rtol: float = 1e-9,
                          n_steps: int | None = None, **kw) -> LongPeriodFloquet:
    """Monodromy-matrix Floquet exponents over the (long) period of ``system`` with the
    batched sub-interval route of :func:`floquet.monodromy`, and an error estimate from a
    second solve at ``rtol / 100``.  ``n_steps`` sub-intervals (default: about one per
    period of the highest harmonic of the stiffness, at least 64)."""
    from scipy.optimize import linear_sum_assignment

    from .monodromy import monodromy

    tic = time.perf_counter()
    if n_steps is None:
        n_steps = max(64, int(system.max_harmonic or 64))
    coarse = monodromy(system, method="batched", n_steps=n_steps, rtol=rtol, **kw)
    fine = monodromy(system, method="batched", n_steps=n_steps, rtol=rtol / 100, **kw)
    # multipliers below round-off of the largest are NaN (``unreliable``): over a long
    # period the heavily damped ones are; the estimate covers the determined ones
    a, b = np.asarray(coarse.multipliers), np.asarray(fine.multipliers)
    a, b = a[np.isfinite(a)], b[np.isfinite(b)]
    if a.size and a.size == b.size:
        cost = np.abs(a[:, None] - b[None, :])
        r, c = linear_sum_assignment(cost)
        err = float(cost[r, c].max())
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
    return LongPeriodFloquet(fine, coarse, err, tol, ok, msg, time.perf_counter() - tic)
