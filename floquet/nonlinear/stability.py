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
* :func:`hbm_multipliers`: the route the continuation uses by default.  Hill's method on the
  harmonic-balance Jacobian (the coefficients of ``a`` and ``b`` with the switch point terms;
  for the exact backlash law the dead zone's indicator is integrated exactly between the
  located switches, else the HBM's own samples as ``dR/dU`` sees them) on the full state,
  in a real harmonic layout (real eigenproblem, a third of the complex one's time); dense
  eigenvalues, the basis chosen by the project's eigenvector-centred selection
  (:mod:`floquet.selection`) and its convergence in H checked against the eigenvalues of the
  leading ``H' = H - max(2, H // 4)`` blocks of the same matrix (each selected exponent
  against its own image there, matched one to one; eigenvalues only); H is raised from
  ``max(4, H_orbit / 4)`` by doubling to the orbit's ``H_orbit`` until that change is below
  ``tol`` (a smooth linearization, no contact loss, needs few blocks, at least twice its
  highest harmonic; with contact loss only the orbit's own ``H_orbit``, whose change from
  ``3 H_orbit / 4`` spans the mesh harmonics: a lower truncation's change can miss them).  Where the
  selection is not determined (a family missing, the change from ``H'`` to ``H`` above
  ``tol``, the stability verdict within that change of the unit circle, or a Hill matrix
  above ``dense_max`` rows) the monodromy route answers instead, and the result says which;
  with ``small_state_rows`` (the continuation's ``stability_method="auto"``) it answers
  directly at orbits with contact loss of a small state, where it is the cheaper route.
* :func:`classify`: fold (+1), period doubling (-1) or Neimark-Sacker (complex pair) from the
  critical multiplier.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from floquet._propagate import MAGNUS4_NODES
from floquet.hill import hill, match_exponents
from floquet.magnus import magnus4_exponent, small_expm, tree_product
from floquet.nonlinear.hbm import HarmonicBalance, HBMSolution
from floquet.nonlinear.system import NonlinearSystem
from floquet.resultstyle import ResultFields
from floquet.selection import HillModes, get_strategy
from floquet.system import PeriodicSystem

__all__ = ["orbit_monodromy", "orbit_multipliers", "hill_multipliers", "hbm_multipliers",
           "HBMStability", "classify", "critical_multiplier"]


#: States up to this size get the monodromy's step exponentials from one batched Taylor
#: series (:func:`floquet.magnus.small_expm`), larger ones from ``scipy.linalg.expm``.
SMALL_STATE = 8

#: ``stability_method="auto"`` of the continuation: at an orbit with contact loss and a state
#: of at most :data:`SMALL_STATE`, the monodromy instead of a Hill matrix of more rows than
#: this.  Measured on the V7 gear pair (2 states, every 4th orbit with contact loss over
#: Omega 0.5-1.2, one BLAS thread, process time, load ~6): Hill (both truncations) 1.5 /
#: 1.8 / 2.8 / 4.5 / 10.9 ms at 26 / 34 / 50 / 66 / 98 rows against the monodromy's
#: 1.5-2.3 ms, equal near 26-34.  The monodromy (default steps) is also the more accurate
#: route there: against 4000 steps its multipliers are within 1.7e-6 at those orbits, Hill's
#: at H = 16 within 3.8e-3 (median 1.7e-4; it converges like H^-2.5 with the jumps).
SMALL_STATE_HILL_ROWS = 30


def _orbit_u(sol: HBMSolution, t):
    return sol.u(t), sol.du(t)


def _engine(system: NonlinearSystem, sol: HBMSolution) -> HarmonicBalance:
    """A HarmonicBalance of the orbit's discretization (its crossings and bases), cached on
    the system."""
    key = ("engine", sol.harmonics, sol.period_multiple, sol.n_samples)
    if key not in system._cache:
        system._cache[key] = HarmonicBalance(system, sol.harmonics, sol.period_multiple,
                                             sol.n_samples)
    return system._cache[key]


def _switches(system: NonlinearSystem, sol: HBMSolution):
    """``(jumps, times)``: [(t, i, db)] of the orbit's contact switches with a damping jump,
    sorted, and all switch times (also those without a damping jump: the segment
    boundaries), sorted; each switch point's crossings located once."""
    hb = _engine(system, sol)
    nu = sol.omega / sol.period_multiple
    jumps, times = [], []
    for i, law in enumerate(system.laws):
        Ug = sol.coefficients[:, i]
        for p, sp in enumerate(tuple(getattr(law, "switch_points", ()))):
            th = hb.crossings(Ug, sp)
            times += [a / nu for a in th]
            dj = law.velocity_jump(p)
            if dj == 0 or not th:
                continue
            th = np.asarray(th)
            slope = hb.basis(th)[1] @ Ug
            jumps += [(a / nu, i, dj * np.sign(b)) for a, b in zip(th, slope, strict=True)]
    return sorted(jumps), sorted(times)


def _switch_times(system: NonlinearSystem, sol: HBMSolution):
    """[(t, i, db)] of the orbit's contact switches with a damping jump, sorted."""
    return _switches(system, sol)[0]


def _state_matrix_factory(system: NonlinearSystem, sol: HBMSolution):
    n = system.n
    Minv = np.linalg.inv(system.M)
    Kl, Cl, W = system.K_lin, system.C_lin, system.W
    A0 = np.zeros((2 * n, 2 * n))
    A0[:n, n:] = np.eye(n)
    A0[n:, :n] = -Minv @ Kl
    A0[n:, n:] = -Minv @ Cl
    MW = Minv @ W.T  # (n, n_g)

    def A_at(t, region, u=None, du=None):
        t = np.atleast_1d(t)
        if u is None:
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
    jumps, times = _switches(system, sol)
    edges = sorted(set([0.0, T] + [t for t in times if 0 < t < T]))
    jump_at = {}
    for t, i, db in jumps:
        jump_at.setdefault(round(t / T, 12), []).append((i, db))
    h_target = T / n_steps
    omegas, segments, nodes = [], [], []
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        if b - a <= 0:
            continue
        k = max(1, math.ceil((b - a) / h_target))
        h = (b - a) / k
        t12 = np.concatenate([a + h * MAGNUS4_NODES[0] + h * np.arange(k),
                              a + h * MAGNUS4_NODES[1] + h * np.arange(k)])
        nodes.append((0.5 * (a + b), k, h, t12))
        segments.append(b)
    # the orbit at every segment's mid-point and Magnus nodes in one evaluation each
    u_mid = sol.u(np.array([nd[0] for nd in nodes]))
    t_all = np.concatenate([nd[3] for nd in nodes])
    u_all, du_all = _orbit_u(sol, t_all)
    start = 0
    for j, (_, k, h, t12) in enumerate(nodes):
        region = [np.asarray(law.region(u_mid[j, i])) if hasattr(law, "region") else None
                  for i, law in enumerate(system.laws)]
        sl = slice(start, start + 2 * k)
        start += 2 * k
        A12 = A_at(t12, region, u_all[sl], du_all[sl])
        omegas.append(magnus4_exponent(A12[:k], A12[k:], h))
    # the steps' exponentials: for a small state in one batched Taylor series (one scaling
    # for all: the Python cost of a call per step dominates there), else by scipy's
    # expm (its scaling per matrix keeps the stiff gearbox modes to round-off: a common
    # scaling lost 1e-8 on the testbed's 78 states)
    stack = np.concatenate(omegas)
    E = small_expm(stack)[0] if 2 * n <= SMALL_STATE else sla.expm(stack)
    Phi = np.eye(2 * n)
    start = 0
    for b, om in zip(segments, omegas, strict=True):
        Phi = tree_product(E[start:start + om.shape[0]])[0] @ Phi
        start += om.shape[0]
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


@dataclass(frozen=True, eq=False, repr=False)
class HBMStability(ResultFields):
    """Floquet multipliers of a harmonic-balance orbit (:func:`hbm_multipliers`).

    Attributes
    ----------
    multipliers : (2n,) complex array
        By descending modulus.
    route : str
        ``"hill"`` (the HBM Jacobian's Hill matrix) or ``"monodromy"`` (the fallback).
    change : float
        Error estimate of the multipliers from their change from ``H'`` to ``H`` Hill
        blocks (NaN when Hill was not used).
    harmonics : int
        Hill truncation ``H``.
    message : str
        Why the fallback answered, or ``"hill"``.
    """

    multipliers: np.ndarray
    route: str
    change: float
    harmonics: int
    message: str

    UNITS = {"multipliers": "-", "change": "-", "harmonics": "-"}

    def _summary(self) -> str:
        return (f"route={self.route}, max |mu|={np.abs(self.multipliers).max():.6g}, "
                f"change={self.change:.2e}, H={self.harmonics}")


def _hbm_coefficients(system, hb: HarmonicBalance, sol: HBMSolution):
    """Complex coefficients ``a_j, b_j`` (j = 0..N/2, (N/2+1, n_g)) of the linearization on
    the HBM's own samples, with the switch point terms of the damping jumps in ``a``."""
    U = sol.coefficients.reshape(-1)
    _, a, b = hb.force_samples(U, sol.omega)
    N = hb.N
    ah = np.fft.rfft(a, axis=0) / N
    bh = np.fft.rfft(b, axis=0) / N
    j = np.arange(ah.shape[0])
    for i in range(hb.ng):
        for th, amp in hb.switch_impulses(U, sol.omega, i):
            # amp = nu db sgn(u'): a gets db |u'| delta(u - s) = (amp / nu) delta(t - t_s);
            # its coefficient (1 / T) (amp / nu) e^{-i j th} = amp / (2 pi) e^{-i j th}
            ah[:, i] += amp / (2 * np.pi) * np.exp(-1j * j * th)
    return ah, bh


def _state_constants(system):
    """``(A_0, M^-1 W^T)`` of the linearization's state matrix (the mean linear part),
    computed once per system (it is frozen)."""
    if "state_constants" not in system._cache:
        n = system.n
        Minv = system._cache.get("Minv")
        if Minv is None:
            Minv = system._cache["Minv"] = np.linalg.inv(system.M)
        A0 = np.zeros((2 * n, 2 * n))
        A0[:n, n:] = np.eye(n)
        A0[n:, :n] = -Minv @ system.K_lin
        A0[n:, n:] = -Minv @ system.C_lin
        system._cache["state_constants"] = (A0, Minv @ system.W.T)
    return system._cache["state_constants"]


_LAYOUTS: dict = {}


def _hill_layout(H: int, m: int):
    """Index arrays of the Hill matrix of ``H`` harmonics and block size ``m`` (cached):
    the coefficient harmonics ``k = -2H..2H`` and their sign mask, the Toeplitz index
    ``D`` (S, S), the diagonal ``idx``, the positive / negative harmonics' blocks and the
    diagonal's ``k I`` (S, m, m)."""
    key = (H, m)
    if key not in _LAYOUTS:
        S = 2 * H + 1
        k = np.arange(-2 * H, 2 * H + 1)
        idx = np.arange(S)
        D = idx[:, None] - idx[None, :] + 2 * H  # (j + H) - (l + H) + 2H
        pos, neg = H + np.arange(1, H + 1), H - np.arange(1, H + 1)
        kdiag = np.arange(-H, H + 1)[:, None, None] * np.eye(m)
        _LAYOUTS[key] = (k, k[:, None] < 0, D, idx, pos, neg, kdiag)
    return _LAYOUTS[key]


def _hill_real_matrix(system, ah, bh, H: int, nu: float):
    """The Hill matrix of the orbit's linearization on the state ``z = [x, x']`` in the real
    harmonic layout ``[z_0, Re z_1, Im z_1, ..., Re z_H, Im z_H]`` ((2H+1) 2n square, real):
    the complex Hill matrix (block (j, l) = delta_jl (A_0 - i j nu) - B_{j-l}, ``B_k`` the
    harmonics of ``[[0, 0], [M^-1 W^T a W, M^-1 W^T b W]]``) transformed by the map from
    the real layout to the harmonics ``z_{+-k} = Re z_k +- i Im z_k``; the same eigenvalues,
    and its leading ``(2H'+1) 2n`` rows and columns are the Hill matrix of ``H' < H``."""
    n = system.n
    m = 2 * n
    W = system.W
    A0, MW = _state_constants(system)
    S = 2 * H + 1
    k, kneg, D, idx, pos, neg, kdiag = _hill_layout(H, m)
    ak = np.where(kneg, np.conj(ah[np.abs(k)]), ah[np.abs(k)])  # (4H+1, n_g)
    bk = np.where(kneg, np.conj(bh[np.abs(k)]), bh[np.abs(k)])
    Bk = np.zeros((k.size, m, m), complex)
    Bk[:, n:, :n] = np.einsum("ng,kg,gm->knm", MW, ak, W)
    Bk[:, n:, n:] = np.einsum("ng,kg,gm->knm", MW, bk, W)
    A = -Bk[D]  # (S, S, m, m), harmonics -H..H in block order
    A[idx, idx] += A0[None] - 1j * nu * kdiag
    # to the real layout: columns c0, Re_k = (c_k + c_-k), Im_k = i (c_k - c_-k); rows
    # c0, (r_k + r_-k) / 2, (r_k - r_-k) / (2 i)
    cols = np.empty((S, S, m, m), complex)
    cols[:, 0] = A[:, H]
    cols[:, 1::2] = A[:, pos] + A[:, neg]
    cols[:, 2::2] = 1j * (A[:, pos] - A[:, neg])
    out = np.empty((S, S, m, m))
    out[0] = cols[H].real
    out[1::2] = (0.5 * (cols[pos] + cols[neg])).real
    out[2::2] = (-0.5j * (cols[pos] - cols[neg])).real
    return out.transpose(0, 2, 1, 3).reshape(S * m, S * m)


def _complex_vectors(V, H: int, m: int):
    """Eigenvectors of the real layout -> harmonic blocks ``-H..H`` ((2H+1) m, N)."""
    S = 2 * H + 1
    Vr = V.reshape(S, m, -1)
    out = np.empty((S, m, V.shape[1]), complex)
    out[H] = Vr[0]
    out[H + 1:] = Vr[1::2] + 1j * Vr[2::2]
    out[:H] = (Vr[1::2] - 1j * Vr[2::2])[::-1]
    return out.reshape(S * m, -1)


def _select(A, H: int, m: int, nu: float, period: float):
    """Basis multipliers (m,) of the real-layout Hill matrix by the eigenvector-centred
    selection, or None when it does not find ``m`` families."""
    sel = _select_exponents(A, H, m, nu, period)
    return None if sel is None else sel[0]


def _select_exponents(A, H: int, m: int, nu: float, period: float):
    """``(multipliers, exponents)`` (m,) each, by descending modulus of the multipliers, of
    the real-layout Hill matrix by the eigenvector-centred selection, or None when it does
    not find ``m`` families."""
    lam, V = np.linalg.eig(A)
    modes = HillModes.from_eig(lam, _complex_vectors(V, H, m), H, nu)
    mask = get_strategy("eigenvector")(modes, m)
    if mask.sum() != m:
        return None
    lam = modes.eigenvalues[mask]
    mu = np.exp(lam * period)
    order = np.argsort(-np.abs(mu))
    return mu[order], lam[order]


def _truncation_change(A, n2: int, lam, period: float) -> float:
    """Largest change of the multipliers ``exp(lam T)`` of the selected exponents ``lam``
    (m,) from the Hill matrix ``A`` to its leading ``n2`` rows and columns (the truncation
    ``H' < H``): each exponent against its own image there, the eigenvalues of the leading
    block matched one to one to ``lam`` by least total distance (exponents, not multipliers:
    the same member of the family, not another member whose multiplier is equal only in the
    limit).  Eigenvalues only: the selection of ``H`` already names the families, so the
    eigenvectors of ``H'`` add nothing (``H'``'s own eigenvector-centred selection picks the
    same members wherever its centroids are not tied; measured on the gear pair's branch:
    the same route at every point, the change within round-off)."""
    lam2 = np.linalg.eigvals(A[:n2, :n2])
    ia, ib = match_exponents(lam, lam2)
    return float(np.max(np.abs(np.exp(lam[ia] * period) - np.exp(lam2[ib] * period))))


def hbm_multipliers(system: NonlinearSystem, sol: HBMSolution, hb: HarmonicBalance | None = None,
                    *, tol: float = 1e-3, dense_max: int = 800,
                    monodromy_steps: int | None = None, fallback: bool = True,
                    small_state_rows: int | None = None) -> HBMStability:
    """Floquet multipliers of a harmonic-balance orbit from the Hill matrix of its HBM
    Jacobian, with the monodromy route as the fallback.

    Parameters
    ----------
    system : NonlinearSystem
    sol : HBMSolution
        The converged orbit (``H`` harmonics of ``omega / m``).
    hb : HarmonicBalance, optional
        The engine that solved it (its samples define the Jacobian; default a new one with
        the orbit's ``H``, ``m`` and samples).
    tol : float
        Largest accepted error estimate of a multiplier (absolute; multipliers are O(1)):
        its change from ``H' = H - max(2, H // 4)`` to ``H`` blocks times
        ``H'^2 / (H^2 - H'^2)`` (the error of ``H`` if it converges like ``1 / H^2``; with the
        jumps of the linearization at contact switches it converges like ``H^-2.5``).
    dense_max : int
        Largest Hill matrix (rows, ``(2H + 1) 2n``) solved densely; above it the monodromy.
    monodromy_steps : int, optional
        Magnus steps of the fallback (:func:`orbit_monodromy`).
    fallback : bool
        False: return NaN multipliers instead of falling back (tests of the Hill route).
    small_state_rows : int, optional
        With contact loss (Hill only at the orbit's own ``H``) and a state of at most
        :data:`SMALL_STATE`: above this many Hill rows the monodromy answers directly
        (:data:`SMALL_STATE_HILL_ROWS`: there it is the cheaper route, and the more accurate
        one, Hill converging like ``H^-2.5`` with the jumps); None (default): Hill first.
        Only with ``fallback``.

    Returns
    -------
    HBMStability
    """
    if hb is None:
        hb = HarmonicBalance(system, sol.harmonics, sol.period_multiple, sol.n_samples)
    H = hb.H
    m = 2 * system.n
    nu = sol.omega / sol.period_multiple
    reason, change, used = "", float("nan"), H
    levels = [h for h in _ladder(H) if (2 * h + 1) * m <= dense_max]
    coef = _backlash_coefficients(system, hb, sol, 2 * H) if levels else None
    jumps = coef is None or coef[2]
    if levels and jumps and (2 * H + 1) * m > dense_max:
        # coefficients with jumps (contact loss) spread over every harmonic and converge
        # slowly; a truncation below the orbit's own H is not trusted (its change from a
        # lower H can miss the coupling harmonics of a mesh entirely)
        reason = (f"contact loss: the Hill matrix at the orbit's H = {H} has "
                  f"{(2 * H + 1) * m} rows > dense_max = {dense_max}")
        levels = []
    if levels and jumps and fallback and small_state_rows is not None and \
            m <= SMALL_STATE and (2 * H + 1) * m > small_state_rows:
        reason = (f"contact loss: the monodromy of a state of {m} is cheaper than the Hill "
                  f"matrix at the orbit's H = {H} ({(2 * H + 1) * m} rows > "
                  f"small_state_rows = {small_state_rows})")
        levels = []
    if levels:
        ah, bh = coef[:2] if coef is not None else _hbm_coefficients(system, hb, sol)
        if jumps:
            levels = [H]
        else:
            # smooth coefficients: at least twice their highest harmonic (a truncation that
            # barely holds the coupling changes little from h' to h by accident)
            mag = np.max(np.abs(np.concatenate([ah, bh], axis=1)), axis=1)
            top = int(np.flatnonzero(mag > 1e-9 * max(mag.max(), 1e-300))[-1]) \
                if mag.max() > 0 else 0
            levels = [h for h in levels if h >= 2 * top] or levels[-1:]
        for h in levels:
            # the truncation h' < h is the leading (2h' + 1) m rows and columns
            A = _hill_real_matrix(system, ah, bh, h, nu)
            sel = _select_exponents(A, h, m, nu, sol.period)
            h2 = h - max(2, h // 4)
            used = h
            if sel is None:
                reason = f"the basis selection did not find 2n families at H = {h}"
                continue
            mu, lam = sel
            # convergence in H: the selected exponents against their images in the Hill
            # matrix of h' < h (its leading blocks); the change scaled to the error of h
            # for an algebraic convergence ~ 1 / h^2 (measured with the jumps of the
            # linearization at contact switches: ~ h^-2.5; smooth coefficients converge
            # faster, so this overestimates there)
            n2 = (2 * h2 + 1) * m
            change = _truncation_change(A, n2, lam, sol.period) * h2 ** 2 / (h ** 2 - h2 ** 2)
            margin = abs(float(np.abs(mu[0])) - 1.0)
            if change > tol:
                reason = f"multipliers changed by {change:.1e} > tol = {tol:g} from H = {h2}"
            elif margin < change:
                reason = (f"|mu| - 1 = {margin:.1e} within the truncation change {change:.1e}: "
                          "stability not determined by Hill")
                break
            else:
                return HBMStability(mu, "hill", change, h, "hill")
        if (2 * H + 1) * m > dense_max and reason and not reason.startswith("|mu|"):
            reason += f"; H = {H} exceeds dense_max = {dense_max} rows"
    elif not reason:
        reason = f"Hill matrix of {(2 * _ladder(H)[0] + 1) * m} rows > dense_max = {dense_max}"
    if not fallback:
        return HBMStability(np.full(m, np.nan + 0j), "none", change, used, reason)
    mu = orbit_multipliers(system, sol, monodromy_steps)
    return HBMStability(mu, "monodromy", change, used, reason)


def _ladder(H: int) -> list[int]:
    """Hill truncations tried in turn: from ``max(4, H // 4)`` doubling up to ``H``."""
    out, h = [], min(H, max(4, H // 4))
    while h < H:
        out.append(h)
        h *= 2
    return out + [H]


def _interval_coefficients(starts, ends, j):
    """Fourier coefficients ``(1 / 2 pi) int_chi e^{-i j theta} d theta`` of the indicator of
    the union of the phase intervals [starts, ends) (theta, rad): (len(j),) complex."""
    j = np.asarray(j)
    out = np.zeros(j.size, complex)
    nz = j != 0
    for a, b in zip(starts, ends, strict=True):
        out[~nz] += (b - a) / (2 * np.pi)
        out[nz] += (np.exp(-1j * j[nz] * a) - np.exp(-1j * j[nz] * b)) / (2j * np.pi * j[nz])
    return out


def _dead_zone_intervals(hb: HarmonicBalance, Ug, uc: float, crossings):
    """Phase intervals (starts, ends) of the orbit ``E Ug`` inside ``|u| <= uc`` (ends may
    exceed 2 pi: the interval wraps), from its ``crossings`` of ``+-uc``."""
    ths = sorted(crossings)
    if not ths:
        inside = abs(float(hb.E[0] @ Ug)) <= uc
        return ([0.0], [2 * np.pi]) if inside else ([], [])
    ths = np.array(ths)
    nxt = np.concatenate([ths[1:], [ths[0] + 2 * np.pi]])
    mid = 0.5 * (ths + nxt)
    e, _ = hb.basis(np.mod(mid, 2 * np.pi))
    inside = np.abs(e @ Ug) <= uc
    return list(ths[inside]), list(nxt[inside])


def _stiffness_harmonics(system, hb: HarmonicBalance, i: int, law):
    """``(k_l, l, significant l)`` of law ``i``'s stiffness ``k(tau)`` on the HBM's samples
    (its FFT: exact for a band-limited stiffness), cached on the system per discretization."""
    key = ("stiffness_harmonics", i, hb.N, hb.m)
    if key not in system._cache:
        N = hb.N
        kk = np.fft.fft(law.stiffness_at(hb.tau)) / N  # k_l, l = fftfreq
        l = np.fft.fftfreq(N, 1.0 / N).astype(int)  # harmonics of the FFT bins
        sig = np.flatnonzero(np.abs(kk) > 1e-14 * np.abs(kk).max())
        system._cache[key] = (kk, l, sig)
    return system._cache[key]


def _backlash_coefficients(system, hb: HarmonicBalance, sol: HBMSolution, kmax: int):
    """``(a_j, b_j, jumps)`` (j = 0..kmax) of exact piecewise backlash laws (the dead zone's
    indicator integrated exactly between the located switches, the stiffness ``k(tau)``
    by its FFT on the HBM's samples, exact for a band-limited stiffness; ``jumps``: the orbit
    enters a dead zone), or None if a law is not an exact
    :class:`~floquet.nonlinear.laws.BacklashLaw`.  The switches are located once per law
    and serve both the dead zone's intervals and the damping jumps' point terms (the
    terms of :meth:`~floquet.nonlinear.hbm.HarmonicBalance.switch_impulses`)."""
    j = np.arange(kmax + 1)
    ah = np.zeros((kmax + 1, hb.ng), complex)
    bh = np.zeros((kmax + 1, hb.ng), complex)
    km, cm = system.k_mean, system.c_mean
    N = hb.N
    nu = sol.omega / hb.m
    jumps = False
    for i, law in enumerate(system.laws):
        if not (hasattr(law, "stiffness_ratio") and hasattr(law, "stiffness_at")) or \
                getattr(law, "smoothing", 0.0) > 0:
            return None
        Ug = sol.coefficients[:, i]
        u = hb.E @ Ug
        uc = law.half_backlash
        cross = {sp: hb.crossings(Ug, sp, u) for sp in (uc, -uc)}
        lam = law.stiffness_ratio
        st, en = _dead_zone_intervals(hb, Ug, uc, cross[uc] + cross[-uc])
        kk, l, sig = _stiffness_harmonics(system, hb, i, law)
        chi0 = _interval_coefficients(st, en, j)
        ah[:, i] = np.where(j < N // 2, kk[j % N], 0)
        jumps = jumps or bool(st)
        if st:
            # sum_l k_l chi_{j - l} over the stiffness's harmonics (those above round-off)
            d = (j[:, None] - l[None, sig]).reshape(-1)
            chi = _interval_coefficients(st, en, d).reshape(kmax + 1, sig.size)
            ah[:, i] += (lam - 1) * (chi @ kk[sig])
        ah[0, i] -= km[i]
        bh[:, i] = law.damping * ((j == 0) + (lam - 1) * chi0)
        bh[0, i] -= cm[i]
        for p, sp in enumerate(tuple(law.switch_points)):
            dj = law.velocity_jump(p)
            th = np.asarray(cross[sp] if sp in cross else hb.crossings(Ug, sp, u))
            if dj == 0 or not th.size:
                continue
            slope = hb.basis(th)[1] @ Ug
            for a, b in zip(th, slope, strict=True):
                # the point term of the jump: amp = nu db sgn(u'), a gets amp / (2 pi)
                # e^{-i j th} (as from switch_impulses)
                amp = nu * dj * float(np.sign(b))
                ah[:, i] += amp / (2 * np.pi) * np.exp(-1j * j * float(a))
    return ah, bh, jumps
