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

from floquet.hill import DENSE_MAX, DenseParts, auto_method, hill_operator, solve_and_select
from floquet.monodromy import monodromy
from floquet.result import STABLE_TOL, FloquetResult
from floquet.resultstyle import Quantity, ResultStyle, figure_axes
from floquet.rigid import split_rigid_body
from floquet.selection import get_strategy
from floquet.system import PeriodicSystem, Piece, freeze_harmonics

__all__ = [
    "CampbellResult",
    "campbell",
    "is_stable",
    "max_growth_rate",
    "scale_variation",
    "stability_map",
]


_CAMPBELL_UNITS = {
    "fundamentals_hz": ("Hz", "fundamental of each sweep point"),
    "exponents": ("rad/s", "basis Floquet exponents per point"),
    "frequencies_hz": ("Hz", "|Im(exponent)| / 2 pi per point"),
    "growth_rates": ("1/s", "Re(exponent) per point"),
    "max_growth_rate": ("1/s", "largest growth rate per point"),
    "stable": ("-", "stable per point"),
    "success": ("-", "basis resolved per point"),
    "variations": ("-", "stiffness variation scale factors"),
    "max_abs_multiplier": ("-", "largest |multiplier| per point"),
    "point_seconds": ("s", "solve time per point"),
    "eigenvalues": ("rad/s", "all Hill eigenvalues per point"),
    "is_basis": ("-", "basis marks per point"),
}


class CampbellResult(ResultStyle, OptimizeResult):
    """Arrays over the sweep; see :func:`campbell` and :func:`stability_map`.

    In the project's result style (:mod:`floquet.resultstyle`): one-line repr, HTML table,
    ``to_dataframe`` (one row per fundamental; per (fundamental, variation) point for a
    stability map), ``save``/``load`` (NPZ with units) and ``plot``.
    """

    def _is_map(self) -> bool:
        return "variations" in self

    def _status(self) -> str:
        ok = np.asarray(self.get("success", True), bool)
        return " ok" if ok.all() else f" {int((~ok).sum())} of {ok.size} points FAILED"

    def _summary(self) -> str:
        f = np.asarray(self["fundamentals_hz"], float)
        span = f"{f.min():.4g}-{f.max():.4g} Hz" if f.size else "no points"
        st = np.asarray(self.get("stable", []), bool)
        if self._is_map():
            return (f"stability map: {f.size} fundamentals ({span}) x "
                    f"{len(self['variations'])} variations, {int((~st).sum())} of {st.size} "
                    "points not stable")
        p = np.asarray(self["exponents"]).shape[-1] if "exponents" in self else 0
        return (f"Campbell: {f.size} fundamentals ({span}), {p} exponents each, "
                f"{int(st.sum())} of {st.size} stable")

    def _quantities(self) -> dict:
        out = {}
        for k, (unit, what) in _CAMPBELL_UNITS.items():
            if k in self:
                out[k] = Quantity(np.asarray(self[k]), unit, what)
        return out

    def _columns(self):
        f = np.asarray(self["fundamentals_hz"], float)
        if self._is_map():
            v = np.asarray(self["variations"], float)
            ff, vv = np.meshgrid(f, v)
            g = np.asarray(self["max_growth_rate"], float)
            return (("point", Quantity(np.arange(ff.size), "-")),
                    {"fundamental_hz": Quantity(ff.ravel(), "Hz"),
                     "variation": Quantity(vv.ravel(), "-"),
                     "max_growth_rate": Quantity(g.ravel(), "1/s"),
                     "stable": Quantity(np.asarray(self["stable"]).ravel(), "-")})
        return (("fundamental_hz", Quantity(f, "Hz")),
                {"max_growth_rate": Quantity(np.asarray(self["max_growth_rate"]), "1/s"),
                 "stable": Quantity(np.asarray(self["stable"]), "-"),
                 "success": Quantity(np.asarray(self["success"]), "-")})

    def _metadata(self) -> dict:
        out = {}
        for k in ("harmonics", "hill_size", "rigid_body", "seconds"):
            if k in self:
                v = self[k]
                out[k] = v.item() if isinstance(v, np.generic) else v
        for k in ("messages", "routes"):
            if k in self:
                out[k] = [str(x) for x in self[k]]
        return out

    @classmethod
    def _from_saved(cls, arrays: dict, meta: dict):
        return cls(**arrays, **meta.get("metadata", {}))

    def plot(self, ax=None):
        """Campbell: basis frequencies (Hz) over the fundamental (Hz), unstable points in
        red; stability map: max growth rate over fundamental and variation."""
        fig, (a,) = figure_axes(ax)
        f = np.asarray(self["fundamentals_hz"], float)
        if self._is_map():
            pc = a.pcolormesh(f, np.asarray(self["variations"], float),
                              np.asarray(self["max_growth_rate"], float), shading="nearest",
                              cmap="RdBu_r")
            fig.colorbar(pc, ax=a, label="max growth rate (1/s)")
            a.set_xlabel("fundamental (Hz)")
            a.set_ylabel("stiffness variation factor (-)")
            return fig
        fr = np.asarray(self["frequencies_hz"], float)
        st = np.asarray(self["stable"], bool)
        a.plot(f, fr, "k.", ms=2)
        if (~st).any():
            a.plot(f[~st], fr[~st], "r.", ms=3)
        a.plot([], [], "k.", label="basis frequency (stable point)")
        a.plot([], [], "r.", label="basis frequency (unstable point)")
        a.set_xlabel("fundamental (Hz)")
        a.set_ylabel("basis frequency (Hz)")
        a.set_xlim(f.min(), f.max())
        a.legend(fontsize=8)
        return fig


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
    return replace(system, K_harmonics=freeze_harmonics(Kh))


