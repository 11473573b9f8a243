"""The default route to the Floquet exponents of a system given by its harmonics.

:func:`analyze` integrates the monodromy matrix (``method="batched"`` of
:func:`floquet.monodromy`: the period cut into sub-intervals integrated side by side) and takes
the basis exponents from it:

* the multipliers are the eigenvalues of ``Phi(T)``: no truncation in harmonics, so no
  convergence study in H is needed;
* the imaginary parts are unfolded by Hill's own eigenvector-centred criterion, applied to the
  Floquet solutions sampled in the period (:func:`floquet.monodromy.periodic_centroids`);
* the integration error is estimated by a second, looser run (``check_rtol``): the reported
  ``error_estimate`` is the largest multiplier change between the two, an upper bound of
  the error of the tighter run for an 8th-order method.

It falls back to :func:`floquet.hill` (``harmonics="auto"``, sparse shift-invert) when the
monodromy cannot deliver: strongly damped multipliers lost below round-off (see
:mod:`floquet.monodromy`), a piecewise or function-defined system is handled by
:func:`floquet.monodromy` directly.

For the 24-DOF AMM testbed this is ~50-100x faster than the converged dense Hill solve
(H = 25, N = 2346) and its multipliers agree with it to ~1e-11 (``validation.bench``).
"""

from __future__ import annotations

import time

import numpy as np

from .hill import hill, match_exponents
from .monodromy import monodromy
from .result import STABLE_TOL, FloquetResult
from .system import PeriodicSystem

__all__ = ["analyze"]


def analyze(system: PeriodicSystem, *, tol: float = 1e-8, rtol: float = 1e-10,
            check_rtol: float | None = 1e-8, rigid_body: str = "deflate",
            stable_tol: float = STABLE_TOL, fallback: bool = True) -> FloquetResult:
    """Basis Floquet exponents by the fastest reliable route (monodromy, Hill fallback).

    Parameters
    ----------
    system : PeriodicSystem
    tol : float
        Required accuracy of the multipliers (absolute, they are O(1)); ``success`` and
        ``converged`` are False when ``error_estimate > tol``.
    rtol : float
        Integration tolerance of the monodromy (state scaled to O(1)); atol = rtol / 100.
    check_rtol : float or None
        Tolerance of the second (error-estimating) integration; None skips it (then
        ``error_estimate`` is NaN and ``converged`` None).
    rigid_body : {"deflate", "keep"}
        As in :func:`floquet.hill`.
    stable_tol : float
        Tolerance of ``stable`` on ``|multiplier| - 1``.
    fallback : bool
        Use :func:`floquet.hill` (``harmonics="auto"``, ``method="sparse"``) when multipliers
        are lost to underflow.

    Returns
    -------
    FloquetResult
        As :func:`floquet.monodromy` (``method="monodromy"``, ``centroids``: residual harmonic
        centroid of each basis exponent, within +-0.5 when the unfolding is unambiguous),
        plus ``route`` (``"monodromy"`` or ``"hill"``), ``error_estimate`` (float),
        ``converged`` (bool or None), ``seconds``.
    """
    if not isinstance(system, PeriodicSystem):
        raise TypeError("system: expected a PeriodicSystem")
    if not (tol > 0):
        raise ValueError(f"tol: expected a positive number, got {tol!r}")
    t0 = time.perf_counter()
    res = monodromy(system, rtol=rtol, atol=rtol * 1e-2, unfold="centroid",
                    rigid_body=rigid_body, stable_tol=stable_tol)
    lost = bool(np.any(res.get("unreliable", False)))
    if (lost or not res.success) and fallback:
        h = hill(system, harmonics="auto", method="sparse", tol=tol, rigid_body=rigid_body,
                 stable_tol=stable_tol)
        h["route"] = "hill"
        h["error_estimate"] = np.nan
        h["message"] = f"monodromy unusable ({res.message}); Hill: {h.message}"
        h["seconds"] = time.perf_counter() - t0
        return h
    msgs = [res.message]
    err = np.nan
    converged = None
    if check_rtol is not None:
        chk = monodromy(system, rtol=check_rtol, atol=check_rtol * 1e-2, unfold=None,
                        rigid_body=rigid_body, stable_tol=stable_tol)
        a, b = res.multipliers, chk.multipliers
        if chk.success and a.size == b.size:
            ia, ib = match_exponents(a, b)
            err = float(np.abs(a[ia] - b[ib]).max(initial=0.0))
        converged = bool(err <= tol)
        msgs.append(f"multiplier error estimate {err:.1e} (vs run at rtol {check_rtol:g})"
                    + ("" if converged else f" above tol {tol:g}"))
    c = np.asarray(res.get("centroids", np.zeros(0)))
    amb = int(np.sum(np.abs(c) > 0.4))
    if amb:
        msgs.append(f"{amb} exponent(s) with a harmonic centroid near +-1/2: unfolding "
                    "ambiguous (e.g. inside a parametric resonance)")
    res["route"] = "monodromy"
    res["error_estimate"] = err
    res["converged"] = converged
    res["success"] = bool(res.success and converged is not False)
    res["message"] = "; ".join(m for m in msgs if m)
    res["seconds"] = time.perf_counter() - t0
    return res
