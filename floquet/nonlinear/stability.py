"""Stability of a periodic orbit: Floquet multipliers of its linearization, bifurcations.

The linearization about an orbit ``x*(t)`` of period ``T`` is the periodic system

    M y'' + (C_l + W^T diag(b(t)) W) y' + (K_l + W^T diag(a(t)) W) y = 0,

``a = dg~/du``, ``b = dg~/du'`` along the orbit: piecewise where a dead zone is entered and
left, and a damping-force jump at each switch adds the saltation matrix
``S = I - [0; M^-1 w] db [w^T, 0]`` (``db`` the jump of ``dg/du'`` across the switch in the
direction of travel).

* :func:`orbit_monodromy`: the monodromy matrix by fourth-order Magnus steps between the
  switches (located on the Fourier series of the orbit) and the saltation matrices at them.
* :func:`hill_multipliers`: Hill's method on the Fourier coefficients of ``a`` and ``b`` (the
  HBM Jacobian of the full state, including the point terms of the switches), through
  :func:`floquet.hill`; a check of the monodromy route in the frequency domain (both use the
  same linearization ``a``, ``b``: independent numerics, not an independent model).
* :func:`classify`: fold (+1), period doubling (-1) or Neimark-Sacker (complex pair) from the
  critical multiplier.
"""

from __future__ import annotations

import math

import numpy as np

from floquet._propagate import MAGNUS4_NODES, magnus4_step, ordered_product
from floquet.hill import hill
from floquet.nonlinear.hbm import HarmonicBalance, HBMSolution
from floquet.nonlinear.system import NonlinearSystem
from floquet.system import PeriodicSystem

__all__ = ["orbit_monodromy", "orbit_multipliers", "hill_multipliers", "classify",
           "critical_multiplier"]


def _orbit_u(sol: HBMSolution, t):
    return sol.u(t), sol.du(t)


def _switch_times(system: NonlinearSystem, sol: HBMSolution):
    """[(t, i, db)] of the orbit's contact switches with a damping jump, sorted."""
    hb = HarmonicBalance(system, sol.harmonics, sol.period_multiple, sol.n_samples)
    nu = sol.omega / sol.period_multiple
    out = []
    for i, law in enumerate(system.laws):
        for p, sp in enumerate(tuple(getattr(law, "switch_points", ()))):
            dj = law.velocity_jump(p)
            if dj == 0:
                continue
            Ug = sol.coefficients[:, i]
            for th in hb.crossings(Ug, sp):
                _, ed = hb.basis([th])
                out.append((th / nu, i, dj * np.sign(float(ed[0] @ Ug))))
    return sorted(out)


def _region_times(system, sol):
    """All switch times (also those without a damping jump): segment boundaries."""
    hb = HarmonicBalance(system, sol.harmonics, sol.period_multiple, sol.n_samples)
    nu = sol.omega / sol.period_multiple
    ts = []
    for i, law in enumerate(system.laws):
        for sp in tuple(getattr(law, "switch_points", ())):
            ts += [th / nu for th in hb.crossings(sol.coefficients[:, i], sp)]
    return sorted(ts)


def _state_matrix_factory(system: NonlinearSystem, sol: HBMSolution):
    n = system.n
    Minv = np.linalg.inv(system.M)
    Kl, Cl, W = system.K_lin, system.C_lin, system.W
    A0 = np.zeros((2 * n, 2 * n))
    A0[:n, n:] = np.eye(n)
    A0[n:, :n] = -Minv @ Kl
    A0[n:, n:] = -Minv @ Cl
    MW = Minv @ W.T  # (n, n_g)

    def A_at(t, region):
        t = np.atleast_1d(t)
        u, du = _orbit_u(sol, t)
        tau = sol.omega * t
        _, a, b = system.nonlinear_force(tau, u, du, region=region)
        out = np.broadcast_to(A0, (t.size, 2 * n, 2 * n)).copy()
        out[:, n:, :n] -= np.einsum("ng,jg,gm->jnm", MW, a, W)
        out[:, n:, n:] -= np.einsum("ng,jg,gm->jnm", MW, b, W)
        return out

    return A_at, MW


