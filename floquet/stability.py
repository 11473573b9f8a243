"""Stability measures and parameter sweeps (Campbell diagrams, stability maps); arrays only.

For a gearbox the mesh stiffness is periodic in the mesh *phase*, so its harmonics ``K_j`` do not
depend on speed and only the fundamental ``w`` changes: the Hill matrix at fundamental ``w`` is
``H0 + w D`` (:class:`floquet.HillOperator`).  :func:`campbell` assembles ``H0`` and ``D`` once,
in their dense real (centro-Hermitian) form for the dense solver
(:class:`floquet.hill.DenseParts`), and per fundamental only adds ``w D`` and solves, so a sweep
costs one eigen-solve per point.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
from scipy.optimize import OptimizeResult

from .hill import DENSE_MAX, DenseParts, _solve, hill_operator
from .monodromy import monodromy
from .result import STABLE_TOL, FloquetResult
from .rigid import split_rigid_body
from .selection import get_strategy
from .system import PeriodicSystem, Piece, _freeze_harmonics

__all__ = [
    "CampbellResult",
    "campbell",
    "is_stable",
    "max_growth_rate",
    "scale_variation",
    "stability_map",
]


class CampbellResult(OptimizeResult):
    """Arrays over the sweep; see :func:`campbell` and :func:`stability_map`."""


def max_growth_rate(result_or_exponents) -> float:
    """Largest real part of the basis exponents (1/s); > 0 means growth (instability)."""
    ex = result_or_exponents
    if isinstance(ex, FloquetResult):
        ex = ex["exponents"]
    ex = np.asarray(ex, dtype=complex)
    return float(ex.real.max()) if ex.size else -np.inf


def is_stable(result_or_exponents, period: float | None = None,
              tol: float = STABLE_TOL) -> bool:
    """All multipliers ``|exp(lambda T)| <= 1 + tol``.

    Parameters
    ----------
    result_or_exponents : FloquetResult or complex array_like
    period : float, optional
        Needed with bare exponents (s).
    tol : float
    """
    if isinstance(result_or_exponents, FloquetResult):
        mu = np.asarray(result_or_exponents["multipliers"])
    else:
        if period is None:
            raise ValueError("period: needed to turn exponents into multipliers")
        mu = np.exp(np.asarray(result_or_exponents, dtype=complex) * period)
    return bool(np.all(np.abs(mu) <= 1 + tol))


def scale_variation(system: PeriodicSystem, factor: float) -> PeriodicSystem:
    """Same mean, time-varying part of K scaled: ``K_0 + factor (K(t) - K_0)``.

    Piecewise systems: ``K_i -> K_0 + factor (K_i - K_0)``; harmonic systems: ``K_j -> factor
    K_j`` for ``j != 0``.  (Not for ``from_function`` systems with a kept ``K_function``.)
    """
    f = float(factor)
    if system.is_piecewise:
        K0 = system.K_harmonic(0).real
        pieces = tuple(Piece(K0 + f * (p.K - K0), p.C, p.duration) for p in system.pieces)
        return replace(system, pieces=pieces)
    if system.K_function is not None:
        raise ValueError("system: scale_variation needs a harmonic or piecewise system")
    Kh = {j: (v if j == 0 else v * f) for j, v in system.K_harmonics.items()}
    return replace(system, K_harmonics=_freeze_harmonics(Kh))


def campbell(system: PeriodicSystem, fundamentals_hz, *, harmonics: int = 8,
             strategy: str = "eigenvector", strategy_options: dict | None = None,
             method: str = "auto", around_hz=None, k: int | None = None,
             rigid_body: str = "deflate", keep_eigenvalues: bool = False,
             stable_tol: float = STABLE_TOL, dense_max: int = DENSE_MAX) -> CampbellResult:
    """Basis frequencies and growth rates over fundamentals (speeds), Hill matrix reused.

    Parameters
    ----------
    system : PeriodicSystem
        Coefficients in phase; its own period is ignored, each point uses ``1 / f``.
    fundamentals_hz : array_like, shape (ns,)
        Fundamental frequencies ``f = 1 / T`` (Hz), e.g. proportional to the shaft speed.
    harmonics : int
        Truncation H (fixed over the sweep; check it with ``hill(..., harmonics="auto")`` at the
        highest speed of interest).
    strategy, strategy_options, method, around_hz, k, rigid_body, dense_max
        As in :func:`floquet.hill`.
    keep_eigenvalues : bool
        Also return all Hill eigenvalues per point (sidebands), ``eigenvalues`` (ns, N),
        and ``is_basis`` (ns, N).

    Returns
    -------
    CampbellResult
        ``fundamentals_hz`` (ns,), ``exponents`` (ns, p) with ``p = 2 (n - rigid_body)``
        (NaN where the basis was not identified), ``frequencies_hz`` (ns, p), ``growth_rates``
        (ns, p) = Re, ``max_growth_rate`` (ns,), ``stable`` (ns,), ``success`` (ns,),
        ``messages`` (list), ``harmonics``, ``hill_size``, ``rigid_body``, ``seconds``
        (total), ``point_seconds`` (ns,) (per fundamental, after the shared set-up).
    """
    f = np.atleast_1d(np.asarray(fundamentals_hz, dtype=float))
    if f.ndim != 1 or not np.all(np.isfinite(f)) or np.any(f <= 0):
        raise ValueError("fundamentals_hz: expected positive finite frequencies")
    get_strategy(strategy)
    t0 = time.perf_counter()
    if rigid_body == "deflate":
        split = split_rigid_body(system)
        sys_e, r = split.system, split.count
    elif rigid_body == "keep":
        sys_e, r = system, 0
    else:
        raise ValueError(f"rigid_body: expected 'deflate' or 'keep', got {rigid_body!r}")
    op = hill_operator(sys_e, harmonics)
    p = 2 * sys_e.n
    ns = f.size
    ex = np.full((ns, p), np.nan + 0j)
    ok = np.zeros(ns, dtype=bool)
    msgs = []
    eigs, basis = [], []
    opts = dict(strategy_options or {})
    dense = method == "dense" or (method == "auto" and op.size <= dense_max)
    parts = DenseParts(op) if dense else None
    point_seconds = np.zeros(ns)
    for i, fi in enumerate(f):
        tp = time.perf_counter()
        w = 2 * np.pi * fi
        fields = _solve(op, w, p, strategy, opts, method, around_hz, k, dense_max, parts)
        u = fields["unfolded_exponents"]
        problems = fields["problems"]
        if u.size == p and not problems:
            ex[i] = u
            ok[i] = True
        elif fields["partial"] and u.size:
            ex[i, : min(u.size, p)] = u[:p]
            ok[i] = not problems
        msgs.append("; ".join(problems))
        if keep_eigenvalues:
            eigs.append(fields["eigenvalues"])
            basis.append(fields["is_basis"])
        point_seconds[i] = time.perf_counter() - tp
    T = 1.0 / f
    with np.errstate(invalid="ignore"):
        growth = ex.real
        mg = np.nanmax(np.where(np.isnan(growth), -np.inf, growth), axis=1)
        stable = np.exp(mg * T) <= 1 + stable_tol
    out = CampbellResult(
        fundamentals_hz=f,
        exponents=ex,
        frequencies_hz=np.abs(ex.imag) / (2 * np.pi),
        growth_rates=growth,
        max_growth_rate=mg,
        stable=stable & ok,
        success=ok,
        messages=msgs,
        harmonics=int(harmonics),
        hill_size=op.size,
        rigid_body=r,
        seconds=time.perf_counter() - t0,
        point_seconds=point_seconds,
    )
    if keep_eigenvalues:
        out["eigenvalues"] = _stack(eigs)
        out["is_basis"] = _stack(basis, fill=False)
    return out


def _stack(rows, fill=np.nan):
    width = max(len(x) for x in rows)
    dtype = np.asarray(rows[0]).dtype
    out = np.full((len(rows), width), fill, dtype=dtype)
    for i, x in enumerate(rows):
        out[i, : len(x)] = x
    return out


def stability_map(system, fundamentals_hz, variations=None, *, method: str = "hill",
                  harmonics: int = 8, stable_tol: float = STABLE_TOL, **options) -> CampbellResult:
    """Maximum growth rate over fundamentals x stiffness variations (or x a list of systems).

    Parameters
    ----------
    system : PeriodicSystem or sequence of PeriodicSystem
        One system (varied by :func:`scale_variation` with ``variations``) or one per row.
    fundamentals_hz : array_like, shape (ns,)
    variations : array_like, shape (nv,), optional
        Factors on the time-varying part of K (with a single system).
    method : {"hill", "monodromy"}
        ``hill``: :func:`campbell` per row (Hill matrix reused over fundamentals);
        ``monodromy``: :func:`floquet.monodromy` per point (exact for piecewise systems,
        no basis selection involved).
    harmonics : int
        Hill truncation.
    **options
        Passed to :func:`campbell` or :func:`floquet.monodromy`.

    Returns
    -------
    CampbellResult
        ``fundamentals_hz`` (ns,), ``variations`` (nv,) or None, ``max_growth_rate``
        (nv, ns) (1/s), ``stable`` (nv, ns), ``success`` (nv, ns), ``max_abs_multiplier``
        (nv, ns).
    """
    f = np.atleast_1d(np.asarray(fundamentals_hz, dtype=float))
    if isinstance(system, PeriodicSystem):
        if variations is None:
            systems = [system]
        else:
            variations = np.atleast_1d(np.asarray(variations, dtype=float))
            systems = [scale_variation(system, v) for v in variations]
    else:
        systems = list(system)
        if variations is not None:
            raise ValueError(
                "variations: give either one system and variations, or a list of systems"
            )
    nv, ns = len(systems), f.size
    mg = np.full((nv, ns), np.nan)
    ok = np.zeros((nv, ns), dtype=bool)
    for i, s in enumerate(systems):
        if method == "hill":
            c = campbell(s, f, harmonics=harmonics, stable_tol=stable_tol, **options)
            mg[i] = np.where(c["success"], c["max_growth_rate"], np.nan)
            ok[i] = c["success"]
        elif method == "monodromy":
            for j, fj in enumerate(f):
                res = monodromy(s.with_period(1.0 / fj), stable_tol=stable_tol, **options)
                mu = np.abs(res["multipliers"])
                mg[i, j] = np.log(mu.max()) * fj if mu.size else -np.inf
                ok[i, j] = bool(res["success"])
        else:
            raise ValueError(f"method: expected 'hill' or 'monodromy', got {method!r}")
    with np.errstate(invalid="ignore"):
        mabs = np.exp(mg / f[None, :])
        stable = (mabs <= 1 + stable_tol) & ok
    return CampbellResult(fundamentals_hz=f, variations=variations, max_growth_rate=mg,
                          stable=stable, success=ok, max_abs_multiplier=mabs)
