"""Modal reduction of a periodic system to the mean system's modes below a cutoff.

A structural model built for accuracy below a few kHz (a Ritz basis enriched with static
shapes, a beam mesh) also has modes far above: they cost the Floquet analysis most of its
time (the monodromy integration steps with the highest frequency, the Hill matrix grows with
every state) and none of its answer below the cutoff.  :func:`reduce_modal` projects

    M x'' + C(t) x' + K(t) x = f(t)

on the undamped modes of the mean system ``(K_0, M)`` below ``cutoff_hz`` (rigid-body modes
included), optionally augmented by the *static correction* of the modes left out: the
residual flexibility ``sum_{dropped} phi phi^T / lambda`` applied to the column space of the
time-varying part of K and C (for a gearbox, the mesh vectors ``w_i``).  That restores the
quasi-static deflection shapes the kept modes cannot represent, so the stiffness variation
still acts on the right static deformation and the error of the kept exponents falls from
first to second order in ``f / cutoff``.  The correction vectors are M-orthogonal to the kept
modes by construction; they are M-orthonormalised among themselves.

The reduced coordinates are ``x = T q``; outputs of the full system ``y = R x`` become
``y = (R T) q``.  The reduction is checked against the unreduced solve in the tests; its
error is the modal truncation's, reported by the caller (compare two cutoffs).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from floquet.errors import ShapeError
from floquet.rigid import split_rigid_body
from floquet.system import PeriodicSystem

__all__ = ["ReducedSystem", "reduce_modal"]


@dataclass(frozen=True)
class ReducedSystem:
    """A periodic system reduced by :func:`reduce_modal`.

    Attributes
    ----------
    system : PeriodicSystem
        The reduced system on ``q`` (size ``r``).
    basis : ndarray, shape (n, r)
        ``x = basis @ q``: kept modes (mass-normalised) then static-correction vectors.
    frequencies_hz : ndarray, shape (n_modes,)
        Undamped frequencies of the kept modes of the mean system (Hz).
    n_modes, n_static : int
        Number of kept modes (rigid-body motions included) and of static-correction vectors.
    cutoff_hz : float
    dropped_min_hz : float
        Lowest frequency left out (NaN when none).
    """

    system: PeriodicSystem
    basis: np.ndarray = field(repr=False)
    frequencies_hz: np.ndarray = field(repr=False)
    n_modes: int
    n_static: int
    cutoff_hz: float
    dropped_min_hz: float

    def expand(self, q) -> np.ndarray:
        """Full coordinates ``x = basis @ q`` for ``q`` of shape (r,) or (r, ...)."""
        return np.tensordot(self.basis, np.asarray(q), axes=(1, 0))


def _range_of(blocks, n: int, rtol: float = 1e-10) -> np.ndarray:
    """Orthonormal basis (n, p) of the joint column space of real/imag parts of ``blocks``."""
    cols = [b for blk in blocks for b in (np.real(blk), np.imag(blk))
            if np.abs(b).max() > 0]
    if not cols:
        return np.zeros((n, 0))
    U, s, _ = np.linalg.svd(np.hstack(cols), full_matrices=False)
    return U[:, s > rtol * s[0]]


def reduce_modal(system: PeriodicSystem, cutoff_hz: float, *,
                 static_correction: bool = True, loads=None) -> ReducedSystem:
    """Reduce ``system`` to the modes of its mean system below ``cutoff_hz``.

    Parameters
    ----------
    system : PeriodicSystem
        Given by harmonics (``from_harmonics``/``from_samples``/``from_function``) or
        piecewise; M constant.
    cutoff_hz : float
        Keep the undamped modes of ``(K_0, M)`` with frequency below this (Hz; SI input).
    static_correction : bool
        Add the residual-flexibility vectors of the dropped modes on the column space of the
        time-varying part of K and C (default True).
    loads : array_like, shape (n,) or (n, p), optional
        Force patterns (static load, input locations of a forced or random excitation) whose
        residual static response is added to the static correction too.

    Returns
    -------
    ReducedSystem
    """
    if not np.isfinite(cutoff_hz) or cutoff_hz <= 0:
        raise ShapeError("cutoff_hz", f"expected a positive frequency (Hz), got {cutoff_hz!r}")
    M = np.asarray(system.M)
    n = M.shape[0]
    if system.is_piecewise:
        T = system.period
        K0 = sum(p.K * p.duration for p in system.pieces) / T
        varying = [p.K - K0 for p in system.pieces]
        C_list = [p.C for p in system.pieces]
        C0 = sum(c * p.duration for c, p in zip(C_list, system.pieces, strict=True)) / T
        varying += [c - C0 for c in C_list]
    else:
        K0 = np.real(system.K_harmonics[0])
        varying = [K for j, K in system.K_harmonics.items() if j > 0]
        varying += [C for j, C in system.C_harmonics.items() if j > 0]
    K0 = 0.5 * (K0 + K0.T)
    # rigid-body motions (the free drive train's rotation: K(t) r = C(t) r = 0 for all t)
    # are kept exactly and stay exactly free in the reduced system
    split = split_rigid_body(system)
    R = split.R if split.count else np.zeros((n, 0))
    E = split.E if split.count else np.eye(n)
    lam, phi = scipy.linalg.eigh(E.T @ K0 @ E, E.T @ M @ E)
    phi = E @ phi
    omega_c2 = (2 * np.pi * cutoff_hz) ** 2
    keep = lam < omega_c2
    if not np.any(keep):
        raise ShapeError("cutoff_hz", f"{cutoff_hz:g} Hz is below the lowest elastic mode "
                         f"({np.sqrt(max(lam[0], 0)) / (2 * np.pi):.4g} Hz)")
    cols = [R, phi[:, keep]]
    n_static = 0
    dropped = ~keep
    if static_correction and np.any(dropped):
        V = _range_of(varying, n)
        if loads is not None:
            F = np.asarray(loads, dtype=float).reshape(n, -1)
            V = np.hstack([V, F[:, np.abs(F).max(axis=0) > 0]])
        if V.shape[1]:
            Pd = phi[:, dropped]
            X = Pd @ ((Pd.T @ V) / lam[dropped][:, None])  # residual flexibility on range(V)
            # M-orthonormalise (they are M-orthogonal to the kept modes already)
            G = X.T @ M @ X
            g, V = scipy.linalg.eigh(G)
            ok = g > 1e-12 * g.max()
            X = X @ (V[:, ok] / np.sqrt(g[ok]))
            cols.append(X)
            n_static = X.shape[1]
    basis = np.hstack(cols)
    r = R.shape[1]

    def proj(A):
        B = basis.T @ A @ basis
        if r:  # exactly free: the rigid motions carry no stiffness or damping
            B[:r, :] = 0.0
            B[:, :r] = 0.0
        return B

    forcing = system.forcing
    if forcing is not None and not callable(forcing):
        forcing = np.tensordot(np.asarray(forcing), basis, axes=(-1, 0))
    Mr = basis.T @ M @ basis
    Mr = 0.5 * (Mr + Mr.T)
    if callable(forcing):
        def forcing(t, _f=system.forcing):
            return basis.T @ np.asarray(_f(t))
    if system.is_piecewise:
        red = PeriodicSystem.piecewise(Mr, [proj(p.C) for p in system.pieces],
                                       [proj(p.K) for p in system.pieces],
                                       [p.duration for p in system.pieces], forcing=forcing)
    else:
        Kr = {j: proj(K) for j, K in system.K_harmonics.items()}
        Cr = {j: proj(C) for j, C in system.C_harmonics.items()}
        if set(Cr) == {0}:
            Cr = np.real(Cr[0])
        red = PeriodicSystem.from_harmonics(Mr, Cr, Kr, system.period, forcing=forcing)
    f_kept = np.concatenate([np.zeros(r), np.sqrt(np.maximum(lam[keep], 0.0)) / (2 * np.pi)])
    f_drop = np.sqrt(lam[dropped]) / (2 * np.pi) if np.any(dropped) else np.array([np.nan])
    return ReducedSystem(red, basis, f_kept, r + int(keep.sum()), n_static,
                         float(cutoff_hz), float(f_drop.min()))