def orbit_monodromy(system: NonlinearSystem, sol: HBMSolution, n_steps: int | None = None):
    """Monodromy matrix (2n, 2n) of the orbit's linearization on ``[x, x']``.

    Parameters
    ----------
    n_steps : int, optional
        Magnus steps per orbit period (default ``max(32 m, 2 (2H + 1))``), distributed over
        the segments between switches.
    """
    T = sol.period
    n = system.n
    if n_steps is None:
        n_steps = max(32 * sol.period_multiple, 2 * (2 * sol.harmonics + 1))
    A_at, MW = _state_matrix_factory(system, sol)
    jumps = _switch_times(system, sol)
    edges = sorted(set([0.0, T] + [t for t in _region_times(system, sol) if 0 < t < T]))
    jump_at = {}
    for t, i, db in jumps:
        jump_at.setdefault(round(t / T, 12), []).append((i, db))
    Phi = np.eye(2 * n)
    h_target = T / n_steps
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        if b - a <= 0:
            continue
        mid = 0.5 * (a + b)
        u_mid = sol.u(np.array([mid]))[0]
        region = [np.asarray(law.region(u_mid[i])) if hasattr(law, "region") else None
                  for i, law in enumerate(system.laws)]
        k = max(1, math.ceil((b - a) / h_target))
        h = (b - a) / k
        t1 = a + h * MAGNUS4_NODES[0] + h * np.arange(k)
        t2 = a + h * MAGNUS4_NODES[1] + h * np.arange(k)
        Phi = ordered_product(magnus4_step(A_at(t1, region), A_at(t2, region), h), Phi)
        for i, db in jump_at.get(round(b / T, 12), []) + (
                jump_at.get(0.0, []) if b == T else []):
            S = np.eye(2 * n)
            S[n:, :n] -= db * np.outer(MW[:, i], system.W[i])
            Phi = S @ Phi
    return Phi


def orbit_multipliers(system: NonlinearSystem, sol: HBMSolution, n_steps: int | None = None):
    """Floquet multipliers (2n,) of the orbit by :func:`orbit_monodromy`, by descending
    modulus."""
    mu = np.linalg.eigvals(orbit_monodromy(system, sol, n_steps))
    return mu[np.argsort(-np.abs(mu))]


def _coefficient_series(system, sol, n_samples=None):
    """Complex Fourier coefficients (in the orbit's fundamental) of a(t), b(t) incl. the
    switch point terms of a: arrays (N//2+1, n_g)."""
    N = n_samples or max(1024, 8 * sol.n_samples)
    T = sol.period
    t = np.arange(N) * T / N
    u, du = _orbit_u(sol, t)
    _, a, b = system.nonlinear_force(sol.omega * t, u, du)
    ah = np.fft.rfft(a, axis=0) / N
    bh = np.fft.rfft(b, axis=0) / N
    j = np.arange(ah.shape[0])
    for ts, i, db in _switch_times(system, sol):
        # a gets db * du * delta(u - s): in time db * sgn(du) * delta(t - ts) (jump sign
        # included in db); coefficient (1/T) db e^{-i j nu ts}
        ah[:, i] += (db / T) * np.exp(-1j * j * 2 * np.pi * ts / T)
    return ah, bh


def hill_multipliers(system: NonlinearSystem, sol: HBMSolution, harmonics: int | None = None,
                     n_samples: int | None = None):
    """Floquet multipliers of the orbit by Hill's method (:func:`floquet.hill`) on the
    harmonics of the linearization (the full-state HBM Jacobian); returns (mu, FloquetResult)."""
    H = int(harmonics or max(2 * sol.harmonics, 8))
    ah, bh = _coefficient_series(system, sol, n_samples)
    W = system.W
    Kh, Ch = {}, {}
    for j in range(-H, H + 1):
        cj = ah[abs(j)] if j >= 0 else np.conj(ah[abs(j)])
        dj = bh[abs(j)] if j >= 0 else np.conj(bh[abs(j)])
        Kh[j] = (W.T * cj) @ W + (system.K_lin if j == 0 else 0)
        Ch[j] = (W.T * dj) @ W + (system.C_lin if j == 0 else 0)
    ps = PeriodicSystem.from_harmonics(system.M, Ch, Kh, sol.period)
    res = hill(ps, harmonics=H)
    mu = np.asarray(res.multipliers)
    return mu[np.argsort(-np.abs(mu))], res


def critical_multiplier(mu) -> complex:
    mu = np.asarray(mu)
    return complex(mu[np.argmax(np.abs(mu))])


def classify(mu, angle_tol: float = 0.15) -> str:
    """Type of the bifurcation whose critical multiplier is ``mu`` (near the unit circle):
    ``"fold"`` (+1), ``"period_doubling"`` (-1) or ``"neimark_sacker"``."""
    ang = abs(np.angle(mu))
    if ang < angle_tol:
        return "fold"
    if abs(ang - np.pi) < angle_tol:
        return "period_doubling"
    return "neimark_sacker"
