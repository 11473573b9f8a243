"""Shooting: periodic orbits by time integration, exact through the contact switches.

The state ``y = [x, x']`` is integrated over the orbit period with
:func:`scipy.integrate.solve_ivp` (DOP853), stopping at every switch of a law (event
location on ``w_i . x = s_p`` in the direction that leaves the current branch) and restarting
on the new branch with the law pinned to it, so that no step straddles a switch.  The
sensitivity ``dy(T)/dy(0)`` is integrated alongside and multiplied by the saltation matrix
at each switch with a damping-force jump; at convergence it is the monodromy matrix.
Newton on ``y(T) - y(0) = 0`` with Jacobian ``Phi - I``.

Cost: ``2n + 4n^2`` states; meant for small systems (a gear pair, a reduced gearbox) and as
the time-domain check of harmonic balance.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from floquet.nonlinear.hbm import HBMSolution
from floquet.nonlinear.system import NonlinearSystem
from floquet.resultstyle import ResultFields

__all__ = ["ShootingResult", "shooting", "integrate_period"]


@dataclass(frozen=True, repr=False)
class ShootingResult(ResultFields):
    """Periodic orbit by shooting.

    Attributes
    ----------
    y0 : (2n,) array
        State ``[x, x']`` at t = 0 on the orbit.
    period : float
        Orbit period (s).
    monodromy : (2n, 2n) array
    multipliers : (2n,) complex array, by descending modulus
    success : bool
        ``|y(T) - y(0)|`` below ``tol`` relative to the orbit's size.
    """

    y0: np.ndarray
    period: float
    omega: float
    period_multiple: int
    monodromy: np.ndarray
    multipliers: np.ndarray
    success: bool
    message: str
    iterations: int
    n_switches: int
    t: np.ndarray = None
    y: np.ndarray = None

    UNITS = {"period": "s", "omega": "rad/s", "period_multiple": "-",
             "multipliers": "-", "t": "s"}
    DESCRIPTIONS = {"y0": "state [x, x'] at t = 0 on the orbit (m, m/s)",
                    "multipliers": "Floquet multipliers, by descending modulus",
                    "y": "states along the orbit (m, m/s)"}

    def _summary(self) -> str:
        mu = np.max(np.abs(self.multipliers), initial=0.0)
        return (f"period={self.period:.4g} s, omega={self.omega:.4g} rad/s, "
                f"max |mu|={mu:.4g}, stable={self.stable}, iterations={self.iterations}, "
                f"switches={self.n_switches}")

    @property
    def stable(self) -> bool:
        return bool(np.max(np.abs(self.multipliers)) <= 1 + 1e-6)


def _regions(system, u):
    return [np.asarray(law.region(u[i])) if hasattr(law, "region") else None
            for i, law in enumerate(system.laws)]


def integrate_period(system: NonlinearSystem, y0, omega: float, duration: float,
                     force_scale: float = 1.0, sensitivity: bool = True, rtol: float = 1e-10,
                     atol: float = 1e-14, dense: bool = False, t0: float = 0.0):
    """Integrate the nonlinear system from ``y0`` over ``duration`` (s), exact at switches.

    Returns ``(y_end, Phi, n_switches, ts, ys)`` (Phi None without sensitivity; ts, ys the
    step points when ``dense``).
    """
    n = system.n
    M, Cs, Ks, W = system.M, system.C, system.K, system.W
    Minv = np.linalg.inv(M)
    MW = Minv @ W.T
    laws = system.laws
    km, cm = system.k_mean, system.c_mean
    del km, cm

    def forces(t, x, v, region):
        u, du = W @ x, W @ v
        tau = np.array([omega * t])
        g = np.empty(len(laws))
        a = np.empty(len(laws))
        b = np.empty(len(laws))
        for i, law in enumerate(laws):
            gi, ai, bi = law.evaluate(tau, np.array([u[i]]), np.array([du[i]]),
                                      region=None if region[i] is None else region[i])
            g[i], a[i], b[i] = gi[0], ai[0], bi[0]
        F = force_scale * system.force_samples(tau)[0]
        return g, a, b, F

    def rhs(t, y, region):
        x, v = y[:n], y[n:2 * n]
        g, a, b, F = forces(t, x, v, region)
        acc = Minv @ (F - Cs @ v - Ks @ x) - MW @ g
        out = np.empty_like(y)
        out[:n], out[n:2 * n] = v, acc
        if sensitivity:
            P = y[2 * n:].reshape(2 * n, 2 * n)
            Kt = Ks + (W.T * a) @ W
            Ct = Cs + (W.T * b) @ W
            dP = np.empty_like(P)
            dP[:n] = P[n:]
            dP[n:] = -Minv @ (Kt @ P[:n] + Ct @ P[n:])
            out[2 * n:] = dP.reshape(-1)
        return out

    def make_events(region):
        evs = []
        for i, law in enumerate(laws):
            pts = tuple(getattr(law, "switch_points", ()))
            if not pts:
                continue
            idx = int(region[i])  # number of switch points below u
            for p, sp in enumerate(pts):
                below = sum(1 for q in pts if q < sp)
                if idx == below:  # sp is the upper boundary of the branch
                    direction = 1.0
                elif idx == below + 1:  # the lower one
                    direction = -1.0
                else:
                    continue

                def ev(t, y, *_, i=i, sp=sp):
                    return float(W[i] @ y[:n]) - sp

                ev.terminal = True
                ev.direction = direction
                ev.meta = (i, p, direction)
                evs.append(ev)
        return evs

    y = np.asarray(y0, float).copy()
    if sensitivity:
        y = np.concatenate([y, np.eye(2 * n).reshape(-1)])
    t, t_end = t0, t0 + duration
    region = _regions(system, W @ y[:n])
    n_sw = 0
    ts, ys = [t], [y[:2 * n].copy()]
    while t < t_end - 1e-15 * max(1.0, abs(t_end)):
        evs = make_events(region)
        sol = solve_ivp(rhs, (t, t_end), y, method="DOP853", rtol=rtol, atol=atol,
                        events=evs or None, args=(region,), dense_output=False)
        if sol.status == -1:
            raise RuntimeError(f"shooting: integration failed at t = {sol.t[-1]:.6g} s: "
                               f"{sol.message}")
        if dense:
            ts += list(sol.t[1:])
            ys += [c[:2 * n] for c in sol.y.T[1:]]
        hit = None
        if sol.status == 1:
            for k, ev in enumerate(evs):
                if sol.t_events[k].size:
                    hit = (ev, float(sol.t_events[k][0]), sol.y_events[k][0])
                    break
        if hit is None:
            y, t = sol.y[:, -1], t_end
            break
        ev, t, y = hit
        y = y.copy()
        i, p, direction = ev.meta
        n_sw += 1
        region = list(region)
        region[i] = np.asarray(int(region[i]) + int(direction))
        if sensitivity:
            db = laws[i].velocity_jump(p) * direction
            if db != 0:
                P = y[2 * n:].reshape(2 * n, 2 * n)
                S = np.eye(2 * n)
                S[n:, :n] -= db * np.outer(MW[:, i], W[i])
                y[2 * n:] = (S @ P).reshape(-1)
    Phi = y[2 * n:].reshape(2 * n, 2 * n) if sensitivity else None
    return y[:2 * n], Phi, n_sw, np.array(ts), np.array(ys)


def shooting(system: NonlinearSystem, omega: float, initial, *, period_multiple: int = 1,
             force_scale: float = 1.0, tol: float = 1e-9, max_iter: int = 20,
             rtol: float = 1e-10) -> ShootingResult:
    """Periodic orbit of period ``period_multiple 2 pi / omega`` by shooting.

    Parameters
    ----------
    initial : HBMSolution or (2n,) array
        Start: a harmonic-balance orbit (its state at t = 0) or a state ``[x, x']``.
    tol : float
        On ``|y(T) - y(0)|_inf`` relative to the orbit's extent in x and x'.
    """
    if not (np.isfinite(omega) and omega > 0):
        raise ValueError(f"omega = {omega!r}: expected a frequency > 0 (rad/s)")
    n = system.n
    T = 2 * np.pi * period_multiple / omega
    if isinstance(initial, HBMSolution):
        y = np.concatenate([initial.x(np.array([0.0]))[0], initial.v(np.array([0.0]))[0]])
    else:
        y = np.asarray(initial, float).reshape(2 * n)
    scale = np.maximum(np.abs(y), 1e-300)
    ref = np.concatenate([np.full(n, max(np.abs(y[:n]).max(), 1e-300)),
                          np.full(n, max(np.abs(y[n:]).max(), 1e-300))])
    del scale
    msg = ""
    ok = False
    for it in range(1, max_iter + 1):
        yT, Phi, nsw, _, _ = integrate_period(system, y, omega, T, force_scale, True, rtol)
        r = yT - y
        err = float(np.max(np.abs(r) / ref))
        if err < tol:
            ok = True
            msg = f"converged: |y(T) - y(0)| = {err:.2e} (relative) after {it} integrations"
            break
        dy = np.linalg.solve(Phi - np.eye(2 * n), -r)
        y = y + dy
    else:
        msg = f"shooting did not converge in {max_iter} iterations (|y(T) - y(0)| = {err:.2e})"
    mu = np.linalg.eigvals(Phi)
    mu = mu[np.argsort(-np.abs(mu))]
    return ShootingResult(y0=y, period=T, omega=float(omega), period_multiple=period_multiple,
                          monodromy=Phi, multipliers=mu, success=ok, message=msg,
                          iterations=it, n_switches=nsw)
