"""Periodic Floquet mode shapes (right and left) and the transient lines they produce.

Every free solution of ``y' = A(t) y`` (``y = [x, x']``, ``A`` of period ``T``,
``w = 2 pi / T``) is a sum of Floquet solutions

    y(t) = sum_k c_k exp(lambda_k t) p_k(t),     c_k = q_k(0)^H y(0),

with ``T``-periodic right shapes ``p_k(t) = sum_j P_kj exp(i j w t)`` and left shapes with
``q_k(t)^H p_l(t) = delta_kl`` at every ``t`` (rows ``q_k(t)^H = sum_j Q_kj exp(i j w t)``).
A linear output ``s(t) = C(t) y(t)`` (``C`` periodic too, e.g. a mesh force ``k(t) u``) then
shows, for each basis mode ``k`` and harmonic ``j``, a line at ``(Im lambda_k + j w) / 2 pi``
decaying at ``-Re lambda_k`` with the complex amplitude ``c_k (C * P_k)_j``: the sideband
structure that the whole-state energy of a mode does not give, its projection on a sensor
does.

Two routes, cross-checked in the tests:

``"monodromy"`` (default)
    The batched monodromy integration of :mod:`floquet.monodromy` samples ``Phi(t)`` in the
    period; ``p_k(t) = Phi(t) v_k exp(-lambda_k t)`` and
    ``q_k(t)^H = exp(lambda_k t) [V^-1 Phi(t)^-1]_k`` (``v_k`` eigenvectors of ``Phi(T)``)
    are Fourier-transformed over the samples: no truncation in harmonics, only sampling
    (the tail beyond the kept harmonics is reported).  The exponents are unfolded by the
    eigenvector-centred criterion (energy centroid of ``p_k``), as :func:`floquet.analyze`
    does.  Strongly damped multipliers below round-off are undetermined (NaN, reported).
``"hill"``
    Right and left eigenvectors of the Hill matrix (:func:`floquet.hill_operator`) at the
    basis exponents selected by :func:`floquet.hill` (truncation ``harmonics``), normalised
    so that ``sum_j Q_{k,-j} P_kj = 1`` (the time average of ``q_k^H p_k``).

Rigid-body modes (free drive train) are split off (:func:`floquet.split_rigid_body`); the
shapes are returned on the full state ``[x, x']`` (the left rows annihilate the rigid part).

Outputs are described by :class:`Outputs`: periodic rows on the state (Fourier coefficients
``C_l``) followed by ``d`` time derivatives (velocity from displacement rows, acceleration
from velocity rows: each Fourier term ``exp(s t)`` is multiplied by ``s^d``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType

import numpy as np
import scipy.linalg as sla
from scipy.optimize import linear_sum_assignment

from floquet._propagate import ScaledState, scaled_monodromy
from floquet.errors import ShapeError
from floquet.hill import hill, hill_operator
from floquet.result import order_exponents
from floquet.resultstyle import ResultFields
from floquet.rigid import split_rigid_body
from floquet.system import PeriodicSystem

__all__ = ["FloquetModes", "Outputs", "TransientLines", "floquet_modes"]


# ---------------------------------------------------------------------------- outputs
@dataclass(frozen=True, eq=False)
class Outputs:
    """Linear, possibly periodic outputs ``s_i(t) = (d/dt)^{d_i} (C(t) y(t))_i``.

    Attributes
    ----------
    names : tuple of str, length p
    rows : mapping int -> complex ndarray (p, 2n)
        Fourier coefficients ``C(t) = sum_l C_l exp(i l w t)`` of the output matrix on the
        state ``y = [x, x']`` (``C_{-l} = conj(C_l)`` for real outputs).
    derivative : int ndarray, shape (p,)
        Time derivatives applied to each row (0, 1 or 2).
    units : tuple of str, length p
    """

    names: tuple
    rows: Mapping
    derivative: np.ndarray
    units: tuple = ()

    @classmethod
    def from_rows(cls, names, rows, derivative=0, units=None) -> Outputs:
        """Build from constant rows (p, 2n) or periodic rows ``{l: (p, 2n)}``.

        Parameters
        ----------
        names : sequence of str, length p
        rows : array_like (p, 2n) or dict {int: array_like (p, 2n)}
            Only ``l >= 0`` given: ``C_{-l} = conj(C_l)`` is completed.
        derivative : int or sequence of int (p,)
        units : sequence of str (p,), optional
        """
        names = tuple(str(x) for x in names)
        p = len(names)
        raw = rows if isinstance(rows, Mapping) else {0: rows}
        out = {}
        for key, val in raw.items():
            a = np.array(val, dtype=complex)
            if a.ndim == 1:
                a = a[None, :]
            if a.ndim != 2 or a.shape[0] != p:
                raise ShapeError("rows", f"expected shape ({p}, 2n), got {a.shape}")
            out[int(key)] = a
        widths = {a.shape[1] for a in out.values()}
        if len(widths) != 1 or next(iter(widths)) % 2:
            raise ShapeError("rows", f"all rows must have the same even width 2n, got {widths}")
        if not any(j < 0 for j in out):
            for j in [j for j in out if j > 0]:
                out[-j] = out[j].conj()
        d = np.broadcast_to(np.asarray(derivative, dtype=int), (p,)).copy()
        if np.any(d < 0):
            raise ShapeError("derivative", f"expected integers >= 0, got {d}")
        u = tuple(units) if units is not None else ("",) * p
        if len(u) != p:
            raise ShapeError("units", f"expected {p} units, got {len(u)}")
        for a in out.values():
            a.setflags(write=False)
        d.setflags(write=False)
        return cls(names, MappingProxyType(dict(sorted(out.items()))), d, u)

    @property
    def p(self) -> int:
        """Number of outputs."""
        return len(self.names)

    @property
    def state_size(self) -> int:
        """``2n``."""
        return next(iter(self.rows.values())).shape[1]

    def select(self, names) -> Outputs:
        """The outputs named ``names`` (in that order)."""
        idx = [self.names.index(nm) for nm in names]
        return Outputs(tuple(self.names[i] for i in idx),
                       MappingProxyType({j: a[idx] for j, a in self.rows.items()}),
                       self.derivative[idx], tuple(self.units[i] for i in idx))

    def apply(self, coeffs: np.ndarray, harmonics: np.ndarray, s, omega: float):
        """Output Fourier coefficients of state coefficients.

        Parameters
        ----------
        coeffs : complex ndarray, shape (nh, 2n, q)
            State coefficients at the contiguous harmonics ``harmonics`` (nh,) of ``q``
            solutions ``exp(s_k t) sum_j coeffs[j, :, k] exp(i j w t)``.
        harmonics : int ndarray, shape (nh,)
        s : complex scalar or ndarray (q,)
            Exponent of each solution (0 for a periodic one, ``i Omega`` for a forced one).
        omega : float
            Fundamental (rad/s).

        Returns
        -------
        out_harmonics : int ndarray, shape (nh_out,)
        out : complex ndarray, shape (nh_out, p, q)
        """
        coeffs = np.asarray(coeffs)
        ls = np.array(sorted(self.rows))
        h0 = int(harmonics[0])
        out_h = np.arange(h0 + ls.min(), int(harmonics[-1]) + ls.max() + 1)
        nh = coeffs.shape[0]
        out = np.zeros((out_h.size, self.p, coeffs.shape[2]), dtype=complex)
        for lv in ls:
            C = np.asarray(self.rows[int(lv)])
            i0 = h0 + int(lv) - int(out_h[0])
            out[i0:i0 + nh] += np.einsum("pi,jiq->jpq", C, coeffs)
        s = np.broadcast_to(np.asarray(s, dtype=complex), (coeffs.shape[2],))
        if np.any(self.derivative):
            fac = (s[None, None, :] + 1j * omega * out_h[:, None, None]) ** \
                self.derivative[None, :, None]
            out = out * fac
        return out_h, out


# ---------------------------------------------------------------------------- modes
@dataclass(frozen=True, eq=False)
class TransientLines:
    """Lines of a free response ``s_i(t) = sum_{k,j} a[i, k, j] exp((lambda_k + i h_j w) t)``.

    Attributes
    ----------
    outputs : tuple of str, length p
    units : tuple of str, length p
    exponents : complex ndarray, shape (q,)
        Basis exponents ``lambda_k`` (rad/s).
    harmonics : int ndarray, shape (nh,)
    amplitude : complex ndarray, shape (p, q, nh)
        Complex amplitude of each line (two-sided: a real signal has the conjugate line from
        the conjugate mode).
    frequency_hz : ndarray, shape (q, nh)
        ``(Im lambda_k + h_j w) / 2 pi`` (signed).
    decay_rate : ndarray, shape (q,)
        ``-Re lambda_k`` (1/s).
    omega : float
    rigid_drift : ndarray, shape (2, r)
        Rigid-body coordinates and rates of the initial state (their motion is a drift, no
        line).
    """

    outputs: tuple
    units: tuple
    exponents: np.ndarray
    harmonics: np.ndarray
    amplitude: np.ndarray
    frequency_hz: np.ndarray
    decay_rate: np.ndarray
    omega: float
    rigid_drift: np.ndarray = field(default_factory=lambda: np.zeros((2, 0)))

    def signal(self, t) -> np.ndarray:
        """Reconstructed outputs at times ``t`` (nt,): real ndarray (nt, p) (no drift)."""
        t = np.asarray(t, dtype=float)
        s = self.exponents[:, None] + 1j * self.omega * self.harmonics[None, :]  # (q, nh)
        good = np.isfinite(s) & np.all(np.isfinite(self.amplitude), axis=0)
        amp = np.where(good[None], self.amplitude, 0.0)
        E = np.exp(np.where(good, s, 0.0)[None] * t[:, None, None])  # (nt, q, nh)
        return np.einsum("pqh,tqh->tp", amp, E).real

    def one_sided(self, output: int | str, min_relative: float = 0.0):
        """Positive-frequency lines of one output, strongest first.

        Returns
        -------
        dict of ndarrays
            ``frequency_hz``, ``amplitude`` (peak amplitude of the real line, ``2 |a|``;
            ``|a|`` at 0 Hz), ``decay_rate``, ``mode`` (index into ``exponents``),
            ``harmonic``, ``phase`` (rad).
        """
        i = self.outputs.index(output) if isinstance(output, str) else int(output)
        a = self.amplitude[i]
        f = self.frequency_hz
        q, nh = f.shape
        kk, jj = np.meshgrid(np.arange(q), np.arange(nh), indexing="ij")
        sel = (f > 0) & np.isfinite(a)
        amp = np.where(f > 0, 2 * np.abs(a), np.abs(a))[sel]
        order = np.argsort(-amp)
        keep = amp[order] >= min_relative * (amp.max(initial=0.0))
        order = order[keep]
        return {"frequency_hz": f[sel][order], "amplitude": amp[order],
                "decay_rate": np.broadcast_to(self.decay_rate[:, None], f.shape)[sel][order],
                "mode": kk[sel][order], "harmonic": self.harmonics[jj[sel][order]],
                "phase": np.angle(a[sel][order])}


@dataclass(frozen=True, eq=False, repr=False)
class FloquetModes(ResultFields):
    """Right and left periodic Floquet shapes of the basis exponents.

    Attributes
    ----------
    exponents : complex ndarray, shape (q,)
        Basis exponents (rad/s), unfolded, ordered as :func:`floquet.result.order_exponents`;
        NaN where undetermined.
    harmonics : int ndarray, shape (nh,)
        Contiguous harmonics ``-J..J`` of the coefficients.
    right : complex ndarray, shape (nh, 2n, q)
        ``P[j, :, k]``: coefficients of ``p_k(t)`` on the full state ``[x, x']``.
    left : complex ndarray, shape (nh, q, 2n)
        ``Q[j, k, :]``: coefficients of the row ``q_k(t)^H``.
    period, omega : float
    R : ndarray, shape (n, r)
        M-orthonormal rigid-body vectors (``r = 0`` when none).
    M : ndarray, shape (n, n)
    method : str
        ``"monodromy"`` or ``"hill"``.
    tail : float
        Largest norm fraction (square root of the energy fraction) of a shape on the upper
        half of the sampled band (monodromy: an aliasing indicator) or on the truncation
        harmonics +-H (Hill).
    success : bool
    message : str
    """

    exponents: np.ndarray
    harmonics: np.ndarray
    right: np.ndarray
    left: np.ndarray
    period: float
    omega: float
    R: np.ndarray
    M: np.ndarray
    method: str
    tail: float
    success: bool
    message: str

    UNITS = {"exponents": "rad/s", "harmonics": "-", "right": "-", "left": "-", "period": "s",
             "omega": "rad/s", "tail": "-"}
    DESCRIPTIONS = {"exponents": "basis Floquet exponents", "right": "right shape coefficients",
                    "left": "left shape coefficients",
                    "R": "M-orthonormal rigid-body vectors",
                    "M": "mass matrix (kg, kg m^2 by coordinate)"}

    def _summary(self) -> str:
        f = self.frequencies_hz[np.isfinite(self.frequencies_hz)]
        band = f", {f.min():.4g}-{f.max():.4g} Hz" if f.size else ""
        return (f"{self.exponents.size} modes{band}, {self.harmonics.size} harmonics, "
                f"method={self.method}, tail={self.tail:.3g}")

    @property
    def n(self) -> int:
        return self.M.shape[0]

    @property
    def frequencies_hz(self) -> np.ndarray:
        """``|Im lambda_k| / 2 pi`` (Hz), shape (q,)."""
        return np.abs(self.exponents.imag) / (2 * np.pi)

    def right_at(self, t) -> np.ndarray:
        """``p_k(t)``: complex (2n, q)."""
        e = np.exp(1j * self.omega * self.harmonics * float(t))
        return np.tensordot(e, self.right, axes=1)

    def left_at(self, t) -> np.ndarray:
        """``q_k(t)^H`` rows: complex (q, 2n)."""
        e = np.exp(1j * self.omega * self.harmonics * float(t))
        return np.tensordot(e, self.left, axes=1)

    def initial_coordinates(self, y0) -> np.ndarray:
        """Modal amplitudes ``c_k = q_k(0)^H y0`` of an initial state at ``t = 0``; (q,)."""
        y0 = _state(y0, 2 * self.n, "y0")
        return self.left_at(0.0) @ y0

    def transient(self, y0, outputs: Outputs) -> TransientLines:
        """Lines of the free response from the state ``y0 = [x0, v0]`` at ``t = 0``.

        Parameters
        ----------
        y0 : array_like, shape (2n,)
        outputs : Outputs

        Returns
        -------
        TransientLines
        """
        if outputs.state_size != 2 * self.n:
            raise ShapeError("outputs", f"rows act on a state of size {outputs.state_size}, "
                             f"the modes on {2 * self.n}")
        y0 = _state(y0, 2 * self.n, "y0")
        c = self.initial_coordinates(y0)
        coeffs = self.right * np.where(np.isfinite(c), c, np.nan)[None, None, :]
        hs, amp = outputs.apply(coeffs, self.harmonics, self.exponents, self.omega)
        f = (self.exponents.imag[:, None] + self.omega * hs[None, :]) / (2 * np.pi)
        n = self.n
        drift = np.zeros((2, self.R.shape[1]))
        if self.R.size:
            drift = np.stack([self.R.T @ self.M @ y0[:n], self.R.T @ self.M @ y0[n:]])
        return TransientLines(outputs.names, outputs.units, self.exponents, hs,
                              amp.transpose(1, 2, 0), f, -self.exponents.real, self.omega,
                              drift)

    def transfer(self, B, outputs: Outputs, frequencies_hz, orders) -> np.ndarray:
        """Harmonic transfer functions from the modal expansion (see :mod:`floquet.forced`).

        Parameters
        ----------
        B : array_like, shape (n, m_in)
            Force distribution of the inputs (``M x'' + C x' + K x = B u``).
        outputs : Outputs
        frequencies_hz : array_like, shape (nf,)
            Input frequencies ``Omega / 2 pi`` (Hz), any sign.
        orders : sequence of int
            Output harmonics ``n``: the response at ``Omega + n w``.

        Returns
        -------
        complex ndarray, shape (nf, len(orders), p, m_in)
        """
        n = self.n
        B = np.asarray(B, dtype=float).reshape(n, -1)
        Bs = np.zeros((2 * n, B.shape[1]))
        Bs[n:] = np.linalg.solve(self.M, B)
        Om = 2 * np.pi * np.atleast_1d(np.asarray(frequencies_hz, dtype=float))
        orders = [int(o) for o in orders]
        w = self.omega
        h = self.harmonics
        lam = self.exponents
        good = np.isfinite(lam)
        lam_g = np.where(good, lam, 0.0)
        static = replace(outputs, derivative=np.zeros_like(outputs.derivative))
        ch, Cp = static.apply(np.where(good, self.right, 0.0), h, 0.0, w)  # (nc, p, q)
        QB = np.einsum("jki,im->jkm", np.where(good[None, :, None], self.left, 0.0), Bs)
        out = np.zeros((Om.size, len(orders), outputs.p, B.shape[1]), dtype=complex)
        with np.errstate(divide="ignore", invalid="ignore"):
            D = [np.where(good, 1.0 / (1j * (Om[:, None] + w * m) - lam_g[None, :]), 0.0)
                 for m in h]
        for b, o in enumerate(orders):
            acc = np.zeros((Om.size, outputs.p, B.shape[1]), dtype=complex)
            for mi, m in enumerate(h):
                c = o - int(m) - int(ch[0])
                if 0 <= c < ch.size:
                    acc += np.einsum("pk,fk,km->fpm", Cp[c], D[mi], QB[mi])
            out[:, b] = acc
        if self.R.size:
            # rigid body: x = R R^T B u / (-Omega^2), v = i Omega x (constant coefficients)
            RRB = self.R @ (self.R.T @ B)
            with np.errstate(divide="ignore", invalid="ignore"):
                a_x, a_v = -1.0 / Om ** 2, -1j / Om
            for b, o in enumerate(orders):
                Co = static.rows.get(o)
                if Co is None:
                    continue
                Co = np.asarray(Co)
                out[:, b] += (a_x[:, None, None] * (Co[:, :n] @ RRB)[None]
                              + a_v[:, None, None] * (Co[:, n:] @ RRB)[None])
        d = outputs.derivative
        if np.any(d):
            for b, o in enumerate(orders):
                out[:, b] *= (1j * (Om[:, None, None] + w * o)) ** d[None, :, None]
        return out


def _state(y0, m: int, name: str) -> np.ndarray:
    y = np.asarray(y0, dtype=float)
    if y.shape != (m,) or not np.all(np.isfinite(y)):
        raise ShapeError(name, f"expected a finite vector of shape ({m},), got {y.shape}")
    return y


def _blockdiag(a, b):
    return sla.block_diag(a, b)


def floquet_modes(system: PeriodicSystem, method: str = "monodromy", *, harmonics: int = 16,
                  rtol: float = 1e-11, tail_tol: float = 1e-12,
                  intervals: int = 32) -> FloquetModes:
    """Right and left periodic Floquet shapes of ``system``'s basis exponents.

    Parameters
    ----------
    system : PeriodicSystem
        Given by its harmonics (``from_harmonics`` / ``from_samples``).
    method : {"monodromy", "hill"}
        See the module docstring.
    harmonics : int
        Hill truncation ``H`` (``method="hill"``).
    rtol : float
        Integration tolerance of the monodromy (state scaled to O(1)); atol = rtol / 100.
    tail_tol : float
        Monodromy: keep the harmonics ``-J..J`` outside which every shape has at most this
        fraction of its norm (square root of the energy fraction).
    intervals : int
        Monodromy: sub-intervals of the batched integration (more give more samples of
        ``Phi(t)`` per period: the sampled band is at least ``+-intervals / 2`` harmonics).

    Returns
    -------
    FloquetModes
    """
    if not isinstance(system, PeriodicSystem):
        raise TypeError("system: expected a PeriodicSystem")
    if system.is_piecewise or system.K_function is not None or system.C_function is not None:
        raise ValueError("system: floquet_modes needs a system given by its harmonics")
    if method not in ("monodromy", "hill"):
        raise ValueError(f"method: expected 'monodromy' or 'hill', got {method!r}")
    split = split_rigid_body(system)
    se = split.system
    E = split.E
    n = system.n
    Ep = np.linalg.solve(E.T @ system.M @ E, E.T @ system.M)  # z = Ep x
    if method == "monodromy":
        lam, P, Q, hs, tail, msgs = _monodromy_shapes(se, rtol, tail_tol, intervals)
    else:
        lam, P, Q, hs, tail, msgs = _hill_shapes(se, harmonics)
    # elastic -> full coordinates
    P = np.einsum("ab,jbk->jak", _blockdiag(E, E), P)
    Q = np.einsum("jkb,ba->jka", Q, _blockdiag(Ep, Ep))
    o = order_exponents(np.where(np.isfinite(lam), lam, -1e300))
    lam, P, Q = lam[o], P[:, :, o], Q[:, o, :]
    bad = int(np.sum(~np.isfinite(lam)))
    if split.note:
        msgs.append(split.note)
    success = bad == 0 and not any(m.startswith("!") for m in msgs)
    msgs = [m.lstrip("!") for m in msgs]
    if success:
        msgs.insert(0, f"{lam.size} periodic Floquet shapes on harmonics "
                       f"{int(hs[0])}..{int(hs[-1])} ({method})")
    return FloquetModes(lam, hs, P, Q, system.period, system.omega,
                        split.R if split.count else np.zeros((n, 0)), system.M, method,
                        float(tail), success, "; ".join(msgs))


def _monodromy_shapes(se: PeriodicSystem, rtol: float, tail_tol: float, intervals: int):
    st = ScaledState(se)
    Phi_s, info = scaled_monodromy(st, "batched", rtol, rtol * 1e-2, int(intervals), 65536)
    msgs = []
    m = 2 * se.n
    if Phi_s is None:
        nan = np.full(m, np.nan + 0j)
        return (nan, np.full((1, m, m), np.nan + 0j), np.full((1, m, m), np.nan + 0j),
                np.array([0]), np.nan, [f"!integration failed: {info.get('message', '')}"])
    S = info["samples"]  # (Ps, m, m), Phi(t_k) in the scaled state
    Ps = S.shape[0]
    T, w = se.period, se.omega
    t = np.arange(Ps) * T / Ps
    mu, V = np.linalg.eig(Phi_s)
    unreliable = np.abs(mu) < 1e2 * np.finfo(float).eps * np.linalg.norm(Phi_s, 2)
    with np.errstate(divide="ignore"):
        folded = np.log(mu) / T
    folded = np.where(unreliable, 0.0, folded)
    jf = np.rint(np.fft.fftfreq(Ps) * Ps)
    Vi = np.linalg.inv(V)
    Si = np.linalg.inv(S)
    lam = np.empty_like(folded)
    cp = np.empty((Ps, m, m), complex)
    cq = np.empty((Ps, m, m), complex)
    for k0 in range(0, m, 16):  # chunks of modes: memory (Ps, m, 16) per array
        sl = slice(k0, min(m, k0 + 16))
        Y = S @ V[:, sl]  # (Ps, m, c)
        p = Y * np.exp(-np.outer(t, folded[sl]))[:, None, :]
        c = np.fft.fft(p, axis=0)
        e = np.sum(np.abs(c) ** 2, axis=1)
        e /= np.maximum(e.sum(axis=0), 1e-300)
        lam[sl] = folded[sl] + 1j * w * np.rint(jf @ e)
        # periodic parts relative to the unfolded exponents; left rows from Phi(t)^-1
        p = Y * np.exp(-np.outer(t, lam[sl]))[:, None, :]
        cp[:, :, sl] = np.fft.fft(p, axis=0) / Ps
        q = (Vi[None, sl] @ Si) * np.exp(np.outer(t, lam[sl]))[:, :, None]  # (Ps, c, m)
        cq[:, sl, :] = np.fft.fft(q, axis=0) / Ps
    del Si
    cp = np.fft.fftshift(cp, axes=0)
    cq = np.fft.fftshift(cq, axes=0)
    hs_all = np.arange(-(Ps // 2), Ps - Ps // 2)
    ep = np.sum(np.abs(cp) ** 2, axis=1)
    ep /= np.maximum(ep.sum(axis=0), 1e-300)
    eq = np.sum(np.abs(cq) ** 2, axis=2)
    eq /= np.maximum(eq.sum(axis=0), 1e-300)
    ok = ~unreliable
    J = Ps // 2 - 1
    for Jc in range(Ps // 2):
        out = np.abs(hs_all) > Jc
        if (ep[out][:, ok].sum(axis=0).max(initial=0.0) <= tail_tol ** 2
                and eq[out][:, ok].sum(axis=0).max(initial=0.0) <= tail_tol ** 2):
            J = Jc
            break
    keep = np.abs(hs_all) <= J
    # energy on the upper half of the sampled band: aliasing indicator
    hi = np.abs(hs_all) > Ps // 4
    tail = float(np.sqrt(max(ep[hi][:, ok].sum(axis=0).max(initial=0.0),
                             eq[hi][:, ok].sum(axis=0).max(initial=0.0))))
    # scaled -> physical state: y = Sm y_s
    Lt = st.Li.T
    Sm = _blockdiag(Lt, st.s * Lt)
    Smi = _blockdiag(st.L.T, st.L.T / st.s)
    P = np.einsum("ab,jbk->jak", Sm, cp[keep])
    Q = np.einsum("jkb,ba->jka", cq[keep], Smi)
    lam = np.where(unreliable, np.nan + 1j * np.nan, lam)
    P[:, :, unreliable] = np.nan
    Q[:, unreliable, :] = np.nan
    if unreliable.any():
        msgs.append(f"!{int(unreliable.sum())} multiplier(s) below round-off of the largest: "
                    "strongly damped shapes undetermined (NaN), use method='hill'")
    if tail > 1e-6:
        bad = "!" if tail > 1e-4 else ""
        msgs.append(f"{bad}shapes carry {tail:.1e} of their norm near the sampling limit "
                    f"({Ps} samples per period): aliasing")
    if not info.get("success", True):
        msgs.append(f"!integration accuracy not reached: {info.get('message', '')}")
    return lam, P, Q, hs_all[keep], tail, msgs


def _hill_shapes(se: PeriodicSystem, H: int):
    n = se.n
    L = np.linalg.cholesky(se.M)
    Li = sla.solve_triangular(L, np.eye(n), lower=True)
    Kn = {j: Li @ np.asarray(v) @ Li.T for j, v in se.K_harmonics.items()}
    Cn = {j: Li @ np.asarray(v) @ Li.T for j, v in se.C_harmonics.items()}
    sn = PeriodicSystem.from_harmonics(np.eye(n), Cn, Kn, se.period)
    hr = hill(sn, harmonics=H, rigid_body="keep")
    msgs = [] if hr.success else [f"!Hill: {hr.message}"]
    op = hill_operator(sn, H)
    lam_all, VL, VR = sla.eig(op.matrix(), left=True, right=True)
    target = np.asarray(hr.exponents)
    r, c = linear_sum_assignment(np.abs(target[:, None] - lam_all[None, :]))
    idx = c[np.argsort(r)]
    lam = lam_all[idx]
    w = se.omega
    nb, m = 2 * H + 1, 2 * n
    hs = np.arange(-H, H + 1)
    U = VR[:, idx].reshape(nb, m, -1)
    z = U[:, :n]  # (nb, n, q): x~ coefficients (M = I: z = x~)
    s_fac = lam[None, None, :] + 1j * w * hs[:, None, None]
    v = s_fac * z
    # scale of the second half: u2 = (lambda + i j w) z / s
    u2 = U[:, n:]
    flat = np.abs(u2).reshape(-1, u2.shape[2]).argmax(axis=0)
    s = (v.reshape(-1, v.shape[2])[flat, np.arange(lam.size)]
         / u2.reshape(-1, u2.shape[2])[flat, np.arange(lam.size)])
    rows = VL[:, idx].conj().T.reshape(-1, nb, m)  # (q, nb, m): l^H blocks by harmonic j
    rows = np.concatenate([rows[:, :, :n], rows[:, :, n:] / s[:, None, None]], axis=2)
    Pn = np.concatenate([z, v], axis=1)  # (nb, 2n, q) on [x~, v~]
    # row function coefficient at harmonic m is block -m of l^H
    Qn = rows[:, ::-1, :].transpose(1, 0, 2)  # (nb, q, 2n)
    norm = np.einsum("jki,jik->k", Qn[::-1], Pn)
    Qn = Qn / norm[None, :, None]
    # x~ = L^T x
    P = np.einsum("ab,jbk->jak", _blockdiag(Li.T, Li.T), Pn)
    Q = np.einsum("jkb,ba->jka", Qn, _blockdiag(L.T, L.T))
    e = np.sum(np.abs(z) ** 2, axis=1)
    e /= np.maximum(e.sum(axis=0), 1e-300)
    tail = float(np.sqrt(np.maximum(e[0], e[-1]).max(initial=0.0))) if H else 0.0
    return lam, P, Q, hs, tail, msgs
