"""Monodromy matrix ``Phi(T)`` and the Floquet multipliers ``mu = exp(lambda T)``.

* Piecewise-constant systems: the exact product ``expm(A_m d_m) ... expm(A_1 d_1)``
  (``scipy.linalg.expm``), never an ODE.
* Otherwise (``"batched"``: sub-intervals side by side, the default for harmonic systems)
  the fundamental matrix ``Phi' = A(t) Phi``, ``Phi(0) = I`` is integrated over one
  period, either with :func:`scipy.integrate.solve_ivp` (``DOP853`` by default, or ``Radau``,
  ``LSODA``, ...; ``rtol``/``atol`` control) on the exact coefficient (``K_function`` of
  :meth:`PeriodicSystem.from_function`, else the Fourier series), or with the fourth-order
  Magnus method (``method="magnus4"``) whose step count is doubled until two successive
  results agree to ``rtol``.

The exponents ``log(mu) / T`` have imaginary parts known only modulo ``w``: they come folded
into ``(-w/2, w/2]`` and are unfolded by matching them to reference exponents (the
time-averaged system's eigenvalues by default, or a Hill result).

Where it fails: ``mu`` of a strongly damped mode, ``exp(Re(lambda) T)``, falls below the
round-off ``eps ||Phi||`` of the largest multiplier (e.g. ``Re(lambda) T < -30`` next to a
lightly damped mode); the eigenvalue of ``Phi`` is then noise and its exponent meaningless.
Such multipliers are flagged in ``unreliable`` and reported in ``message``; use
:func:`floquet.hill`, which works on the exponents directly and has no such limit.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
from scipy.integrate import solve_ivp
from scipy.optimize import linear_sum_assignment

from floquet.result import STABLE_TOL, FloquetResult, order_exponents, stability_fields
from floquet.rigid import split_rigid_body
from floquet.system import PeriodicSystem

__all__ = ["fold_exponents", "monodromy", "monodromy_matrix", "periodic_centroids",
           "unfold_exponents"]

_IVP_METHODS = ("DOP853", "Radau", "RK45", "LSODA", "BDF")

#: Sub-intervals of the period integrated side by side by ``method="batched"``.
BATCH_INTERVALS = 32


class _ScaledState:
    """``y_s = [L^T x, L^T x' / s]`` with ``M = L L^T``; ``A_s = S^-1 A S``."""

    def __init__(self, system: PeriodicSystem):
        self.system = system
        self.n = system.n
        self.L = np.linalg.cholesky(system.M)
        self.Li = sla.solve_triangular(self.L, np.eye(self.n), lower=True)
        K0 = self.congr(system.K_harmonic(0).real)
        self.s = float(np.sqrt(np.linalg.norm(K0, 2))) or 1.0

    def congr(self, X):
        return self.Li @ X @ self.Li.T

    def block(self, K, C, eye: bool = True):
        n, s = self.n, self.s
        A = np.zeros((2 * n, 2 * n), dtype=np.result_type(K, C, float))
        if eye:
            A[:n, n:] = s * np.eye(n)
        A[n:, :n] = -self.congr(K) / s
        A[n:, n:] = -self.congr(C)
        return A

    def to_physical(self, Phi_s):
        """``S Phi_s S^-1`` with ``S = blockdiag(L^-T, s L^-T)``: matrix on ``[x, x']``."""
        n, s = self.n, self.s
        Li = self.Li.T  # L^-T
        S = np.zeros((2 * n, 2 * n))
        S[:n, :n] = Li
        S[n:, n:] = s * Li
        Si = np.zeros_like(S)
        Si[:n, :n] = self.L.T
        Si[n:, n:] = self.L.T / s
        return S @ Phi_s @ Si


def _A_of_t(st: _ScaledState):
    sysm = st.system
    if sysm.K_function is not None or sysm.C_function is not None:
        def A(t):
            return st.block(sysm.K_at(t), sysm.C_at(t))
        return A
    idx = sorted(set(sysm.K_harmonics) | set(sysm.C_harmonics))
    blocks = np.array([st.block(sysm.K_harmonic(j), sysm.C_harmonic(j), eye=(j == 0))
                       for j in idx])
    jj = np.array(idx, dtype=float)
    w = sysm.omega

    def A(t):
        return np.tensordot(np.exp(1j * jj * w * t), blocks, axes=1).real
    return A


def _expm_product(st: _ScaledState) -> np.ndarray:
    m = 2 * st.n
    Phi = np.eye(m)
    for p in st.system.pieces:
        Phi = sla.expm(st.block(p.K, p.C) * p.duration) @ Phi
    return Phi


def _ivp(st: _ScaledState, method: str, rtol: float, atol: float):
    A = _A_of_t(st)
    m = 2 * st.n
    T = st.system.period

    def rhs(t, y):
        return (A(t) @ y.reshape(m, m)).ravel()

    sol = solve_ivp(rhs, (0.0, T), np.eye(m).ravel(), method=method, rtol=rtol, atol=atol)
    info = {"method": method, "nfev": int(sol.nfev), "status": int(sol.status),
            "message": sol.message, "rtol": rtol, "atol": atol}
    if not sol.success:
        return None, info
    return sol.y[:, -1].reshape(m, m), info


def _low_rank(blocks: list[np.ndarray], tol: float = 1e-13):
    """Orthonormal bases ``U`` (rows) and ``W`` (columns) spanning all ``blocks`` (p, q)."""
    R = np.hstack(blocks)
    Cm = np.vstack(blocks)
    scale = max(float(np.abs(R).max(initial=0.0)), 1e-300)
    u, sv, _ = np.linalg.svd(R, full_matrices=False)
    U = u[:, sv > tol * max(sv.max(initial=0.0), scale)]
    _, sv2, wt = np.linalg.svd(Cm, full_matrices=False)
    W = wt[sv2 > tol * max(sv2.max(initial=0.0), scale)].T
    return U, W


class _BatchedRHS:
    """Right-hand side of ``Phi_p' = A(t_p + tau) Phi_p`` for ``P`` sub-intervals at once.

    The propagators of the sub-intervals ``[t_p, t_p + T/P]``, ``t_p = p T / P``, are stored
    side by side, ``Y`` of shape (m, P m), so the constant part ``A_0 Y`` is one matrix
    product.  The time-varying part lives in the lower block row ``[-dK(t)/s, -dC(t)]``
    (n, m); it is factored once as ``U S(t) W^T`` with orthonormal ``U`` (n, r1), ``W``
    (m, r2) spanning all its harmonics (for a gearbox ``r1 = r2`` = number of meshes), so the
    per-point work is ``r1 x r2`` blocks.
    """

    def __init__(self, st: _ScaledState, P: int, starts=None):
        sysm = st.system
        n, m = st.n, 2 * st.n
        self.n, self.m, self.P = n, m, P
        self.T = sysm.period
        self.w = sysm.omega
        idx = sorted(j for j in set(sysm.K_harmonics) | set(sysm.C_harmonics) if j > 0)
        self.A0 = st.block(sysm.K_harmonic(0).real, sysm.C_harmonic(0).real)
        self.s = st.s
        self.L0 = np.ascontiguousarray(self.A0[n:])  # lower block row (upper: [0, s I])
        # lower rows of A_j e^{ij th} + A_-j e^{-ij th} = cos(j th) Lc_j + sin(j th) Ls_j
        Lc, Ls = [], []
        for j in idx:
            Aj = st.block(sysm.K_harmonic(j), sysm.C_harmonic(j), eye=False)[n:]
            Lc.append(2 * Aj.real)
            Ls.append(-2 * Aj.imag)
        self.jj = np.array(idx, dtype=float)
        if idx:
            U, W = _low_rank(Lc + Ls)
        else:
            U, W = np.zeros((n, 0)), np.zeros((m, 0))
        self.U, self.W = U, W
        self.rank = (U.shape[1], W.shape[1])
        r12 = U.shape[1] * W.shape[1]
        self.Sc = np.array([(U.T @ L @ W).ravel() for L in Lc]).reshape(len(idx), r12)
        self.Ss = np.array([(U.T @ L @ W).ravel() for L in Ls]).reshape(len(idx), r12)
        # start times of the sub-intervals (default: the period cut into P equal ones)
        self.tp = (np.arange(P) * self.T / P if starts is None
                   else np.asarray(starts, dtype=float).reshape(P))
        self.nfev = 0
        self.modal = self._try_modal()

    def _try_modal(self, max_cond: float = 1e8) -> bool:
        """Real modal coordinates of ``A_0`` (2 x 2 blocks ``[[a, b], [-b, a]]`` per pair).

        ``Y = R Psi R^-1``: ``A_0`` becomes (block) diagonal and the time-varying part stays a
        rank-``r`` update, so a right-hand side costs ``O((2 + 2 r) m^2 P)`` instead of
        ``O(n m^2 P)``.  Not used when the eigenvector matrix is ill-conditioned.
        """
        m, n = self.m, self.n
        lam, X = np.linalg.eig(self.A0)
        R = np.empty((m, m))
        da = np.empty(m)
        db = np.zeros(m)
        partner = np.arange(m)
        i = 0
        used = np.zeros(m, dtype=bool)
        order = np.argsort(-lam.imag)
        for k in order:
            if used[k]:
                continue
            used[k] = True
            if lam[k].imag > 0:
                # its conjugate partner
                cand = np.flatnonzero(~used)
                if cand.size == 0:
                    return False
                c = cand[np.argmin(np.abs(lam[cand] - lam[k].conj()))]
                used[c] = True
                x = X[:, k] / np.linalg.norm(X[:, k])
                R[:, i], R[:, i + 1] = x.real, x.imag
                da[i] = da[i + 1] = lam[k].real
                db[i], db[i + 1] = lam[k].imag, -lam[k].imag
                partner[i], partner[i + 1] = i + 1, i
                i += 2
            else:
                x = X[:, k].real
                R[:, i] = x / max(np.linalg.norm(x), 1e-300)
                da[i] = lam[k].real
                i += 1
        if i != m or not np.isfinite(R).all() or np.linalg.cond(R) > max_cond:
            return False
        Ri = np.linalg.inv(R)
        self.R, self.Ri = R, Ri
        self.da, self.db, self.partner = da[:, None], db[:, None], partner
        Ufull = np.zeros((m, self.U.shape[1]))
        Ufull[n:] = self.U
        self.Um = Ri @ Ufull  # (m, r1)
        self.Wm = R.T @ self.W  # (m, r2)
        return True

    def __call__(self, tau, y):
        self.nfev += 1
        m, P = self.m, self.P
        n = self.n
        Y = y.reshape(m, P * m)
        if self.modal:
            out = self.da * Y + self.db * Y[self.partner]
            if self.jj.size:
                th = np.outer(self.tp + tau, self.jj) * self.w
                S = (np.cos(th) @ self.Sc + np.sin(th) @ self.Ss).reshape(P, *self.rank)
                Z = (self.Wm.T @ Y).reshape(-1, P, m).transpose(1, 0, 2)
                SZ = np.matmul(S, Z).transpose(1, 0, 2).reshape(-1, P * m)
                out += self.Um @ SZ
            return out.ravel()
        out = np.empty_like(Y)
        out[:n] = self.s * Y[n:]
        out[n:] = self.L0 @ Y
        if self.jj.size:
            th = np.outer(self.tp + tau, self.jj) * self.w  # (P, nh)
            S = (np.cos(th) @ self.Sc + np.sin(th) @ self.Ss).reshape(P, *self.rank)
            Z = (self.W.T @ Y).reshape(-1, P, m).transpose(1, 0, 2)  # (P, r2, m)
            SZ = np.matmul(S, Z).transpose(1, 0, 2).reshape(-1, P * m)  # (r1, P m)
            out[n:] += self.U @ SZ
        return out.ravel()


def _batched(st: _ScaledState, rtol: float, atol: float, P: int, Q: int = 1):
    """Monodromy as the product of ``P`` sub-interval propagators integrated together.

    Returns ``(Phi, info)``; ``info["samples"]`` holds ``Phi(t_k)`` at ``t_k = k T / (P Q)``,
    ``k = 0 .. P Q - 1``, shape (P Q, m, m) (DOP853 dense output inside the sub-intervals).
    """
    f = _BatchedRHS(st, P)
    m = f.m
    y0 = np.tile(np.eye(m), (1, P)).ravel()
    h = f.T / P
    t_eval = np.append(np.arange(Q) * h / Q, h)
    sol = solve_ivp(f, (0.0, h), y0, method="DOP853", rtol=rtol, atol=atol, t_eval=t_eval)
    info = {"method": "batched", "nfev": int(sol.nfev), "status": int(sol.status),
            "message": sol.message, "rtol": rtol, "atol": atol, "intervals": P,
            "rank": (int(f.U.shape[1]), int(f.W.shape[1]))}
    if not sol.success:
        return None, info
    E = sol.y.T.reshape(Q + 1, m, P, m).transpose(2, 0, 1, 3)  # (P, Q + 1, m, m)
    Phi = np.eye(m)
    samples = np.empty((P * Q, m, m))
    for p in range(P):
        if Q > 1:
            samples[p * Q:(p + 1) * Q] = E[p, :Q] @ Phi
        else:
            samples[p] = Phi
        Phi = E[p, Q] @ Phi
    if f.modal:  # back from modal coordinates: Phi = R Psi R^-1
        Phi = f.R @ Phi @ f.Ri
        samples = f.R @ samples @ f.Ri
    info["modal"] = bool(f.modal)
    info["samples"] = samples
    info["samples_per_interval"] = Q
    return Phi, info


class _BatchedFunctionRHS:
    """``Phi_p' = A(t_p + tau) Phi_p`` side by side for a system given by ``K_function``
    / ``C_function`` (the exact coefficients, evaluated at each start + tau)."""

    def __init__(self, st: _ScaledState, starts):
        self.st = st
        self.m = 2 * st.n
        self.tp = np.asarray(starts, dtype=float).ravel()
        self.P = self.tp.size
        self.nfev = 0

    def __call__(self, tau, y):
        self.nfev += 1
        m, st = self.m, self.st
        sysm = st.system
        Y = y.reshape(m, self.P, m)
        out = np.empty_like(Y)
        for p, t0 in enumerate(self.tp):
            A = st.block(sysm.K_at(t0 + tau), sysm.C_at(t0 + tau))
            out[:, p] = A @ Y[:, p]
        return out.ravel()


def _propagators(st: _ScaledState, starts, length: float, rtol: float, atol: float):
    """Propagators ``Phi(t_p + length, t_p)`` (scaled state) of the sub-intervals starting at
    ``starts`` (p,), integrated side by side by one DOP853 run: ``(E (p, m, m), info)``,
    ``E`` None when the integration failed.  Systems given by harmonics use the modal
    low-rank right-hand side of ``method="batched"``, function-defined systems their exact
    coefficients."""
    sysm = st.system
    starts = np.asarray(starts, dtype=float).ravel()
    P = starts.size
    m = 2 * st.n
    if sysm.is_piecewise:
        raise ValueError("system: sub-interval propagators need harmonics or a function "
                         "(piecewise systems: products of matrix exponentials)")
    if sysm.K_function is not None or sysm.C_function is not None:
        f = _BatchedFunctionRHS(st, starts)
        modal = False
    else:
        f = _BatchedRHS(st, P, starts)
        modal = bool(f.modal)
    y0 = np.tile(np.eye(m), (1, P)).ravel()
    sol = solve_ivp(f, (0.0, float(length)), y0, method="DOP853", rtol=rtol, atol=atol,
                    t_eval=[float(length)])
    info = {"method": "DOP853 sub-intervals", "nfev": int(sol.nfev),
            "status": int(sol.status), "message": sol.message, "rtol": rtol, "atol": atol,
            "intervals": P, "modal": modal, "success": bool(sol.success)}
    if not sol.success:
        return None, info
    E = sol.y[:, -1].reshape(m, P, m).transpose(1, 0, 2)
    if modal:
        E = f.R @ E @ f.Ri
    return E, info


def _magnus4(st: _ScaledState, n_steps: int) -> np.ndarray:
    A = _A_of_t(st)
    T = st.system.period
    h = T / n_steps
    c1, c2 = 0.5 - np.sqrt(3) / 6, 0.5 + np.sqrt(3) / 6
    Phi = np.eye(2 * st.n)
    for k in range(n_steps):
        A1 = A((k + c1) * h)
        A2 = A((k + c2) * h)
        Om = 0.5 * h * (A1 + A2) + (np.sqrt(3) / 12) * h * h * (A2 @ A1 - A1 @ A2)
        Phi = sla.expm(Om) @ Phi
    return Phi


def _magnus_controlled(st: _ScaledState, rtol: float, n_steps: int | None, max_steps: int):
    n = n_steps or 64
    prev = _magnus4(st, n)
    history = [n]
    while True:
        if 2 * n > max_steps:
            return prev, {"method": "magnus4", "n_steps": n, "history": history,
                          "error_estimate": np.nan, "converged": False}
        n *= 2
        cur = _magnus4(st, n)
        history.append(n)
        err = np.abs(cur - prev).max() / max(np.abs(cur).max(), 1.0)
        # fourth order: the finer result's error is ~ err / 15
        if err / 15 < rtol:
            return cur, {"method": "magnus4", "n_steps": n, "history": history,
                         "error_estimate": err / 15, "converged": True}
        prev = cur


def monodromy_matrix(system: PeriodicSystem, *, method: str = "auto", rtol: float = 1e-11,
                     atol: float = 1e-13, n_steps: int | None = None, max_steps: int = 65536):
    """Monodromy matrix on the state ``[x, x']`` of ``system`` (no deflation).

    Returns
    -------
    Phi : ndarray, shape (2n, 2n)
    info : dict
        Method and integration details (``success`` key).
    """
    st = _ScaledState(system)
    Phi_s, info = _compute(st, method, rtol, atol, n_steps, max_steps)
    return (None if Phi_s is None else st.to_physical(Phi_s)), info


def _compute(st, method, rtol, atol, n_steps, max_steps, samples: bool = True):
    system = st.system
    if method == "auto":
        if system.is_piecewise:
            method = "expm"
        elif system.K_function is None and system.C_function is None:
            method = "batched"
        else:
            method = "DOP853"
    if method == "batched":
        if system.is_piecewise or system.K_function is not None or (
                system.C_function is not None):
            raise ValueError("method: 'batched' needs a system given by its harmonics")
        P = max(1, int(n_steps or BATCH_INTERVALS))
        # enough samples of Phi(t) for the centroids: carriers up to the largest mean
        # frequency plus the coefficients' bandwidth, without aliasing
        lam0 = np.linalg.eigvals(_mean_block(st))
        kmax = np.abs(lam0.imag).max(initial=0.0) / system.omega + 2 * (
            system.max_harmonic or 0) + 4
        # (not needed without the centroid unfolding: one sample, the start, per interval)
        Q = max(1, int(np.ceil(2 * kmax / P))) if samples else 1
        Phi, info = _batched(st, rtol, atol, P, Q)
        info["success"] = Phi is not None
        return Phi, info
    if method == "expm":
        if not system.is_piecewise:
            raise ValueError("method: 'expm' needs a piecewise-constant system")
        return _expm_product(st), {"method": "expm", "success": True}
    if method == "magnus4":
        Phi, info = _magnus_controlled(st, rtol, n_steps, max_steps)
        info["success"] = info["converged"]
        return Phi, info
    if method in _IVP_METHODS:
        Phi, info = _ivp(st, method, rtol, atol)
        info["success"] = Phi is not None
        return Phi, info
    opts = ", ".join(repr(o) for o in ("auto", "expm", "batched", "magnus4", *_IVP_METHODS))
    raise ValueError(f"method: unknown method {method!r}; options: {opts}")


def fold_exponents(multipliers, period: float) -> np.ndarray:
    """``log(mu) / T`` with the principal logarithm: ``Im`` in ``(-w/2, w/2]`` (rad/s)."""
    mu = np.asarray(multipliers, dtype=complex)
    with np.errstate(divide="ignore"):
        return np.log(mu) / period


def unfold_exponents(folded, reference, omega: float) -> np.ndarray:
    """Shift each folded exponent by ``i m w`` to match one reference exponent (one-to-one).

    Parameters
    ----------
    folded : complex array, shape (p,)
    reference : complex array, shape (q,), q >= p
        E.g. the eigenvalues of the time-averaged system, or Hill basis exponents.
    omega : float
        Fundamental (rad/s).

    Returns
    -------
    complex ndarray, shape (p,)
    """
    lam = np.asarray(folded, dtype=complex)
    ref = np.asarray(reference, dtype=complex)
    shift = np.rint((ref[None, :].imag - lam[:, None].imag) / omega)
    cand = lam[:, None] + 1j * omega * shift
    cost = np.abs(cand - ref[None, :])
    cost[~np.isfinite(cost)] = 1e300
    r, c = linear_sum_assignment(cost)
    out = lam.copy()
    out[r] = cand[r, c]
    return out


def monodromy(system: PeriodicSystem, *, method: str = "auto", rtol: float = 1e-11,
              atol: float = 1e-13, n_steps: int | None = None, max_steps: int = 65536,
              unfold="mean", rigid_body: str = "deflate",
              stable_tol: float = STABLE_TOL) -> FloquetResult:
    """Floquet multipliers and exponents from the monodromy matrix.

    Parameters
    ----------
    system : PeriodicSystem
    method : str
        ``"auto"`` (``"expm"`` for piecewise systems, ``"batched"`` for systems given by
        harmonics, else ``"DOP853"``), ``"expm"``, ``"batched"``, ``"magnus4"`` or a
        :func:`scipy.integrate.solve_ivp` method name.  ``"batched"``: the period split into
        ``n_steps`` (default :data:`BATCH_INTERVALS`) sub-intervals whose propagators are
        integrated side by side by one DOP853 run (one vectorized right-hand side, the
        time-varying stiffness as a low-rank update), then multiplied: several times faster
        than the plain DOP853 run on a gearbox, and it samples ``Phi(t)`` in the period.
    rtol, atol : float
        Integration tolerances (state scaled to O(1), see :mod:`floquet.hill`).  For
        ``magnus4``, ``rtol`` bounds the estimated error of the matrix.
    n_steps, max_steps : int
        Initial and maximum step counts of ``magnus4``; ``n_steps`` is the number of
        sub-intervals of ``batched``.
    unfold : "mean", "centroid", None, FloquetResult or array_like
        Reference exponents for unfolding the imaginary parts: the time-averaged system
        (``"mean"``), a Hill result, explicit exponents, or None (stay folded).
        ``"centroid"`` (``method="batched"``; else falls back to ``"mean"``): Hill's
        eigenvector-centred criterion applied to the sampled Floquet solutions
        (:func:`periodic_centroids`), no Hill solve needed.
    rigid_body : {"deflate", "keep"}
        As in :func:`floquet.hill`.
    stable_tol : float
        Tolerance of ``stable`` on ``|multiplier| - 1``.

    Returns
    -------
    FloquetResult
        ``exponents`` (unfolded), ``folded_exponents``, ``multipliers`` (eigenvalues of the
        monodromy matrix), ``monodromy`` (on the state ``[x, x']`` of the elastic system),
        ``unreliable``, ``integration``.
    """
    if not isinstance(system, PeriodicSystem):
        raise TypeError("system: expected a PeriodicSystem")
    if rigid_body not in ("deflate", "keep"):
        raise ValueError(f"rigid_body: expected 'deflate' or 'keep', got {rigid_body!r}")
    note = ""
    r = 0
    if rigid_body == "deflate":
        split = split_rigid_body(system)
        system_e, r, note = split.system, split.count, split.note
    else:
        system_e = system
    st = _ScaledState(system_e)
    want_centroid = isinstance(unfold, str) and unfold == "centroid"
    Phi_s, info = _compute(st, method, rtol, atol, n_steps, max_steps, samples=want_centroid)
    return _finish(system, system_e, st, Phi_s, info, r, note, unfold, stable_tol)


def _finish(system, system_e, st, Phi_s, info, r, note, unfold, stable_tol) -> FloquetResult:
    """The FloquetResult of a monodromy matrix ``Phi_s`` (scaled state of ``system_e``, the
    elastic part of ``system`` after deflating ``r`` rigid-body modes)."""
    T, w = system.period, system.omega
    if Phi_s is None:
        m = 2 * system_e.n
        nan = np.full(m, np.nan + 0j)
        return FloquetResult(method="monodromy", success=False,
                             message=f"integration failed: {info.get('message', '')}",
                             exponents=nan, multipliers=nan, frequencies_hz=np.full(m, np.nan),
                             stable=False, max_growth_rate=np.nan, period=T, omega=w,
                             rigid_body=r, monodromy=None, integration=info)
    boundaries = info.pop("samples", None)
    want_centroid = isinstance(unfold, str) and unfold == "centroid"
    if want_centroid and boundaries is None:
        unfold = "mean"  # no samples of Phi(t) inside the period: unfold on the mean system
        want_centroid = False
    if want_centroid:
        mu, vecs = np.linalg.eig(Phi_s)
    else:
        mu = np.linalg.eigvals(Phi_s)
    folded = fold_exponents(mu, T)
    big = np.abs(mu).max()
    unreliable = np.abs(mu) < 1e2 * np.finfo(float).eps * np.linalg.norm(Phi_s, 2)
    centroids = None
    if unfold is None:
        ex = folded.copy()
    else:
        if isinstance(unfold, str):
            if unfold not in ("mean", "centroid"):
                raise ValueError(
                    "unfold: expected 'mean', 'centroid', None, a result or exponents, "
                    f"got {unfold!r}"
                )
            ref = np.linalg.eigvals(_mean_block(st))
        elif want_centroid:
            ref = np.linalg.eigvals(_mean_block(st))
        elif isinstance(unfold, FloquetResult):
            ref = np.asarray(unfold.get("unfolded_exponents", unfold["exponents"]))
        else:
            ref = np.asarray(unfold, dtype=complex)
        if ref.size < folded.size:
            raise ValueError(
                f"unfold: {ref.size} reference exponents for {folded.size} multipliers"
            )
        good = np.isfinite(folded) & ~unreliable
        ex = folded.copy()
        if good.any():
            ex[good] = unfold_exponents(folded[good], ref, w)
        if want_centroid:
            # Hill's eigenvector-centred member of each family, from the sampled Floquet
            # solution (the mean-system matching above can pick the wrong one of a
            # conjugate pair when the multipliers are nearly real)
            centroids, e, _ = periodic_centroids(boundaries, vecs, np.where(good, folded, 0),
                                                  T, energies=True)
            k = np.where(good, np.rint(centroids), 0).astype(int)
            ex[good] = folded[good] + 1j * w * k[good]
            centroids = centroids - k
            # energy on harmonics -P/2..P/2-1 relative to the unfolded member
            Ps = e.shape[0]
            rows = (np.arange(Ps)[:, None] + k[None, :]) % Ps
            e = np.take_along_axis(e, rows, axis=0)
            order_j = np.argsort(np.rint(np.fft.fftfreq(Ps) * Ps))
            extra_energies = e[order_j]
    o = order_exponents(np.where(np.isfinite(ex), ex, -np.inf))
    ex, folded, mu, unreliable = ex[o], folded[o], mu[o], unreliable[o]
    extra = {}
    if centroids is not None:
        extra["centroids"] = centroids[o]
        extra["harmonic_energies"] = extra_energies[:, o]
        extra["energy_harmonics"] = np.arange(-(extra_energies.shape[0] // 2),
                                              extra_energies.shape[0]
                                              - extra_energies.shape[0] // 2)
    # stability from every multiplier: the unreliable ones are below 1e2 eps ||Phi||, i.e.
    # below 1 unless the largest already is far above it
    stable = bool(np.all(np.abs(mu) <= 1 + stable_tol))
    # exponents of multipliers lost below round-off are not determined: NaN, named in
    # ``unreliable`` (their folded values would be meaningless numbers)
    nan = complex(np.nan, np.nan)
    ex = np.where(unreliable, nan, ex)
    folded = np.where(unreliable, nan, folded)
    mu = np.where(unreliable, nan, mu)
    st_fields = stability_fields(np.where(np.isfinite(ex), ex, -1e300), T, stable_tol)
    st_fields["multipliers"] = mu
    st_fields["frequencies_hz"] = np.abs(ex.imag) / (2 * np.pi)
    st_fields["stable"] = stable
    st_fields["stability_determined"] = True
    msgs = []
    success = bool(info.get("success", True))
    if not success:
        msgs.append(f"integration accuracy not reached: {info}")
    if unreliable.any():
        success = False
        msgs.append(
            f"{int(unreliable.sum())} multiplier(s) below round-off of the largest "
            f"({big:.2e}): strongly damped exponents lost by underflow, left NaN "
            "(see unreliable); stability is determined, use hill() for those exponents"
        )
    if note:
        msgs.append(note)
    return FloquetResult(
        method="monodromy",
        success=success,
        message="; ".join(msgs) if msgs else "monodromy computed",
        exponents=ex,
        folded_exponents=folded,
        unreliable=unreliable,
        period=T,
        omega=w,
        rigid_body=r,
        monodromy=st.to_physical(Phi_s),
        integration=info,
        **extra,
        **st_fields,
    )


def periodic_centroids(Phis, vectors, folded, period: float, energies: bool = False):
    """Harmonic centroids of the periodic parts of Floquet solutions from samples of Phi(t).

    The Floquet solution ``y(t) = Phi(t) v = exp(lambda t) p(t)`` (``v`` an eigenvector of
    ``Phi(T)``, ``lambda`` its folded exponent) has a ``T``-periodic part ``p`` whose Fourier
    coefficients are the Hill eigenvector blocks ``u_j``.  Their energy centroid
    ``c = sum_j j |u_j|^2 / sum_j |u_j|^2`` is Hill's eigenvector-centred criterion:
    the basis exponent is ``lambda + i round(c) w``.

    Parameters
    ----------
    Phis : ndarray, shape (P, m, m)
        ``Phi(t_k)`` at ``t_k = k T / P`` (``Phis[0]`` = identity), scaled state.  ``P``
        must exceed twice the largest harmonic of ``p``.
    vectors : complex ndarray, shape (m, q)
        Eigenvectors of ``Phi(T)``.
    folded : complex ndarray, shape (q,)
        Their folded exponents (rad/s).
    period : float
        ``T`` (s).

    energies : bool
        Also return the energy fractions ``e`` (P, q) on harmonics ``j`` (P,) (FFT order).

    Returns
    -------
    ndarray, shape (q,)
        Centroids (harmonic index units); harmonics beyond ``+-P/2`` alias.  With
        ``energies``: ``(centroids, e, j)``.
    """
    P = Phis.shape[0]
    t = np.arange(P) * period / P
    V = np.asarray(vectors)
    Y = (Phis @ V.real) + 1j * (Phis @ V.imag)  # (P, m, q)
    with np.errstate(over="ignore", invalid="ignore"):
        p = Y * np.exp(-np.outer(t, np.where(np.isfinite(folded), folded, 0.0)))[:, None, :]
    c = np.fft.fft(p, axis=0) / P
    e = np.sum(np.abs(c) ** 2, axis=1)  # (P, q)
    e /= np.maximum(e.sum(axis=0), 1e-300)
    j = np.rint(np.fft.fftfreq(P) * P)
    if energies:
        return j @ e, e, j
    return j @ e


def _mean_block(st: _ScaledState) -> np.ndarray:
    s = st.system
    return st.block(s.K_harmonic(0).real, s.C_harmonic(0).real)
