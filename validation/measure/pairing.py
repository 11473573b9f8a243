"""Pairing measured frequencies with model modes, for :mod:`validation.measure.identify`.

:func:`track` keeps the model modes' identities through crossings (mass-weighted
cross-orthogonality), :func:`mac` compares mode shapes, :func:`nearest_pairs` assigns the
targets one to one at fixed parameters and :func:`pair_global` jointly with a linearized
fit from several starts (see the module docstring of :mod:`validation.measure.identify`,
"Pairing").  Plain numpy/scipy on arrays: no model evaluation.
"""

from __future__ import annotations

import numpy as np
import scipy.optimize

__all__ = ["track", "mac", "nearest_pairs", "pair_global"]


def track(phi_ref: np.ndarray, M: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """Order of the modes ``phi`` (n, m) that follows the reference modes' identities:
    index (m_ref,) by :func:`scipy.optimize.linear_sum_assignment` on ``1 - MAC`` with
    the mass-weighted cross-orthogonality ``(phi_ref^T M phi)^2`` (mass-normalized modes)."""
    c = (phi_ref.T @ M @ phi) ** 2
    rows, cols = scipy.optimize.linear_sum_assignment(1 - c)
    order = np.empty(phi_ref.shape[1], int)
    order[rows] = cols
    return order



def mac(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Modal assurance criterion between rows of a (m, s) and rows of b (k, s): (m, k)."""
    num = np.abs(a @ b.T) ** 2
    den = np.outer(np.sum(a * a, 1), np.sum(b * b, 1))
    return num / np.where(den > 0, den, np.inf)


def nearest_pairs(f_meas, f_model, *, outlier: float = 0.03, rel_floor: float = 2e-3,
                  mac_matrix: np.ndarray | None = None, mac_weight: float = 1.0,
                  min_mac: float = 0.0):
    """One-to-one assignment at fixed parameters (the cost of :func:`pair_global` at its
    point); targets farther than ``outlier`` from their mode, or with a MAC below
    ``min_mac``, are -1."""
    f_meas = np.asarray(f_meas, float)
    rel = (f_meas[:, None] - f_model[None, :]) / f_meas[:, None]
    cost = np.minimum(rel**2, outlier**2)
    if mac_matrix is not None:
        cost = cost + mac_weight * (1 - mac_matrix) * outlier**2
    rows, cols = scipy.optimize.linear_sum_assignment(cost / rel_floor**2)
    assign = np.full(f_meas.size, -1)
    assign[rows] = cols
    assign[np.abs(rel[np.arange(f_meas.size), assign]) > outlier] = -1
    if mac_matrix is not None:
        assign[mac_matrix[np.arange(f_meas.size), assign] < min_mac] = -1
    return assign


def pair_global(f_meas, f0, S, lo, hi, *, n_starts: int = 48, rel_floor: float = 2e-3,
                outlier: float = 0.03, max_iter: int = 20, seed: int = 0, init=None,
                mac_matrix: np.ndarray | None = None, mac_weight: float = 1.0,
                min_mac: float = 0.0):
    """Joint pairing and linearized fit from several starts (sensitivity-aware assignment).

    With the model linearized in the log-parameters, ``f(x) = f0 + S x``, alternate the
    assignment (:func:`scipy.optimize.linear_sum_assignment` on ``((f_meas - f(x)) /
    (rel_floor f_meas))^2``) and the bounded linear least-squares fit of ``x`` to it
    (:func:`scipy.optimize.lsq_linear`) until the assignment repeats, from ``x = 0`` and
    ``n_starts`` Sobol points in the bounds.  Targets farther than ``outlier`` (relative)
    from their mode are left out of the fit and marked -1 (a spurious or heavily damped
    peak must not pull the pairing); the assignment with the smallest truncated-quadratic
    score ``sum min(r^2, outlier^2)`` wins.  With ``mac_matrix`` (m, n_modes) between the
    measured and the model shapes, ``mac_weight (1 - MAC) outlier^2`` is added to every
    pair's cost and score (a MAC of 0 costs as much as an outlier), and a pair whose MAC is
    below ``min_mac`` is left out like an outlier (a frequency match with the wrong shape
    must not carry the fit).  Costs no model
    evaluation.  Returns (assignment (m,), x (n,), score).
    """
    macc = 0.0 if mac_matrix is None else mac_weight * (1 - mac_matrix) * outlier**2
    f_meas = np.asarray(f_meas, float)
    starts = [np.zeros(len(lo))]
    if n_starts > 0:
        import scipy.stats.qmc

        u = scipy.stats.qmc.Sobol(len(lo), seed=seed).random(n_starts)
        starts += list(lo + u * (hi - lo))
    def _score(assign, x):
        full = np.maximum(assign, 0)
        r = (f0[full] + S[full] @ x - f_meas) / f_meas
        r[assign < 0] = outlier
        extra = 0.0
        if mac_matrix is not None:
            k = np.flatnonzero(assign >= 0)
            extra = float(np.sum(macc[k, assign[k]]))
        return float(np.sum(np.minimum(r**2, outlier**2))) + extra

    best = (None, None, np.inf)
    if init is not None:  # the current assignment, kept unless another scores better
        best = (np.asarray(init), np.zeros(len(lo)), _score(np.asarray(init),
                                                           np.zeros(len(lo))))
    for x in starts:
        prev = None
        for _ in range(max_iter):
            f = f0 + S @ x
            rel = (f_meas[:, None] - f[None, :]) / f_meas[:, None]
            cost = (np.minimum(rel**2, outlier**2) + macc) / rel_floor**2
            rows, cols = scipy.optimize.linear_sum_assignment(cost)
            assign = np.full(f_meas.size, -1)
            assign[rows] = cols
            r_all = np.abs(rel[np.arange(f_meas.size), assign])
            assign[r_all > outlier] = -1
            if mac_matrix is not None:
                assign[mac_matrix[np.arange(f_meas.size), assign] < min_mac] = -1
            if prev is not None and np.array_equal(assign, prev):
                break
            prev = assign
            use = assign >= 0
            if use.sum() < len(lo):
                break
            A = S[assign[use]] / f_meas[use, None]
            b = (f_meas[use] - f0[assign[use]]) / f_meas[use]
            x = scipy.optimize.lsq_linear(A, b, bounds=(lo, hi)).x
        score = _score(assign, x)
        if score < best[2] - 1e-15:
            best = (assign, x, score)
    return best