def campbell(system: PeriodicSystem, fundamentals_hz, *, harmonics: int = 8,
             strategy: str = "eigenvector", strategy_options: dict | None = None,
             method: str = "auto", around_hz=None, k: int | None = None,
             rigid_body: str = "deflate", keep_eigenvalues: bool = False,
             stable_tol: float = STABLE_TOL, dense_max: int = DENSE_MAX,
             route: str = "hill", rtol: float = 1e-10) -> CampbellResult:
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
        and ``is_basis`` (ns, N) (Hill points only).
    route : {"hill", "monodromy", "auto"}
        ``hill``: the Hill solve at every point.  ``monodromy``: :func:`floquet.monodromy`
        (batched, centroid unfolding; exact, no truncation in H) at every point; its cost grows
        with the period (1 / f) and strongly damped multipliers underflow at long periods.
        ``auto``: per point the cheaper of the two, predicted from one timed Hill solve (at
        the lowest fundamental) and one timed monodromy (at the highest, scaled by the
        period), Hill wherever the monodromy would underflow (``-min Re(lambda_0) T > 30``)
        or fails.  ``routes`` (ns,) says which was used.
    rtol : float
        Integration tolerance of the monodromy points.

    Returns
    -------
    CampbellResult
        ``fundamentals_hz`` (ns,), ``exponents`` (ns, p) with ``p = 2 (n - rigid_body)``
        (NaN where the basis was not identified), ``frequencies_hz`` (ns, p), ``growth_rates``
        (ns, p) = Re, ``max_growth_rate`` (ns,), ``stable`` (ns,), ``success`` (ns,),
        ``messages`` (list), ``harmonics``, ``hill_size``, ``rigid_body``, ``seconds``
        (total), ``point_seconds`` (ns,) (per fundamental, after the shared set-up),
        ``routes`` (ns,) (``"hill"`` or ``"monodromy"``).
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
    dense = method == "dense" or (method == "auto" and auto_method(op, dense_max) == "dense")
    parts = DenseParts(op) if dense else None
    if route not in ("hill", "monodromy", "auto"):
        raise ValueError(f"route: expected 'hill', 'monodromy' or 'auto', got {route!r}")
    hill_args = (strategy, dict(strategy_options or {}), method, around_hz, k, dense_max, parts)
    sweep = _CampbellSweep(sys_e, op, f, route, hill_args, rtol, stable_tol, keep_eigenvalues)
    sweep.run()
    T = 1.0 / f
    ex, ok = sweep.ex, sweep.ok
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
        messages=sweep.msgs,
        harmonics=int(harmonics),
        hill_size=op.size,
        rigid_body=r,
        seconds=time.perf_counter() - t0,
        point_seconds=sweep.point_seconds,
        routes=sweep.routes,
    )
    if keep_eigenvalues:
        out["eigenvalues"] = _stack(sweep.eigs)
        out["is_basis"] = _stack(sweep.basis, fill=False)
    return out


