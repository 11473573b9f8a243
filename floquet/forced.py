"""Forced response of ``M x'' + C(t) x' + K(t) x = f(t)``: periodic steady state, harmonic
transfer functions and the output PSD under stationary broadband forcing.

Periodic steady state (:func:`periodic_response`) under a ``T``-periodic force
``f(t) = sum_j F_j exp(i j w t)`` (for a gearbox: the constant load acting through the
time-varying mesh stiffness, whose response is the static transmission error, plus optional
unloaded transmission errors ``k_i(t) e_i(t)``), two independent routes:

``"monodromy"``
    The periodic boundary-value problem ``y(T) = y(0)``: with the monodromy ``Phi(T)``
    (batched integration, :mod:`floquet.monodromy`) and the response ``g`` from rest over one
    period, ``y(0) = (I - Phi(T))^-1 g``; one more period from ``y(0)`` sampled at ``N``
    points gives the Fourier coefficients by FFT (``closure`` = ``|y(T) - y(0)|`` reports
    the integration error).
``"hbm"``
    The harmonic-balance linear solve: for ``|j| <= H``,
    ``sum_k [K_{j-k} + i k w C_{j-k} - (k w)^2 M delta_jk] X_k = F_j`` (the second-order
    Hill operator, block-banded, sparse LU); ``H`` is raised until the coefficients change
    by less than ``tol``.

Harmonic transfer functions (:func:`harmonic_transfer`): an input ``u(t) = U exp(i Omega t)``
through the force distribution ``B`` (``f = B u``) gives the steady response
``s(t) = sum_n G_n(Omega) U exp(i (Omega + n w) t)``; ``G_n`` from the harmonic-balance
solve at ``Omega`` (``"hbm"``) or from the Floquet modes (:meth:`floquet.modal.FloquetModes
.transfer`, ``"modal"``):
``G_n(Omega) = sum_k sum_m (C * P_k)_{n-m} Q_{k,m} B^ / (i (Omega + m w) - lambda_k)``.
For constant coefficients ``G_0`` is the ordinary FRF and ``G_n = 0`` otherwise.

Output PSD (:func:`output_psd`): a stationary input of one-sided PSD ``S_u(f)`` gives a
cyclostationary output whose time-averaged one-sided PSD is
``S_s(f) = sum_n |G_n(f - n f0)|^2 S_u(|f - n f0|)`` (uncorrelated inputs; each input
frequency is seen shifted by every harmonic ``n f0``; the cross terms ``n != m`` average
out over the period).

Rigid-body modes (free drive train) are split off (:func:`floquet.split_rigid_body`): a
static force on them has no periodic steady state (``ValueError``); oscillating ones give
``R R^T F_j / (-(j w)^2)``.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.integrate import solve_ivp

from floquet._propagate import ScaledState, scaled_monodromy, state_matrix_function
from floquet.errors import ShapeError
from floquet.modal import FloquetModes, Outputs
from floquet.resultstyle import ResultFields
from floquet.rigid import split_rigid_body
from floquet.system import PeriodicSystem

__all__ = ["PSDResult", "PeriodicResponse", "harmonic_transfer", "output_psd",
           "periodic_response"]


# ---------------------------------------------------------------------------- helpers
def _forcing(forcing, n: int) -> dict[int, np.ndarray]:
    """``{j: F_j (n,)}`` with ``F_{-j} = conj(F_j)`` completed and checked (real force)."""
    if isinstance(forcing, np.ndarray | list | tuple):
        forcing = {0: forcing}
    if not isinstance(forcing, Mapping) or not forcing:
        raise ShapeError("forcing", "expected a dict {j: (n,) array} of Fourier coefficients "
                         "or a constant (n,) array")
    out = {}
    for j, v in forcing.items():
        if isinstance(j, bool) or not isinstance(j, int | np.integer):
            raise ShapeError("forcing", f"harmonic index {j!r} is not an integer")
        a = np.array(v, dtype=complex).reshape(-1)
        if a.shape != (n,) or not np.all(np.isfinite(a)):
            raise ShapeError(f"forcing[{j}]", f"expected a finite vector of shape ({n},), "
                             f"got {a.shape}")
        out[int(j)] = a
    if not any(j < 0 for j in out):
        for j in [j for j in out if j > 0]:
            out[-j] = out[j].conj()
    scale = max(np.abs(v).max() for v in out.values()) or 1.0
    for j, v in out.items():
        w = out.get(-j)
        if w is None or np.abs(w - v.conj()).max() > 1e-10 * scale:
            raise ShapeError("forcing", f"harmonics {j} and {-j} must be complex conjugates "
                             "(a real force)")
    out[0] = out.get(0, np.zeros(n, complex)).real.astype(complex)
    return dict(sorted(out.items()))


@dataclass(frozen=True, eq=False)
class _Split:
    system: PeriodicSystem
    E: np.ndarray
    R: np.ndarray


def _split(system: PeriodicSystem) -> _Split:
    s = split_rigid_body(system)
    n = system.n
    return _Split(s.system, s.E, s.R if s.count else np.zeros((n, 0)))


def _rigid_part(sp_: _Split, F: dict, omega: float) -> dict[int, np.ndarray]:
    """Rigid-body displacement coefficients ``R R^T F_j / (-(j w)^2)``; static check."""
    R = sp_.R
    if R.shape[1] == 0:
        return {}
    f0 = F.get(0)
    if f0 is not None:
        net = np.abs(R.T @ f0.real).max()
        ref = np.linalg.norm(R, 2) * np.abs(f0).max()
        if net > 1e-8 * max(ref, 1e-300):
            raise ValueError(f"forcing: a static force {net:.3g} acts on the rigid-body mode "
                             "(unbalanced torque): the drive train accelerates, no periodic "
                             "steady state")
    return {j: R @ (R.T @ v) / (-(j * omega) ** 2) for j, v in F.items() if j != 0}


def _hbm_parts(se: PeriodicSystem, H: int):
    """``(A0, A1, A2)``: the second-order harmonic-balance operator on harmonics -H..H at
    offset ``Omega`` is ``A0 + Omega A1 + Omega^2 A2`` (block (j, k):
    ``K_{j-k} + i nu_k C_{j-k} - nu_k^2 M delta_jk``, ``nu_k = Omega + k w``); CSC."""
    n = se.n
    w = se.omega
    nb = 2 * H + 1
    idx = sorted(set(se.K_harmonics) | set(se.C_harmonics))
    rows, cols, v0, v1, v2 = [], [], [], [], []
    r0, c0 = (a.ravel() for a in np.meshgrid(np.arange(n), np.arange(n), indexing="ij"))
    M = np.asarray(se.M)
    Kd = {d: se.K_harmonic(d) for d in idx}
    Cd = {d: se.C_harmonic(d) for d in idx}
    zero = np.zeros(n * n)
    for d in idx:
        bj = np.arange(max(0, d), min(nb, nb + d))
        bk = bj - d
        for j, k in zip(bj, bk, strict=True):
            kw = (k - H) * w
            rows.append(j * n + r0)
            cols.append(k * n + c0)
            if d == 0:
                v0.append((Kd[d] + 1j * kw * Cd[d] - kw ** 2 * M).ravel())
                v1.append((1j * Cd[d] - 2 * kw * M).ravel())
                v2.append((-M + 0j).ravel())
            else:
                v0.append((Kd[d] + 1j * kw * Cd[d]).ravel())
                v1.append((1j * Cd[d]).ravel())
                v2.append(zero + 0j)
    N = nb * n
    r, c = np.concatenate(rows), np.concatenate(cols)
    return tuple(sp.csc_matrix((np.concatenate(v), (r, c)), shape=(N, N)) for v in (v0, v1, v2))


def _hbm_matrix(se: PeriodicSystem, H: int, Omega: float = 0.0, parts=None):
    """Second-order harmonic-balance operator on harmonics -H..H at offset ``Omega``: CSC."""
    A0, A1, A2 = _hbm_parts(se, H) if parts is None else parts
    if Omega == 0.0:
        return A0
    return (A0 + Omega * A1 + Omega ** 2 * A2).tocsc()


# ---------------------------------------------------------------------------- steady state
@dataclass(frozen=True, eq=False, repr=False)
class PeriodicResponse(ResultFields):
    """Periodic steady state ``y(t) = sum_j Y_j exp(i j w t)``, ``y = [x, x']``.

    Attributes
    ----------
    harmonics : int ndarray, shape (nh,)
        Contiguous ``-J..J``.
    state : complex ndarray, shape (nh, 2n)
        Coefficients ``Y_j`` (``Y_{-j} = conj(Y_j)``).
    omega : float
        Fundamental (rad/s).
    method : str
        ``"monodromy"`` or ``"hbm"``.
    error_estimate : float
        Monodromy: closure ``max |y(T) - y(0)| / max |y|`` plus the coefficient tail beyond
        ``J``; HBM: the largest coefficient change (relative to the largest coefficient) of
        the last increase of ``H``.
    success : bool
        ``error_estimate <= tol``.
    message : str
    seconds : float
    """

    harmonics: np.ndarray
    state: np.ndarray
    omega: float
    method: str
    error_estimate: float
    success: bool
    message: str
    seconds: float = 0.0

    UNITS = {"harmonics": "-", "omega": "rad/s", "error_estimate": "-", "seconds": "s"}
    DESCRIPTIONS = {"harmonics": "kept harmonics -J..J",
                    "state": "Fourier coefficients Y_j of the state [x, x'] (m, m/s)"}

    @property
    def n(self) -> int:
        return self.state.shape[1] // 2

    @property
    def X(self) -> np.ndarray:
        """Displacement coefficients, complex (nh, n)."""
        return self.state[:, :self.n]

    def coefficient(self, j: int) -> np.ndarray:
        """``Y_j`` (2n,), zero outside the kept harmonics."""
        j = int(j)
        if abs(j) > int(self.harmonics[-1]):
            return np.zeros(self.state.shape[1], complex)
        return self.state[j - int(self.harmonics[0])]

    def at(self, t) -> np.ndarray:
        """State at times ``t`` (nt,): real (nt, 2n)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        e = np.exp(1j * self.omega * np.outer(t, self.harmonics))
        return (e @ self.state).real

    def outputs(self, outputs: Outputs):
        """Output coefficients: ``(harmonics (nh_out,), complex (nh_out, p))``."""
        if outputs.state_size != self.state.shape[1]:
            raise ShapeError("outputs", f"rows act on a state of size {outputs.state_size}, "
                             f"the response has {self.state.shape[1]}")
        h, o = outputs.apply(self.state[:, :, None], self.harmonics, 0.0, self.omega)
        return h, o[:, :, 0]


def periodic_response(system: PeriodicSystem, forcing, method: str = "monodromy", *,
                      harmonics: int | None = None, tol: float = 1e-9, rtol: float = 1e-12,
                      max_harmonics: int = 400) -> PeriodicResponse:
    """Periodic steady state under a periodic force.

    Parameters
    ----------
    system : PeriodicSystem
        Given by its harmonics.
    forcing : dict {int: array_like (n,)} or array_like (n,)
        Fourier coefficients ``F_j`` of the force (N, N m); only ``j >= 0`` may be given.
        A plain vector is a constant force.
    method : {"monodromy", "hbm"}
    harmonics : int, optional
        HBM truncation ``H`` (no convergence loop); default: raised until converged.
    tol : float
        Accepted error estimate (relative to the largest coefficient).
    rtol : float
        Integration tolerance (monodromy route; scaled state).
    max_harmonics : int
        Upper bound of ``H`` (HBM) and of the kept harmonics (monodromy).

    Returns
    -------
    PeriodicResponse
    """
    if not isinstance(system, PeriodicSystem):
        raise TypeError("system: expected a PeriodicSystem")
    if system.is_piecewise or system.K_function is not None or system.C_function is not None:
        raise ValueError("system: periodic_response needs a system given by its harmonics")
    if method not in ("monodromy", "hbm"):
        raise ValueError(f"method: expected 'monodromy' or 'hbm', got {method!r}")
    t0 = time.perf_counter()
    n = system.n
    F = _forcing(forcing, n)
    spl = _split(system)
    w = system.omega
    rig = _rigid_part(spl, F, w)
    Fe = {j: spl.E.T @ v for j, v in F.items()}
    if method == "monodromy":
        h, Z, err, msg = _bvp(spl.system, Fe, rtol, max_harmonics)
    else:
        h, Z, err, msg = _hbm(spl.system, Fe, harmonics, tol, max_harmonics)
    X = Z @ spl.E.T
    if rig:
        J = max(int(h[-1]), max(abs(j) for j in rig))
        hh = np.arange(-J, J + 1)
        X2 = np.zeros((hh.size, n), complex)
        X2[int(h[0]) + J:int(h[-1]) + J + 1] = X
        for j, v in rig.items():
            X2[j + J] += v
        h, X = hh, X2
    V = 1j * w * h[:, None] * X
    ok = bool(np.isfinite(err) and err <= tol)
    message = msg + ("" if ok else f"; error estimate {err:.1e} above tol {tol:g}")
    return PeriodicResponse(h, np.concatenate([X, V], axis=1), w, method, float(err), ok,
                            message, time.perf_counter() - t0)


def _bvp(se: PeriodicSystem, Fe: dict, rtol: float, max_harmonics: int):
    st = ScaledState(se)
    n, m = se.n, 2 * se.n
    T, w = se.period, se.omega
    Phi, info = scaled_monodromy(st, "batched", rtol, rtol * 1e-2, None, 65536)
    if Phi is None:
        raise RuntimeError(f"periodic_response: monodromy integration failed: {info}")
    A = state_matrix_function(st)
    js = np.array(sorted(Fe), dtype=float)
    Bs = np.array([np.concatenate([np.zeros(n), st.Li @ Fe[int(j)] / st.s]) for j in js])

    def rhs(t, y):
        return A(t) @ y + (np.exp(1j * js * w * t) @ Bs).real

    fscale = max(float(np.abs(Bs).max()), 1e-300)
    atol = rtol * 1e-2 * fscale * T
    g = solve_ivp(rhs, (0.0, T), np.zeros(m), method="DOP853", rtol=rtol, atol=atol)
    if not g.success:
        raise RuntimeError(f"periodic_response: integration failed: {g.message}")
    y0 = np.linalg.solve(np.eye(m) - Phi, g.y[:, -1])
    lam0 = np.linalg.eigvals(st.mean_block())
    kmax = np.abs(lam0.imag).max(initial=0.0) / w + 2 * (se.max_harmonic or 0) + \
        int(np.abs(js).max(initial=0)) + 4
    N = int(2 ** np.ceil(np.log2(max(64.0, 4 * kmax))))
    N = min(N, 2 * max_harmonics + 2)
    tt = np.arange(N + 1) * T / N
    ysc = max(float(np.abs(y0).max()), 1e-300)
    sol = solve_ivp(rhs, (0.0, T), y0, method="DOP853", rtol=rtol, atol=rtol * 1e-2 * ysc,
                    t_eval=tt)
    if not sol.success:
        raise RuntimeError(f"periodic_response: integration failed: {sol.message}")
    Ys = sol.y[:, :N]
    closure = float(np.abs(sol.y[:, N] - y0).max() / max(np.abs(Ys).max(), 1e-300))
    c = np.fft.fftshift(np.fft.fft(Ys, axis=1) / N, axes=1)  # (m, N)
    h = np.arange(-(N // 2), N - N // 2)
    keep = np.abs(h) < N // 2
    c, h = c[:, keep], h[keep]
    Lt = st.Li.T
    Z = (Lt @ c[:n]).T  # z = L^-T (scaled first half)
    big = max(np.abs(c).max(), 1e-300)
    tail = float(np.abs(c[:, np.abs(h) > N // 4]).max(initial=0.0) / big)
    mult = np.abs(np.linalg.eigvals(Phi))
    near = float(np.abs(mult - 1).min(initial=np.inf))
    msg = (f"periodic BVP on the monodromy: closure {closure:.1e}, coefficient tail "
           f"{tail:.1e} ({N} samples per period)")
    if near < 1e-6:
        msg += f"; a multiplier within {near:.1e} of the unit circle: near resonance"
    return h, Z, closure + tail, msg


def _hbm(se: PeriodicSystem, Fe: dict, H, tol: float, max_harmonics: int):
    n = se.n
    jf = max(abs(j) for j in Fe)

    def solve(H):
        A = _hbm_matrix(se, H)
        b = np.zeros((2 * H + 1) * n, complex)
        for j, v in Fe.items():
            if abs(j) <= H:
                b[(j + H) * n:(j + H + 1) * n] = v
        return spla.spsolve(A, b).reshape(2 * H + 1, n)

    if H is not None:
        Z = solve(int(H))
        h = np.arange(-int(H), int(H) + 1)
        return h, Z, 0.0, f"harmonic balance, H={int(H)} (convergence not checked)"
    Hc = max(8, 2 * (se.max_harmonic or 0) + jf + 4)
    Z = solve(Hc)
    err = np.inf
    while True:
        H2 = min(Hc + max(4, Hc // 2), max_harmonics)
        Z2 = solve(H2)
        big = max(np.abs(Z2).max(), 1e-300)
        pad = np.zeros_like(Z2)
        pad[H2 - Hc:H2 + Hc + 1] = Z
        err = float(np.abs(Z2 - pad).max() / big)
        Hc, Z = H2, Z2
        if err <= tol or Hc >= max_harmonics:
            break
    h = np.arange(-Hc, Hc + 1)
    return h, Z, err, f"harmonic balance, H={Hc}: change {err:.1e} from the previous H"


# ---------------------------------------------------------------------------- HTF and PSD
def harmonic_transfer(system, B, outputs: Outputs, frequencies_hz, orders=(0,), *,
                      method: str = "hbm", harmonics: int | None = None) -> np.ndarray:
    """Harmonic transfer functions ``G_n(Omega)`` from inputs to outputs.

    Parameters
    ----------
    system : PeriodicSystem or floquet.modal.FloquetModes
        A system (``method="hbm"``) or its Floquet modes (``method="modal"``).
    B : array_like, shape (n, m_in)
        Force distribution: ``f = B u`` (e.g. unit forces at input DOFs).
    outputs : Outputs
    frequencies_hz : array_like, shape (nf,)
        Input frequencies (Hz), any sign, nonzero when there is a rigid-body mode.
    orders : sequence of int
        Output harmonics ``n`` (response at ``f + n f0``).
    method : {"hbm", "modal"}
    harmonics : int, optional
        HBM truncation ``H`` (default ``2 max(|orders|) + 4 x`` the system's highest
        harmonic + 8).

    Returns
    -------
    complex ndarray, shape (nf, len(orders), p, m_in)
        Output units per input unit.
    """
    if method == "modal":
        if not isinstance(system, FloquetModes):
            raise TypeError("system: method='modal' needs FloquetModes (floquet_modes(...))")
        return system.transfer(B, outputs, frequencies_hz, orders)
    if method != "hbm":
        raise ValueError(f"method: expected 'hbm' or 'modal', got {method!r}")
    if not isinstance(system, PeriodicSystem):
        raise TypeError("system: expected a PeriodicSystem")
    n = system.n
    B = np.asarray(B, dtype=float).reshape(n, -1)
    orders = [int(o) for o in orders]
    spl = _split(system)
    se = spl.system
    ne = se.n
    H = int(harmonics) if harmonics is not None else (
        2 * max(abs(o) for o in orders) + 4 * (se.max_harmonic or 0) + 8)
    w = system.omega
    f = np.atleast_1d(np.asarray(frequencies_hz, dtype=float))
    Be = spl.E.T @ B
    out = np.zeros((f.size, len(orders), outputs.p, B.shape[1]), complex)
    hs = np.arange(-H, H + 1)
    RRB = spl.R @ (spl.R.T @ B)
    parts = _hbm_parts(se, H)
    for a, fa in enumerate(f):
        Om = 2 * np.pi * fa
        A = _hbm_matrix(se, H, Om, parts)
        b = np.zeros(((2 * H + 1) * ne, B.shape[1]), complex)
        b[H * ne:(H + 1) * ne] = Be
        Z = spla.splu(A).solve(b).reshape(2 * H + 1, ne, -1)
        X = np.einsum("ab,jbm->jam", spl.E, Z)
        if spl.R.shape[1]:
            X[H] += RRB / (-(Om ** 2)) if Om != 0 else np.nan
        Y = np.concatenate([X, 1j * (Om + w * hs)[:, None, None] * X], axis=1)
        oh, Yo = outputs.apply(Y, hs, 1j * Om, w)
        for b_, o in enumerate(orders):
            if oh[0] <= o <= oh[-1]:
                out[a, b_] = Yo[o - oh[0]]
    return out


@dataclass(frozen=True, eq=False, repr=False)
class PSDResult(ResultFields):
    """Time-averaged one-sided output PSD.

    Attributes
    ----------
    frequency_hz : ndarray, shape (nf,)
    value : ndarray, shape (nf, p)
        One-sided PSD (output unit^2 / Hz).
    outputs : tuple of str
    units : tuple of str
        ``"<unit>^2/Hz"`` per output.
    orders : tuple of int
        Harmonic shifts summed.
    """

    frequency_hz: np.ndarray
    value: np.ndarray
    outputs: tuple
    units: tuple
    orders: tuple

    UNITS = {"frequency_hz": "Hz", "orders": "-"}
    DESCRIPTIONS = {"value": "one-sided PSD per output (output unit^2 / Hz)"}
    INDEX = "frequency_hz"

    def _summary(self) -> str:
        f = self.frequency_hz
        band = f", {f[0]:.4g}-{f[-1]:.4g} Hz" if f.size else ""
        return f"{f.size} frequencies{band}, outputs {', '.join(map(str, self.outputs))}"

    @classmethod
    def _from_saved(cls, arrays: dict[str, np.ndarray], meta: dict) -> PSDResult:
        e = cls._saved_entries(arrays, meta)
        return cls(e["frequency_hz"], e["value"], tuple(e["outputs"]), tuple(e["units"]),
                   tuple(e["orders"]))

    def band_average(self, edges_hz) -> np.ndarray:
        """Mean PSD in the bands ``[edges[i], edges[i+1])``: (nb, p)."""
        e = np.asarray(edges_hz, float)
        out = np.full((e.size - 1, self.value.shape[1]), np.nan)
        for i in range(e.size - 1):
            s = (self.frequency_hz >= e[i]) & (self.frequency_hz < e[i + 1])
            if s.any():
                out[i] = self.value[s].mean(axis=0)
        return out


def _input_psd(input_psd, m_in: int):
    if callable(input_psd):
        def S(f):
            v = np.asarray(input_psd(np.asarray(f, float)), dtype=float)
            return np.broadcast_to(v.reshape(v.shape + (1,) * (2 - v.ndim))
                                   if v.ndim < 2 else v, (np.size(f), m_in)) \
                if v.ndim else np.full((np.size(f), m_in), float(v))
        return S
    v = np.asarray(input_psd, dtype=float)
    if v.ndim > 1 or (v.ndim == 1 and v.size not in (1, m_in)) or np.any(v < 0) or \
            not np.all(np.isfinite(v)):
        raise ShapeError("input_psd", f"expected a PSD >= 0, scalar or ({m_in},) "
                         f"(one per input), or a callable f -> PSD, got {v!r}")
    return lambda f: np.broadcast_to(v, (np.size(f), m_in))


def output_psd(system, B, outputs: Outputs, input_psd, frequencies_hz, orders=None, *,
               method: str = "modal", harmonics: int | None = None) -> PSDResult:
    """Time-averaged output PSD under stationary, mutually uncorrelated inputs.

    Parameters
    ----------
    system : FloquetModes (``method="modal"``) or PeriodicSystem (``"hbm"``)
    B : array_like, shape (n, m_in)
        Force distribution of the inputs.
    outputs : Outputs
    input_psd : float, array_like (m_in,) or callable
        One-sided PSD of each input (input unit^2 / Hz), or ``f -> (nf,) / (nf, m_in)``.
    frequencies_hz : array_like, shape (nf,)
        Output frequencies (Hz, > 0).
    orders : sequence of int, optional
        Harmonic shifts ``n`` summed (default ``-8..8``).
    method : {"modal", "hbm"}
    harmonics : int, optional
        HBM truncation.

    Returns
    -------
    PSDResult
    """
    f = np.atleast_1d(np.asarray(frequencies_hz, dtype=float))
    if f.ndim != 1 or np.any(f <= 0) or not np.all(np.isfinite(f)):
        raise ShapeError("frequencies_hz", "expected positive finite frequencies")
    n = system.n
    B = np.asarray(B, dtype=float).reshape(n, -1)
    S = _input_psd(input_psd, B.shape[1])
    orders = tuple(range(-8, 9)) if orders is None else tuple(int(o) for o in orders)
    f0 = system.omega / (2 * np.pi)
    val = np.zeros((f.size, outputs.p))
    for o in orders:
        nu = f - o * f0
        nz = nu != 0
        G = harmonic_transfer(system, B, outputs, nu[nz], (o,), method=method,
                              harmonics=harmonics)[:, 0]  # (nf', p, m)
        val[nz] += np.einsum("fpm,fm->fp", np.abs(G) ** 2, S(np.abs(nu[nz])))
    units = tuple(f"({u})^2/Hz" if u else "1/Hz" for u in outputs.units)
    return PSDResult(f, val, outputs.names, units, orders)

