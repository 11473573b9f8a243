"""Mesh laws ``g(tau, u, u')`` of the nonlinear elements and their derivatives.

A law acts on one scalar coordinate ``u = w . x`` (a mesh deflection along its line of
action, m) and its rate ``u'`` (m/s); ``tau`` is the phase of the excitation fundamental
(rad, ``tau = omega t``), so a time-varying stiffness ``k(tau)`` is given per phase and is the
same function at every speed.

Every law gives, vectorised over samples,

``evaluate(tau, u, du, region=None) -> (g, dg/du, dg/du')``

and describes its non-smooth points for exact time integration and linearization:

``switch_points``   values of ``u`` where the law changes branch (event surfaces);
``region(u)``       integer branch index (the evaluation may be pinned to a branch, so a
                    solver restarted exactly on a switch surface evaluates the right side);
``velocity_jump(p)`` jump of ``dg/du'`` when ``u`` crosses ``switch_points[p]`` upwards
                    (a jump of the damping force: it enters the monodromy as a saltation
                    matrix and the harmonic-balance Jacobian as a point term);
``mean_stiffness``, ``mean_damping``  the in-contact linear part split off by the solvers.

:class:`BacklashLaw` is the dead zone of the gear mesh (paper Eqs. 10-12):
``g = k(tau) f(u) + c f(u')`` with ``f(u) = u - (1 - lam) u_c`` for ``u > u_c``, ``lam u``
for ``|u| <= u_c``, ``u + (1 - lam) u_c`` for ``u < -u_c``, and ``f(u') = u'`` in contact,
``lam u'`` inside the dead zone.  :class:`CallableLaw` wraps any user law and its derivative.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = ["BacklashLaw", "CallableLaw", "cubic_law"]


def _stiffness_callable(k):
    if callable(k):
        return k
    kk = float(k)

    def const(tau):
        return np.full_like(np.asarray(tau, float), kk)

    return const


@dataclass(frozen=True)
class BacklashLaw:
    """Gear mesh with backlash (Eqs. 10-12): ``g = k(tau) f(u) + c f(u')``.

    Parameters
    ----------
    stiffness : float or callable
        Mesh stiffness (N/m); a callable ``k(tau)`` of the fundamental phase (rad), vectorised,
        2 pi periodic (the period of the orbit may be a multiple).
    damping : float
        Mesh damping ``c`` (N s/m).
    half_backlash : float
        ``u_c`` (m), >= 0.
    stiffness_ratio : float
        ``lam``, 0 <= lam <= 1: relative stiffness (and damping) inside the dead zone.
    smoothing : float
        0 (default): the exact piecewise law.  ``eps > 0`` (m): the kinks at ``+-u_c`` are
        replaced by ``max(z, 0) ~ (z + sqrt(z^2 + eps^2)) / 2`` (C-infinity, no events,
        no damping jump); the solutions report the smoothing they were computed with.
    mean : float, optional
        Mean stiffness for the linear split (default: the average of 512 phase samples).
    """

    stiffness: float | Callable
    damping: float = 0.0
    half_backlash: float = 0.0
    stiffness_ratio: float = 0.0
    smoothing: float = 0.0
    mean: float | None = None

    def __post_init__(self):
        if not (np.isfinite(self.half_backlash) and self.half_backlash >= 0):
            raise ValueError(f"half_backlash = {self.half_backlash!r}: expected a number >= 0 (m)")
        if not (0.0 <= self.stiffness_ratio <= 1.0):
            raise ValueError(f"stiffness_ratio = {self.stiffness_ratio!r}: "
                             "expected 0 <= lambda <= 1")
        if not (np.isfinite(self.damping) and self.damping >= 0):
            raise ValueError(f"damping = {self.damping!r}: expected a number >= 0 (N s/m)")
        if not (np.isfinite(self.smoothing) and self.smoothing >= 0):
            raise ValueError(f"smoothing = {self.smoothing!r}: expected a number >= 0 (m)")
        object.__setattr__(self, "_k", _stiffness_callable(self.stiffness))

    # ------------------------------------------------------------------ description
    @property
    def mean_stiffness(self) -> float:
        if self.mean is not None:
            return float(self.mean)
        tau = np.linspace(0, 2 * np.pi, 512, endpoint=False)
        return float(np.mean(self._k(tau)))

    @property
    def mean_damping(self) -> float:
        return float(self.damping)

    @property
    def switch_points(self) -> tuple[float, ...]:
        if self.smoothing > 0 or self.stiffness_ratio == 1.0:
            return ()
        uc = self.half_backlash
        return (-uc, uc) if uc > 0 else ()

    def velocity_jump(self, p: int) -> float:
        """Jump of ``dg/du'`` when ``u`` crosses ``switch_points[p]`` upwards."""
        c, lam = self.damping, self.stiffness_ratio
        return -c * (1 - lam) if p == 0 else c * (1 - lam)

    def region(self, u):
        """Branch index = number of switch points below u: 0 (back contact), 1 (dead zone),
        2 (contact)."""
        u = np.asarray(u, float)
        uc = self.half_backlash
        return np.where(u > uc, 2, np.where(u < -uc, 0, 1))

    def stiffness_at(self, tau):
        return self._k(tau)

    def contact_offset(self, u_linear: float) -> float:
        """Shift of the in-contact static deflection over the linear one: ``(1 - lam) u_c``
        on the side the load pushes to."""
        return float(np.sign(u_linear)) * (1 - self.stiffness_ratio) * self.half_backlash

    def contact_fraction_mask(self, u):
        """True where the mesh is out of contact (inside the dead zone)."""
        return np.abs(np.asarray(u, float)) <= self.half_backlash

    # ------------------------------------------------------------------ evaluation
    def evaluate(self, tau, u, du, region=None, stiffness=None):
        """``(g, dg/du, dg/du')`` at samples; ``region`` pins the branch (array or int);
        ``stiffness``: ``k(tau)`` at these samples if already known (a solver that evaluates
        the law on the same phases many times passes them)."""
        u = np.asarray(u, float)
        du = np.asarray(du, float)
        k = self._k(tau) if stiffness is None else stiffness
        uc, lam, c = self.half_backlash, self.stiffness_ratio, self.damping
        if self.smoothing > 0:
            e = self.smoothing
            zp, zm = u - uc, -u - uc
            rp, rm = np.sqrt(zp * zp + e * e), np.sqrt(zm * zm + e * e)
            hp, hm = 0.5 * (zp + rp), 0.5 * (zm + rm)  # smooth max(z, 0)
            sp, sm = 0.5 * (1 + zp / rp), 0.5 * (1 + zm / rm)  # their slopes
            f = lam * u + (1 - lam) * (hp - hm)
            df = lam + (1 - lam) * (sp + sm)
            # velocity law: s(u) = lam + (1 - lam) (H(u - uc) + H(-u - uc)), smoothed
            s = df
            ds = (1 - lam) * (0.5 * e * e / rp**3 - 0.5 * e * e / rm**3)
            g = k * f + c * s * du
            return g, k * df + c * ds * du, c * s
        r = self.region(u) if region is None else np.broadcast_to(region, u.shape)
        off = np.where(r == 2, -(1 - lam) * uc, np.where(r == 0, (1 - lam) * uc, 0.0))
        s = np.where(r == 1, lam, 1.0)
        g = k * (s * u + off) + c * s * du
        return g, k * s, c * s


@dataclass(frozen=True)
class CallableLaw:
    """A user law ``g(tau, u, du)`` with its derivatives.

    Parameters
    ----------
    force : callable
        ``force(tau, u, du) -> g`` vectorised over samples (N).
    jacobian : callable
        ``jacobian(tau, u, du) -> (dg/du, dg/du')``.
    mean_stiffness, mean_damping : float
        Linear part split off by the solvers (any value is exact; a good one helps Newton).
    switch_points : tuple of float
        Values of ``u`` where the law is not smooth (events for shooting), with
        ``velocity_jumps`` the jumps of ``dg/du'`` there (default none).
    """

    force: Callable
    jacobian: Callable
    mean_stiffness: float = 0.0
    mean_damping: float = 0.0
    switch_points: tuple[float, ...] = ()
    velocity_jumps: tuple[float, ...] = ()
    smoothing: float = 0.0

    def velocity_jump(self, p: int) -> float:
        return float(self.velocity_jumps[p]) if self.velocity_jumps else 0.0

    def region(self, u):
        """Branch index = number of switch points below u."""
        u = np.asarray(u, float)
        r = np.zeros(u.shape, int)
        for s in self.switch_points:
            r = r + (u > s)
        return r

    def evaluate(self, tau, u, du, region=None):
        g = np.asarray(self.force(tau, u, du), float)
        a, b = self.jacobian(tau, u, du)
        return g, np.broadcast_to(np.asarray(a, float), g.shape), \
            np.broadcast_to(np.asarray(b, float), g.shape)


def cubic_law(gamma: float) -> CallableLaw:
    """``g = gamma u^3`` (Duffing), a smooth user law."""
    return CallableLaw(lambda tau, u, du: gamma * np.asarray(u) ** 3,
                       lambda tau, u, du: (3 * gamma * np.asarray(u) ** 2, 0.0))
