"""Choice of the basis exponents among the redundant Hill eigenvalues.

The truncated Hill matrix with harmonics ``-H..H`` has ``(2H + 1) 2n`` eigenvalues; the exact
ones come in families ``lambda + i m w`` (all integers m) whose eigenvectors are the same
harmonic coefficients shifted by ``m`` blocks.  One member per family is the basis exponent.
Strategies live in :data:`STRATEGIES`, keyed by name:

``"eigenvector"`` (default)
    The member whose eigenvector energy is centred on harmonic 0: smallest ``|c|`` with the
    centroid ``c = sum_j j e_j`` of the block energies ``e_j = |u_j|^2 / |u|^2`` (ties at
    ``c = +-1/2``, e.g. inside a parametric tongue, go to ``Im >= 0``).  Its imaginary part is
    the physical (unfolded) frequency.
``"strip"``
    The member whose imaginary part lies in the fundamental strip ``-w/2 < Im <= w/2``
    (option ``strip="symmetric"``, default) or ``0 <= Im < w`` (``strip="positive"``); among
    several candidates in the strip the most centred one.  The selected exponents are folded;
    the unfolded frequency is recovered from the centroid, ``Im + round(c) w``.

Both walk the candidates from the most centred on and skip any candidate of a family that
already has a member (eigenvalue within tolerance of ``lambda_a + i m w``, ``m != 0``, and its
eigenvector the shifted eigenvector of the accepted one), so a truncation artefact cannot be
taken as a second member.  A strategy is a callable ``f(modes, n_basis, **options) -> mask``;
add one with :func:`register_strategy`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from floquet.resultstyle import ResultFields

__all__ = [
    "STRATEGIES",
    "HillModes",
    "get_strategy",
    "register_strategy",
    "same_family",
]


@dataclass(frozen=True, eq=False, repr=False)
class HillModes(ResultFields):
    """Hill eigenpairs prepared for a selection strategy.

    Attributes
    ----------
    eigenvalues : complex ndarray, shape (N,)
    vectors : complex ndarray, shape (2H + 1, m, N)
        Eigenvectors split into harmonic blocks (block ``j + H`` is harmonic ``j``), unit norm.
    energies : ndarray, shape (2H + 1, N)
        Block energy fractions (columns sum to 1).
    centroids : ndarray, shape (N,)
        ``sum_j j energies[j + H]``.
    H : int
        Truncation order.
    omega : float
        Fundamental (rad/s).
    """

    eigenvalues: np.ndarray
    vectors: np.ndarray
    energies: np.ndarray
    centroids: np.ndarray
    H: int
    omega: float

    UNITS = {"eigenvalues": "rad/s", "vectors": "-", "energies": "-", "centroids": "-",
             "H": "-", "omega": "rad/s"}
    DESCRIPTIONS = {"eigenvalues": "Hill eigenvalues", "vectors": "unit eigenvectors by block",
                    "energies": "block energy fractions", "centroids": "harmonic centroids"}

    def _summary(self) -> str:
        return (f"{self.eigenvalues.size} eigenpairs, H={self.H}, "
                f"omega={self.omega:.4g} rad/s")

    @classmethod
    def from_eig(cls, eigenvalues, vectors, H: int, omega: float) -> HillModes:
        """Build from ``eig`` output; ``vectors`` has shape ((2H+1) m, N)."""
        N = vectors.shape[1]
        V = np.asarray(vectors).reshape(2 * H + 1, -1, N)
        nrm = np.sqrt(np.sum(np.abs(V) ** 2, axis=(0, 1)))
        nrm[nrm == 0] = 1.0
        V = V / nrm
        e = np.sum(np.abs(V) ** 2, axis=1)
        c = np.arange(-H, H + 1) @ e
        return cls(np.asarray(eigenvalues), V, e, c, H, float(omega))


def same_family(modes: HillModes, k: int, a: int, lam_tol: float, overlap_min: float = 0.5) -> bool:
    """True when eigenpair ``k`` is an image ``lambda_a + i m w`` (m != 0) of eigenpair ``a``.

    Both the eigenvalue (within ``lam_tol (w + |lambda_a|)``) and the shifted eigenvector (overlap
    at least ``overlap_min`` over the common blocks) must match.
    """
    lk, la = modes.eigenvalues[k], modes.eigenvalues[a]
    w = modes.omega
    m = int(np.rint((lk - la).imag / w))
    if m == 0 or abs(m) > 2 * modes.H:
        return False
    if abs(lk - la - 1j * m * w) > lam_tol * (w + abs(la)):
        return False
    # u^k_j ~ u^a_{j+m}
    nb = 2 * modes.H + 1
    if m > 0:
        vk, va = modes.vectors[: nb - m, :, k], modes.vectors[m:, :, a]
    else:
        vk, va = modes.vectors[-m:, :, k], modes.vectors[: nb + m, :, a]
    den = np.linalg.norm(vk) * np.linalg.norm(va)
    if den == 0:
        return False
    return abs(np.vdot(vk, va)) / den >= overlap_min


def _greedy(modes: HillModes, order: np.ndarray, n_basis: int | None, lam_tol: float) -> np.ndarray:
    """Walk ``order``; skip members of accepted families; retry tighter if too few are found.

    Two distinct families can come within ``lam_tol`` of being images of each other (just
    outside a parametric tongue, where two multipliers approach coalescence); then the loose
    test merges them and the count falls short, and the walk is repeated with the tolerance
    tightened by 100 (down to 1e-11).
    """
    tol = lam_tol
    while True:
        mask = _greedy_once(modes, order, n_basis, tol)
        if n_basis is None or mask.sum() >= n_basis or tol < 1e-11:
            return mask
        tol *= 1e-2


def _greedy_once(modes: HillModes, order: np.ndarray, n_basis: int | None,
                 lam_tol: float) -> np.ndarray:
    mask = np.zeros(modes.eigenvalues.size, dtype=bool)
    accepted: list[int] = []
    for k in order:
        if any(same_family(modes, k, a, lam_tol) for a in accepted):
            continue
        accepted.append(int(k))
        mask[k] = True
        if n_basis is not None and len(accepted) == n_basis:
            break
    return mask


def _centred_order(modes: HillModes) -> np.ndarray:
    c = modes.centroids
    key = np.abs(c) + 1e-6 * (modes.eigenvalues.imag < 0)
    return np.argsort(key, kind="stable")


def eigenvector_strategy(modes: HillModes, n_basis: int | None, *, family_tol: float = 1e-3,
                         max_centroid: float = 0.75) -> np.ndarray:
    """Eigenvector-centred selection (see module doc); returns a bool mask, shape (N,).

    Parameters
    ----------
    modes : HillModes
    n_basis : int or None
        Number of basis exponents wanted (``2n``), or None to take every family found.
    family_tol : float
        Eigenvalue tolerance of the family test, relative to ``w + |lambda|``.
    max_centroid : float
        Candidates with ``|c|`` above this are never taken.
    """
    order = _centred_order(modes)
    order = order[np.abs(modes.centroids[order]) <= max_centroid]
    return _greedy(modes, order, n_basis, family_tol)


def strip_strategy(modes: HillModes, n_basis: int | None, *, strip: str = "symmetric",
                   family_tol: float = 1e-3) -> np.ndarray:
    """Fundamental-strip selection (see module doc); returns a bool mask, shape (N,).

    Parameters
    ----------
    strip : {"symmetric", "positive"}
        ``-w/2 < Im <= w/2`` or ``0 <= Im < w``.
    """
    w = modes.omega
    im = modes.eigenvalues.imag
    if strip == "symmetric":
        inside = (im > -w / 2 * (1 + 1e-12)) & (im <= w / 2 * (1 + 1e-12))
    elif strip == "positive":
        inside = (im >= -1e-12 * w) & (im < w * (1 - 1e-12))
    else:
        raise ValueError(f"strip: unknown strip {strip!r}; options: 'symmetric', 'positive'")
    order = _centred_order(modes)
    order = order[inside[order]]
    return _greedy(modes, order, n_basis, family_tol)


#: Registry of selection strategies by name.
STRATEGIES: dict[str, Callable[..., np.ndarray]] = {
    "eigenvector": eigenvector_strategy,
    "strip": strip_strategy,
}


def register_strategy(name: str, func: Callable[..., np.ndarray]) -> None:
    """Add a strategy ``func(modes: HillModes, n_basis, **options) -> bool mask (N,)``."""
    if not callable(func):
        raise ValueError(f"strategy: {func!r} is not callable")
    STRATEGIES[str(name)] = func


def get_strategy(name: str) -> Callable[..., np.ndarray]:
    """The strategy registered as ``name``; ValueError listing the options otherwise."""
    try:
        return STRATEGIES[name]
    except (KeyError, TypeError):
        opts = ", ".join(repr(k) for k in STRATEGIES)
        raise ValueError(f"strategy: unknown strategy {name!r}; options: {opts}") from None
