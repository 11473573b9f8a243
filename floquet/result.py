"""Result bunch of the Floquet analyses (like :class:`scipy.integrate.OdeResult`)."""

from __future__ import annotations

import numpy as np
from scipy.optimize import OptimizeResult

from floquet.resultstyle import Quantity, ResultStyle, figure_axes

__all__ = ["FloquetResult", "order_exponents", "stability_fields"]

#: Default tolerance on ``|multiplier| - 1`` for :attr:`FloquetResult.stable`.
STABLE_TOL = 1e-6


class FloquetResult(ResultStyle, OptimizeResult):
    """Outcome of :func:`floquet.hill` or :func:`floquet.monodromy`; a dict with attributes.

    Common attributes
    -----------------
    method : str
        ``"hill"`` or ``"monodromy"``.
    success : bool
        False when the basis could not be identified, the integration failed, or convergence
        in the harmonics was requested and not reached; ``message`` says why.
    message : str
    exponents : complex ndarray, shape (2n - 2 r,)
        Basis Floquet exponents (rad/s; ``r`` = ``rigid_body``), ordered by ascending
        ``|Im|``, positive imaginary part first within a conjugate pair.
    multipliers : complex ndarray, same shape
        ``exp(exponents * period)``.
    frequencies_hz : ndarray, same shape
        ``|Im(exponent)| / 2 pi`` of the unfolded exponents (Hz).
    stable : bool
        All ``|multipliers| <= 1 + stable_tol``, shown: False when stability could not be
        determined (``stability_determined`` False, e.g. an incomplete or unresolved Hill
        basis).  Hill: from all resolved Hill eigenvalues, not from the basis alone.
    stability_determined : bool
        True when ``stable`` rests on all exponents (Hill: complete resolved basis, or a
        resolved growing eigenvalue found; monodromy: always, the multipliers lost by
        underflow are below round-off of the largest).
    max_growth_rate : float
        Largest growth rate ``Re(exponent)`` (1/s) (Hill: over all resolved eigenvalues).
    period, omega : float
        Period (s) and fundamental ``2 pi / period`` (rad/s).
    rigid_body : int
        Number of rigid-body (zero-exponent Jordan pair) modes detected and kept out of the
        basis.

    Hill only: ``eigenvalues`` (all Hill eigenvalues, shape (N,)), ``is_basis`` (bool (N,)),
    ``centroids`` (energy-weighted mean harmonic index of each eigenvector, (N,)),
    ``harmonics``, ``hill_size``, ``strategy``, ``converged`` (True/False, or None when
    convergence was not checked), ``convergence`` (list of dicts: harmonics, hill_size,
    change, seconds), ``harmonic_energies`` ((2H + 1, 2n - 2r): energy fraction of each basis
    eigenvector, in ``exponents`` order, on harmonics -H..H: the weight of its sideband at
    ``exponent + i j w``), ``edge_energy`` (largest energy fraction of a basis eigenvector on the
    truncation harmonics +-H).

    Monodromy only: ``monodromy`` (the (2n, 2n) matrix), ``folded_exponents`` (Im in the
    strip (-w/2, w/2]), ``unreliable`` (bool mask: multiplier below round-off of the largest,
    i.e. a strongly damped exponent lost by underflow: its ``exponents``,
    ``folded_exponents``, ``multipliers`` and ``frequencies_hz`` entries are NaN and
    ``success`` is False), ``integration`` (details).
    """

    # ------------------------------------------------ result style (floquet.resultstyle)
    def _summary(self) -> str:
        f = np.asarray(self.get("frequencies_hz", []), float)
        f = f[np.isfinite(f)]
        span = f"{f.min():.4g}-{f.max():.4g} Hz" if f.size else "no frequencies"
        stable = self.get("stable")
        growth = self.get("max_growth_rate", np.nan)
        if stable is None or self.get("stability_determined") is False:
            verdict = "stability undetermined"
        else:
            verdict = "stable" if stable else "UNSTABLE"
        return (f"{self.get('method', '?')}, {np.asarray(self.get('exponents', [])).size} "
                f"exponents, {span}, {verdict} (max growth {growth:.3g} 1/s)")

    def _quantities(self) -> dict:
        q = {"exponents": Quantity(np.asarray(self["exponents"]), "rad/s",
                                   "basis Floquet exponents"),
             "multipliers": Quantity(np.asarray(self["multipliers"]), "-",
                                     "exp(exponent x period)"),
             "frequencies_hz": Quantity(np.asarray(self["frequencies_hz"], float), "Hz",
                                        "|Im(exponent)| / 2 pi, unfolded")}
        if "eigenvalues" in self:
            q["eigenvalues"] = Quantity(np.asarray(self["eigenvalues"]), "rad/s",
                                        "all Hill eigenvalues")
            q["is_basis"] = Quantity(np.asarray(self["is_basis"]), "-", "basis marks")
        return q

    def _columns(self):
        ex = np.asarray(self["exponents"])
        return (("exponent", Quantity(np.arange(ex.size), "-", "index")),
                {"frequency_hz": Quantity(np.asarray(self["frequencies_hz"], float), "Hz"),
                 "growth_rate": Quantity(ex.real, "1/s", "Re(exponent)"),
                 "multiplier_abs": Quantity(np.abs(np.asarray(self["multipliers"])), "-")})

    def _metadata(self) -> dict:
        keys = ("method", "success", "message", "period", "omega", "stable",
                "stability_determined", "max_growth_rate", "rigid_body", "harmonics",
                "hill_size")
        out = {}
        for k in keys:
            if k in self:
                v = self[k]
                out[k] = v.item() if isinstance(v, np.generic) else v
        return out

    @classmethod
    def _from_saved(cls, arrays: dict, meta: dict):
        return cls(**arrays, **meta.get("metadata", {}))

    def plot(self, ax=None):
        """Basis exponents: growth rate (1/s) against frequency (Hz); returns the figure."""
        fig, (a,) = figure_axes(ax)
        ex = np.asarray(self["exponents"])
        f = np.asarray(self["frequencies_hz"], float)
        a.plot(f, ex.real, "o", ms=4, mfc="none", label="basis exponent")
        a.axhline(0.0, color="k", lw=0.6)
        a.set_xlabel("frequency (Hz)")
        a.set_ylabel("growth rate Re(exponent) (1/s)")
        a.set_title(f"Floquet exponents ({self.get('method', '')}): {self._summary()}",
                    fontsize=8)
        a.legend(fontsize=8)
        return fig

    @property
    def positive_frequencies_hz(self) -> np.ndarray:
        """One frequency per oscillating mode: those of the exponents with ``Im > 0``, ascending."""
        ex = np.asarray(self["exponents"])
        f = np.abs(ex.imag[ex.imag > 0]) / (2 * np.pi)
        return np.sort(f)


def order_exponents(exponents: np.ndarray) -> np.ndarray:
    """Indices sorting exponents by ``|Im|``, then positive ``Im`` first, then ``Re``."""
    ex = np.asarray(exponents)
    return np.lexsort((ex.real, -np.sign(np.round(ex.imag, 12)), np.round(np.abs(ex.imag), 9)))


def stability_fields(exponents: np.ndarray, period: float, stable_tol: float = STABLE_TOL) -> dict:
    """``multipliers``, ``frequencies_hz``, ``stable``, ``max_growth_rate`` of basis exponents."""
    ex = np.asarray(exponents, dtype=complex)
    mult = np.exp(ex * period)
    return {
        "multipliers": mult,
        "frequencies_hz": np.abs(ex.imag) / (2 * np.pi),
        "stable": bool(np.all(np.abs(mult) <= 1.0 + stable_tol)) if ex.size else True,
        "max_growth_rate": float(ex.real.max()) if ex.size else -np.inf,
    }