class _CampbellSweep:
    """The points of a :func:`campbell` sweep, each by Hill or by the monodromy (``route``).

    Fills ``ex`` (ns, p), ``ok``, ``msgs``, ``eigs``, ``basis``, ``point_seconds`` and
    ``routes`` per fundamental; ``route="auto"`` times the first Hill point (lowest
    fundamental) and the first monodromy point (highest) and picks the cheaper per point.
    """

    def __init__(self, sys_e, op, f, route, hill_args, rtol, stable_tol, keep_eigenvalues):
        self.sys_e, self.op, self.f, self.route = sys_e, op, f, route
        self.hill_args, self.rtol, self.stable_tol = hill_args, rtol, stable_tol
        self.keep_eigenvalues = keep_eigenvalues
        p, ns = 2 * sys_e.n, f.size
        self.p = p
        self.ex = np.full((ns, p), np.nan + 0j)
        self.ok = np.zeros(ns, dtype=bool)
        self.msgs = [""] * ns
        self.eigs, self.basis = [None] * ns, [None] * ns
        self.point_seconds = np.zeros(ns)
        self.routes = np.array(["hill"] * ns, dtype=object)
        lam0 = np.linalg.eigvals(op.mean)  # scaled mean state matrix: same eigenvalues
        self.decay = float(max(-lam0.real.min(initial=0.0), 0.0))
        self.cost = {"hill": None, "monodromy": None}  # seconds; monodromy at f_ref
        self.f_ref = float(f.max())

    def run(self):
        order = np.argsort(self.f)
        if self.route == "auto":  # time the Hill point first (lowest f), then the monodromy
            order = np.concatenate([order[:1], order[:0:-1]])
        for i in order:
            tp = time.perf_counter()
            if self._choose(self.f[i]) != "monodromy" or not self._monodromy_point(i):
                self._hill_point(i)
            self.point_seconds[i] = time.perf_counter() - tp

    def _choose(self, fi) -> str:
        if self.route != "auto":
            return self.route
        cost = self.cost
        if self.decay / fi > 30.0 or cost["hill"] is None:
            return "hill"
        if cost["monodromy"] is None:
            return "monodromy"
        return "monodromy" if cost["monodromy"] * self.f_ref / fi < cost["hill"] else "hill"

    def _monodromy_point(self, i) -> bool:
        """The monodromy at point ``i``; False when it is to be replaced by Hill."""
        fi = self.f[i]
        t1 = time.perf_counter()
        res = monodromy(self.sys_e.with_period(1.0 / fi), rtol=self.rtol,
                        atol=self.rtol * 1e-2, unfold="centroid", rigid_body="keep",
                        stable_tol=self.stable_tol)
        bad = (not res.success) or bool(np.any(res.get("unreliable", False)))
        if self.cost["monodromy"] is None:
            self.cost["monodromy"] = (time.perf_counter() - t1) * fi / self.f_ref
        if bad and self.route != "monodromy":
            return False
        self.ex[i] = res.exponents
        self.ok[i] = not bad
        self.routes[i] = "monodromy"
        self.msgs[i] = "" if not bad else res.message
        self.eigs[i], self.basis[i] = np.zeros(0, complex), np.zeros(0, bool)
        return True

    def _hill_point(self, i):
        p = self.p
        t1 = time.perf_counter()
        strategy, opts, method, around_hz, k, dense_max, parts = self.hill_args
        fields = solve_and_select(self.op, 2 * np.pi * self.f[i], p, strategy, opts, method,
                                  around_hz, k, dense_max, parts)
        if self.cost["hill"] is None:
            self.cost["hill"] = time.perf_counter() - t1
        u = fields["unfolded_exponents"]
        problems = fields["problems"]
        if u.size == p and not problems:
            self.ex[i] = u
            self.ok[i] = True
        elif fields["partial"] and u.size:
            self.ex[i, : min(u.size, p)] = u[:p]
            self.ok[i] = not problems
        self.msgs[i] = "; ".join(problems)
        if self.keep_eigenvalues:
            self.eigs[i] = fields["eigenvalues"]
            self.basis[i] = fields["is_basis"]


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
