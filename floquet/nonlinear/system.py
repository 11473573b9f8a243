"""The nonlinear periodic system ``M x'' + C x' + K x + W^T g(tau, W x, W x') = s F(tau)``.

``tau = omega t`` is the phase of the excitation fundamental (rad); ``omega`` (rad/s) and
the force scale ``s`` are the continuation parameters.  ``g_i`` is the law of element i
(:mod:`floquet.nonlinear.laws`) acting on ``u_i = w_i . x``.

The solvers split the in-contact linear part off the laws,
``K_l = K + W^T diag(k_mean) W``, ``C_l = C + W^T diag(c_mean) W``, and keep the remainder
``g_i - k_mean_i u_i - c_mean_i u_i'`` as the nonlinear force: exact, and it keeps the linear
dynamic stiffness regular for structures that are free without their meshes.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

__all__ = ["NonlinearSystem"]


def _matrix(a, name, n=None):
    a = np.asarray(a, float)
    if a.ndim != 2 or a.shape[0] != a.shape[1] or (n is not None and a.shape[0] != n):
        raise ValueError(f"{name}: expected a square ({n or 'n'}, {n or 'n'}) array, "
                         f"got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: expected finite values")
    return a


@dataclass(frozen=True, eq=False)
class NonlinearSystem:
    """``M x'' + C x' + K x + W^T g(tau, W x, W x') = s F(tau)``.

    Parameters
    ----------
    M, C, K : (n, n) arrays
        Mass, damping and stiffness of the structure without the nonlinear elements.
    W : (n_g, n) array
        Rows ``w_i``: ``u_i = w_i . x``.
    laws : sequence of n_g laws
        :class:`~floquet.nonlinear.laws.BacklashLaw`, :class:`~floquet.nonlinear.laws.CallableLaw`
        or any object with the same interface.
    forcing : (n,) array or callable
        Constant force, or ``F(tau)`` vectorised: tau (N,) -> (N, n).
    names : sequence of str, optional
        Names of the elements (reports).
    """

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    W: np.ndarray
    laws: tuple
    forcing: np.ndarray | Callable = None
    names: tuple[str, ...] = ()
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self):
        M = _matrix(self.M, "M")
        n = M.shape[0]
        object.__setattr__(self, "M", M)
        object.__setattr__(self, "C", _matrix(self.C, "C", n))
        object.__setattr__(self, "K", _matrix(self.K, "K", n))
        W = np.atleast_2d(np.asarray(self.W, float))
        if W.shape[1] != n:
            raise ValueError(f"W: expected shape (n_g, {n}), got {W.shape}")
        object.__setattr__(self, "W", W)
        laws = tuple(self.laws) if isinstance(self.laws, Sequence) else (self.laws,)
        if len(laws) != W.shape[0]:
            raise ValueError(f"laws: expected {W.shape[0]} laws (one per row of W), "
                             f"got {len(laws)}")
        object.__setattr__(self, "laws", laws)
        if self.forcing is None:
            object.__setattr__(self, "forcing", np.zeros(n))
        elif not callable(self.forcing):
            f = np.asarray(self.forcing, float).reshape(-1)
            if f.shape != (n,):
                raise ValueError(f"forcing: expected shape ({n},), got {f.shape}")
            object.__setattr__(self, "forcing", f)
        names = tuple(self.names) or tuple(f"g{i}" for i in range(W.shape[0]))
        object.__setattr__(self, "names", names)

    @property
    def n(self) -> int:
        return self.M.shape[0]

    @property
    def n_laws(self) -> int:
        return self.W.shape[0]

    def _means(self):
        """(k_mean, c_mean), computed once (the laws are frozen)."""
        if "means" not in self._cache:
            self._cache["means"] = (self.k_mean, self.c_mean)
        return self._cache["means"]

    @property
    def k_mean(self) -> np.ndarray:
        return np.array([law.mean_stiffness for law in self.laws], float)

    @property
    def c_mean(self) -> np.ndarray:
        return np.array([law.mean_damping for law in self.laws], float)

    @property
    def K_lin(self) -> np.ndarray:
        return self.K + (self.W.T * self.k_mean) @ self.W

    @property
    def C_lin(self) -> np.ndarray:
        return self.C + (self.W.T * self.c_mean) @ self.W

    @property
    def smoothing(self) -> tuple[float, ...]:
        return tuple(float(getattr(law, "smoothing", 0.0)) for law in self.laws)

    def force_samples(self, tau) -> np.ndarray:
        """``F(tau)`` at samples: (N, n)."""
        tau = np.asarray(tau, float)
        if callable(self.forcing):
            F = np.asarray(self.forcing(tau), float)
            if F.shape != (tau.size, self.n):
                raise ValueError(f"forcing(tau): expected shape ({tau.size}, {self.n}), "
                                 f"got {F.shape}")
            return F
        return np.broadcast_to(self.forcing, (tau.size, self.n))

    def nonlinear_force(self, tau, u, du, region=None, stiffness=None):
        """Remainder ``g - k_mean u - c_mean u'`` and its derivatives, each (N, n_g).

        ``stiffness``: optional sequence (one entry per law, or None) of the laws'
        ``k(tau)`` on these samples, passed on to laws that take it (saves re-evaluating
        a time-varying stiffness on fixed phases)."""
        u = np.atleast_2d(u)
        du = np.atleast_2d(du)
        g = np.empty_like(u)
        a = np.empty_like(u)
        b = np.empty_like(u)
        km, cm = self._means()
        for i, law in enumerate(self.laws):
            r = None if region is None else region[i]
            ks = None if stiffness is None else stiffness[i]
            if ks is None:
                gi, ai, bi = law.evaluate(tau, u[:, i], du[:, i], region=r)
            else:
                gi, ai, bi = law.evaluate(tau, u[:, i], du[:, i], region=r, stiffness=ks)
            g[:, i] = gi - km[i] * u[:, i] - cm[i] * du[:, i]
            a[:, i] = ai - km[i]
            b[:, i] = bi - cm[i]
        return g, a, b

    def with_laws(self, laws) -> NonlinearSystem:
        return NonlinearSystem(self.M, self.C, self.K, self.W, tuple(laws), self.forcing,
                               self.names)

    def reduced(self, f_max_hz: float, extra=None) -> tuple[NonlinearSystem, np.ndarray]:
        """Modal reduction for speed: the modes of ``(K_l, M)`` below ``f_max_hz`` plus the
        static shapes ``K_l^-1 W^T`` (and of a constant forcing and ``extra`` vectors), so the
        static response and the nonlinear elements' static flexibility are exact.

        Returns the reduced system (coordinates ``q``, ``x = T q``) and ``T`` (n, r).
        """
        Kl = self.K_lin
        lam, V = sla.eigh(Kl, self.M)
        keep = np.sqrt(np.abs(lam)) / (2 * np.pi) <= f_max_hz
        cols = [V[:, keep], np.linalg.solve(Kl, self.W.T)]
        if not callable(self.forcing):
            cols.append(np.linalg.solve(Kl, self.forcing)[:, None])
        if extra is not None:
            cols.append(np.atleast_2d(np.asarray(extra, float).T))
        B = np.hstack(cols)
        B = B / np.sqrt(np.einsum("ij,ik,kj->j", B, self.M, B))  # unit M-norm columns
        # M-orthonormal basis of the span (drop dependent directions)
        Mb = B.T @ self.M @ B
        w, Q = np.linalg.eigh(Mb)
        ok = w > 1e-10 * w.max()
        T = B @ (Q[:, ok] / np.sqrt(w[ok]))
        # diagonalise the reduced stiffness (modal coordinates of the enriched basis)
        Kr = T.T @ Kl @ T
        lam2, Z = np.linalg.eigh(0.5 * (Kr + Kr.T))
        T = T @ Z
        F = self.forcing
        if callable(F):
            def F(tau, _f=self.forcing, _T=T):
                return _f(tau) @ _T
        else:
            F = T.T @ F
        red = NonlinearSystem(T.T @ self.M @ T, T.T @ self.C @ T, T.T @ self.K @ T,
                              self.W @ T, self.laws, F, self.names)
        return red, T
