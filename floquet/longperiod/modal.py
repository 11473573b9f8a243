"""Transient (free-response) lines of a periodic system over a long period.

The free response of ``y' = A(t) y`` (``y = [x, x']``, period ``T``, ``w = 2 pi / T``) from
``y(0) = y0`` is ``y(t) = Phi(t) y0`` on ``[0, T]`` and ``Phi(t) Phi(T)^N y0`` after ``N``
periods.  With the eigenvectors ``v_k`` of the monodromy matrix ``Phi(T)`` (multipliers
``mu_k = exp(lambda_k T)``) and ``y0 = sum_k c_k v_k`` (``c = V^-1 y0``, the left
eigenvectors), an output ``s(t) = C(t) y(t)`` is

    s(t) = sum_k c_k exp(lambda_k t) [C(t) Phi(t) v_k exp(-lambda_k t)],

the bracket ``T``-periodic: a line at ``(Im lambda_k + j w) / 2 pi`` for every harmonic ``j``
of its Fourier series, decaying at ``-Re lambda_k``.  :func:`long_period_transient` samples
the bracket at ``Ps`` equally spaced times and takes its FFT.  It is built for periods
that hold thousands of cycles of the highest mode (a tooth fault periodic in a gear's
revolution), where storing ``Phi(t)`` at every sample would not fit in memory:

* The state is taken to the modal coordinates ``z`` of the time-averaged system in real
  form (``A_0 = Psi Lambda Psi^-1`` with a 2 x 2 block ``[[sigma, omega], [-omega,
  sigma]]`` per complex pair, in the mass-normalised scaled state), where
  ``z' = Lambda z + B F(t) Cr z`` with the time-varying part factored exactly at its rank
  (``dA(t) = Lf F(t) Rf^T``; a gearbox: one term per mesh).  The right-hand side costs a
  block-diagonal scaling and two thin products instead of a dense product, in real
  arithmetic.
* The period is cut into ``intervals`` sub-intervals whose propagators ``E_p(tau)`` from the
  identity are integrated side by side by one DOP853 run (vectorized over the
  sub-intervals); at each sample time inside a sub-interval only the output rows
  ``C(t) E_p(tau)`` (``p x 2n``) are kept, from the solver's dense output.  Then
  ``Phi(t_p) = E_{p-1}(h) ... E_0(h)`` and ``C(t) Phi(t) V = [C(t) E_p(tau)] Phi(t_p) V``.
* Exponents are unfolded by the time-averaged system's eigenvalues (the ``"mean"``
  convention of :func:`floquet.monodromy`, :func:`floquet.unfold_exponents`), one-to-one:
  every mode is labelled by the mean-system eigenvalue it is matched to (``reference``).
  The eigenvector-centred criterion of :mod:`floquet.modal` needs the whole state at every
  sample, which is what this module avoids storing.

What it cannot give: multipliers below round-off of the largest (``|mu| < 1e2 eps
||Phi(T)||``: a mode damped by more than ~31 / T, i.e. 180 1/s over a 0.175 s period).
Their eigenvectors and exponents are noise; their lines are left out (amplitudes and
exponents NaN, ``status`` ``"underflow"``), and the mean-system eigenvalues that were not
matched by a determined mode are the ones concerned (``reference`` of those modes).  The
error of the rest is estimated by a second run at ``rtol / refine``: per mode and output
the largest difference of a line amplitude; a mode whose lines differ by more than
``tol`` times the output's ``scale`` is left out too (``status`` ``"inaccurate"``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from scipy.integrate import DOP853
from scipy.optimize import linear_sum_assignment

from floquet._linalg import real_modal_form
from floquet._propagate import ScaledState
from floquet.errors import ShapeError
from floquet.modal import Outputs, TransientLines
from floquet.monodromy import unfold_exponents
from floquet.result import order_exponents
from floquet.rigid import split_rigid_body
from floquet.system import PeriodicSystem

__all__ = ["LongPeriodTransient", "long_period_transient", "output_samples",
           "real_modal_form", "sampled_lines", "transient_result"]


@dataclass(frozen=True, eq=False)
class LongPeriodTransient:
    """Free-response lines over a long period with their error estimate.

    Attributes
    ----------
    lines : floquet.modal.TransientLines
        Of the finer run; modes not determined have NaN exponents and amplitudes.
    reference : complex ndarray, shape (q,)
        The time-averaged system's eigenvalue each mode is matched to (rad/s).
    status : tuple of str, length q
        ``"ok"``, ``"underflow"`` (multiplier below round-off) or ``"inaccurate"`` (error
        estimate above ``tol``).
    error_estimate : ndarray, shape (p, q)
        Largest difference of a line amplitude (peak, ``2 |a|``, in the output's unit) of
        each mode between the two runs (NaN where not determined in both).
    scale : ndarray, shape (p,)
        The amplitude ``tol`` is relative to, per output.
    multipliers : complex ndarray, shape (q,)
        Of the finer run, NaN where below round-off.
    samples : int
        Samples of the period (the FFT length).
    tail : float
        Largest fraction (root of the energy) of an output's free lines in the upper half of
        the sampled band: an aliasing indicator.
    tol : float
    success : bool
        The integrations succeeded, at least one mode is determined, no mode was left out
        as inaccurate (modes below round-off are left out and named, not a failure), the
        reported modes meet ``tol`` and ``tail`` is at most :func:`transient_result`'s
        ``tail_max`` (1e-4 here; not used by
        :func:`floquet.longperiod.localmodal.local_fault_transient`, which compares every
        other sample instead).
    message : str
    wall_time_s : float
    info : dict
        Sub-intervals, right-hand-side evaluations, rank of the variation.
    """

    lines: TransientLines
    reference: np.ndarray
    status: tuple
    error_estimate: np.ndarray
    scale: np.ndarray
    multipliers: np.ndarray
    samples: int
    tail: float
    tol: float
    success: bool
    message: str
    wall_time_s: float
    info: dict

    @property
    def determined(self) -> np.ndarray:
        """Boolean (q,): modes whose lines are reported."""
        return np.array([s == "ok" for s in self.status], dtype=bool)

    def left_out(self) -> dict:
        """``{"underflow": [...], "inaccurate": [...]}``: the reference eigenvalues of the
        modes left out, as ``(frequency_hz, decay_rate)`` pairs with Im >= 0, ascending."""
        out = {}
        for kind in ("underflow", "inaccurate"):
            ref = [self.reference[k] for k, s in enumerate(self.status) if s == kind]
            pairs = sorted((abs(r.imag) / (2 * np.pi), -r.real) for r in ref
                           if r.imag >= 0)
            out[kind] = pairs
        return out


# ---------------------------------------------------------------------------- setup
@dataclass(frozen=True, eq=False)
class _Modal:
    """The elastic system in mean-system modal coordinates ``z`` (see the module doc)."""

    lam: np.ndarray  # (N,) mean-system eigenvalues (complex)
    diag: np.ndarray  # (N,) real modal form: z_r' = diag_r z_r + off_r z_partner(r)
    off: np.ndarray  # (N,)
    partner: np.ndarray  # (N,) int
    Psi: np.ndarray  # (N, N) real: y_s = Psi z
    Psi_inv: np.ndarray
    B: np.ndarray  # (N, a)
    Cr: np.ndarray  # (b, N)
    jj: np.ndarray  # (J,) positive harmonics of the variation
    F: np.ndarray  # (J, a, b): dA(t) = Lf [2 Re sum_j F_j e^{i j w t}] Rf^T
    to_state: np.ndarray  # (2n_full, N): full physical state = to_state @ z
    from_state: np.ndarray  # (N, 2n_full): z = from_state @ y (elastic part)
    rank: tuple


def _harmonic_blocks(system: PeriodicSystem, which: str) -> dict:
    h = system.K_harmonics if which == "K" else system.C_harmonics
    return {int(j): np.asarray(v) for j, v in h.items() if int(j) > 0 and np.any(v)}


def _modal_setup(system: PeriodicSystem, split) -> _Modal:
    se = split.system
    n = se.n
    st = ScaledState(se)
    L, Li, s = st.L, st.Li, st.s
    Psi, diag, off, partner, lam = real_modal_form(st.mean_block())
    Psi_inv = np.linalg.inv(Psi)
    # the variation dA_j = [[0, 0], [-K_j / s, -C_j]] (scaled): its column range (lower
    # block) and row space, from the Gram sums over the harmonics (real bases: dA(t) real)
    Kh, Ch = _harmonic_blocks(se, "K"), _harmonic_blocks(se, "C")
    jj = np.array(sorted(set(Kh) | set(Ch)), dtype=int)
    rows = {}
    Gl = np.zeros((n, n))
    Gr = np.zeros((2 * n, 2 * n))
    for j in jj:
        Dj = np.zeros((n, 2 * n), complex)
        if j in Kh:
            Dj[:, :n] = -(Li @ Kh[j] @ Li.T) / s
        if j in Ch:
            Dj[:, n:] = -(Li @ Ch[j] @ Li.T)
        rows[j] = Dj
        Gl += np.real(Dj @ Dj.conj().T)
        Gr += np.real(Dj.conj().T @ Dj)

    def basis(G, cut):
        g, U = np.linalg.eigh(G)
        if g.size == 0 or g[-1] <= 0:
            return U[:, :0]
        return U[:, g > cut * g[-1]][:, ::-1]

    top = max((float(np.linalg.norm(D)) for D in rows.values()), default=0.0)
    for cut in (1e-13, 1e-20, -1.0):  # the lowest rank that reproduces dA_j to 1e-10
        U, V = basis(Gl, cut), basis(Gr, cut)
        a, b = U.shape[1], V.shape[1]
        F = np.zeros((jj.size, a, b), complex)
        worst = 0.0
        for i, j in enumerate(jj):
            F[i] = U.T @ rows[j] @ V
            worst = max(worst, float(np.linalg.norm(rows[j] - U @ F[i] @ V.T)))
        if top == 0 or worst <= 1e-10 * top:
            break
    Lf = np.zeros((2 * n, a))
    Lf[n:] = U
    B = Psi_inv @ Lf
    Cr = V.T @ Psi
    # full physical state <-> z: y_full = blockdiag(E, E) S Psi z, S = blockdiag(L^-T, s L^-T)
    E = split.E
    nf = system.n
    EE = np.zeros((2 * nf, 2 * n))
    EE[:nf, :n] = E
    EE[nf:, n:] = E
    S = sla.block_diag(Li.T, s * Li.T)
    Mf = np.asarray(system.M, float)
    Ep = np.linalg.solve(E.T @ Mf @ E, E.T @ Mf)  # elastic coordinates of x
    EEp = sla.block_diag(Ep, Ep)
    Si = sla.block_diag(L.T, L.T / s)
    return _Modal(lam, np.array(diag), np.array(off), np.array(partner, int), Psi, Psi_inv,
                  B, Cr, jj, F, EE @ S @ Psi, Psi_inv @ Si @ EEp, (a, b))


def output_samples(outputs: Outputs, to_state: np.ndarray, Ps: int) -> np.ndarray:
    """``C(t_s) to_state`` at ``t_s = s T / Ps``: complex (Ps, p, N) (inverse FFT of the
    rows' harmonics, which must lie within the sampled band)."""
    ls = np.array(sorted(outputs.rows))
    if ls.size and np.abs(ls).max() >= Ps // 2:
        raise ValueError(f"outputs: harmonics up to {int(np.abs(ls).max())} of the period, "
                         f"beyond the {Ps} samples (raise samples)")
    grid = np.zeros((Ps, outputs.p, to_state.shape[1]), complex)
    for lv in ls:
        grid[int(lv) % Ps] += np.asarray(outputs.rows[int(lv)]) @ to_state
    return np.real(np.fft.ifft(grid, axis=0) * Ps)  # real outputs: C_-l = conj(C_l)


# ---------------------------------------------------------------------------- integration
def _run(md: _Modal, T: float, P: int, Q: int, Cz: np.ndarray, rtol: float, atol: float):
    """Sub-interval propagators in z integrated side by side; the output rows at the
    samples.  Returns (Phi_T (N, N), O (P, Q, p, N), starts (P, N, N), info)."""
    N = md.lam.size
    h = T / P
    w = 2 * np.pi / T
    tp = np.arange(P) * h
    # F(t_p + tau) = 2 Re sum_j F_j e^{i j w t_p} e^{i j w tau}
    a, b = md.rank
    Fj = md.F.reshape(md.jj.size, a * b)
    G = np.exp(1j * w * np.outer(tp, md.jj))[:, :, None] * Fj[None]  # (P, J, ab)
    G = np.ascontiguousarray(G.transpose(0, 2, 1))  # (P, ab, J)
    dg, of, pt = md.diag[None, :, None], md.off[None, :, None], md.partner
    B, Cr = md.B, md.Cr
    nfev = [0]

    def rhs(tau, y):
        nfev[0] += 1
        Z = y.reshape(P, N, N)
        out = dg * Z + of * Z[:, pt]
        if md.jj.size:
            e = np.exp(1j * w * md.jj * tau)
            Ft = 2 * np.real(G @ e).reshape(P, a, b)
            out = out + np.matmul(B, np.matmul(Ft, np.matmul(Cr, Z)))
        return out.ravel()

    p = Cz.shape[1]
    O = np.empty((P, Q, p, N))
    Czs = Cz.reshape(P, Q, p, N)
    taus = np.arange(Q) * (h / Q)
    O[:, 0] = Czs[:, 0]  # E_p(0) = I
    y0 = np.broadcast_to(np.eye(N), (P, N, N)).ravel().copy()
    solver = DOP853(rhs, 0.0, y0, h, rtol=rtol, atol=atol)
    q = 1
    steps = 0
    while solver.status == "running":
        solver.step()
        steps += 1
        if solver.status == "failed":
            break
        t_new = solver.t
        if q < Q and taus[q] <= t_new:
            dense = solver.dense_output()
            while q < Q and taus[q] <= t_new:
                Z = dense(taus[q]).reshape(P, N, N)
                O[:, q] = np.matmul(Czs[:, q], Z)
                q += 1
    info = {"steps": steps, "nfev": nfev[0], "intervals": P, "samples_per_interval": Q,
            "rtol": rtol, "atol": atol, "success": solver.status == "finished",
            "message": solver.message if hasattr(solver, "message") else ""}
    if solver.status != "finished":
        return None, None, None, info
    E = solver.y.reshape(P, N, N)
    starts = np.empty((P, N, N))
    Phi = np.eye(N)
    for k in range(P):
        starts[k] = Phi
        Phi = E[k] @ Phi
    return Phi, O, starts, info


def sampled_lines(Phi, samples, reference, period: float, y0, derivative):
    """Exponents and two-sided line amplitudes of the Floquet solutions from their sampled
    outputs (shared by the long-period routes).

    Parameters
    ----------
    Phi : ndarray, shape (N, N)
        Monodromy matrix over ``period`` in some coordinates ``z``.
    samples : ndarray, shape (Ps, p, N)
        ``C(t_s) Phi(t_s)`` at ``t_s = s T / Ps`` (outputs of the propagator, same ``z``).
    reference : complex ndarray, shape (N,)
        Eigenvalues the exponents are unfolded on and matched to, one-to-one (the
        time-averaged system's, rad/s).
    period : float
        ``T`` (s).
    y0 : ndarray, shape (N,)
        Initial state at ``t = 0`` in ``z``.
    derivative : int ndarray, shape (p,)
        Time derivatives of the sampled outputs (0 or more).

    Returns
    -------
    lam, mu : complex ndarray, shape (N,)
        In the order of ``reference`` (slot r: the mode matched to ``reference[r]``); NaN
        where the multiplier is below round-off of the largest (``1e2 eps ||Phi||``).
    status : object ndarray, shape (N,)
        ``"ok"`` or ``"underflow"``.
    amp : complex ndarray, shape (p, N, Ps)
        Two-sided amplitudes (coefficient of ``exp((lambda + i h w) t)``) at harmonics
        ``hs``.
    hs : int ndarray, shape (Ps,)
        Ascending.
    """
    N = Phi.shape[0]
    T = float(period)
    Ps, p, _ = samples.shape
    w = 2 * np.pi / T
    mu, V = np.linalg.eig(Phi)
    bad = np.abs(mu) < 1e2 * np.finfo(float).eps * np.linalg.norm(Phi, 2)
    good = ~bad
    with np.errstate(divide="ignore"):
        folded = np.log(mu) / T
    lam_all = np.full(N, np.nan + 1j * np.nan)
    slot = np.full(N, -1)
    if good.any():
        un = unfold_exponents(folded[good], reference, w)
        r, c = linear_sum_assignment(np.abs(un[:, None] - reference[None, :]))
        gi = np.flatnonzero(good)
        lam_all[gi[r]] = un[r]
        slot[gi[r]] = c
    free = [s for s in range(N) if s not in set(slot[slot >= 0].tolist())]
    for k in np.flatnonzero(slot < 0):  # undetermined: the unmatched mean eigenvalues
        slot[k] = free.pop(0)
    cvec = np.linalg.solve(V, y0)
    t = np.arange(Ps) * (T / Ps)
    SV = samples @ V  # sampled outputs of the Floquet solutions, (Ps, p, N)
    lam_d = np.where(good, lam_all, 0.0)
    per = SV * np.exp(-np.outer(t, lam_d))[:, None, :] * np.where(good, cvec, 0.0)[None, None]
    coef = np.fft.fft(per, axis=0) / Ps  # (Ps, p, N)
    hs = np.rint(np.fft.fftfreq(Ps) * Ps).astype(int)
    d = np.asarray(derivative, int)
    if np.any(d):
        fac = (lam_d[None, None, :] + 1j * w * hs[:, None, None]) ** d[None, :, None]
        coef = coef * fac
    o = np.argsort(hs)
    hs, coef = hs[o], coef[o]
    amp = np.full((p, N, Ps), np.nan + 0j)
    lam_s = np.full(N, np.nan + 1j * np.nan)
    mu_s = np.full(N, np.nan + 1j * np.nan)
    status = np.array(["underflow"] * N, dtype=object)
    for k in range(N):
        s = slot[k]
        if good[k]:
            amp[:, s, :] = coef[:, :, k].T
            lam_s[s] = lam_all[k]
            mu_s[s] = mu[k]
            status[s] = "ok"
    return lam_s, mu_s, status, amp, hs


def _lines(md: _Modal, T: float, Phi, O, starts, z0, outputs: Outputs, p0: int = 0):
    """:func:`sampled_lines` from the sub-interval runs: the state given at ``t0 = p0 h``
    goes back through the period's own propagator."""
    P, Q, p, N = O.shape
    Phi0 = Phi if p0 == starts.shape[0] else starts[p0]
    y = np.linalg.solve(Phi0, z0) if p0 else z0
    samples = np.einsum("pqin,pnm->pqim", O, starts).reshape(P * Q, p, N)
    return sampled_lines(Phi, samples, md.lam, T, y, outputs.derivative)


def transient_result(fine, comparisons, reference, outputs: Outputs, period: float, *,
                     tol: float, fmax_hz, scale, system: PeriodicSystem, split, y0,
                     between: str, integrated: bool = True, notes=(), info=None,
                     tic: float | None = None, tail_max: float = 1e-4
                     ) -> LongPeriodTransient:
    """The :class:`LongPeriodTransient` of a reported run and the runs it is checked
    against (shared by the long-period routes).

    Parameters
    ----------
    fine : tuple
        :func:`sampled_lines` of the reported run.
    comparisons : sequence of tuple or None
        :func:`sampled_lines` of the runs whose line amplitudes (of the same lines,
        refolds allowed, harmonics they do not hold skipped) give ``error_estimate``.
    reference : complex ndarray, shape (N,)
    outputs : floquet.modal.Outputs
        Names and units.
    period : float
    tol, fmax_hz, scale
        As :func:`long_period_transient`.
    system : PeriodicSystem
        The full system (mass matrix for the rigid drift).
    split : floquet.rigid.RigidSplit
    y0 : ndarray, shape (2n,)
        The full initial state.
    between : str
        What the estimate compares, for the message.
    integrated : bool
        Whether every run succeeded.
    notes : sequence of str
        More message parts.
    info : dict, optional
    tic : float, optional
        ``time.perf_counter()`` at the start.
    tail_max : float
        ``success`` needs ``tail`` at most this (inf: the aliasing is estimated otherwise,
        by a comparison run).
    """
    lam, mu, status, amp, hs = fine
    status = np.array(status, dtype=object)
    N = reference.size
    p = outputs.p
    w = 2 * np.pi / float(period)
    T = float(period)
    Ps = hs.size
    f = (lam.imag[:, None] + w * hs[None, :]) / (2 * np.pi)
    band = np.ones_like(f, dtype=bool) if fmax_hz is None else (np.abs(f) <= fmax_hz)
    err = np.full((p, N), np.nan)
    for run in comparisons:
        if run is None:
            continue
        lam_c, _, st_c, amp_c, hs_c = run
        for k in range(N):
            if status[k] != "ok" or st_c[k] != "ok":
                continue
            m = int(np.rint((lam[k] - lam_c[k]).imag / w))
            # the same lines after a refold: harmonic h here is h + m there
            idx = np.searchsorted(hs_c, hs + m)
            ok = (idx < hs_c.size) & band[k]
            ok[ok] &= hs_c[idx[ok]] == (hs + m)[ok]
            d = 2 * np.abs(amp[:, k, ok] - amp_c[:, k, idx[ok]]).max(axis=1, initial=0.0)
            err[:, k] = np.fmax(err[:, k], d)
    ok_modes = status == "ok"
    peak = np.where(band[None] & ok_modes[None, :, None], 2 * np.abs(np.nan_to_num(amp)), 0.0)
    sc = peak.max(axis=(1, 2))
    if scale is not None:
        sc = np.maximum(sc, np.broadcast_to(np.asarray(scale, float), (p,)))
    for k in range(N):
        if status[k] == "ok" and not np.all(err[:, k] <= tol * sc):
            status[k] = "inaccurate"
    keep = status == "ok"
    amp = np.where(keep[None, :, None], amp, np.nan)
    lam = np.where(keep, lam, np.nan)
    f = np.where(keep[:, None], f, np.nan)
    # aliasing indicator: energy of the reported lines on the upper half of the band
    hi = np.abs(hs) > Ps // 4
    e = np.abs(np.nan_to_num(amp)) ** 2
    tot = e.sum(axis=(1, 2))
    tail = float(np.sqrt((e[:, :, hi].sum(axis=(1, 2)) / np.maximum(tot, 1e-300)).max(
        initial=0.0)))
    o = order_exponents(reference)
    lam, mu, amp, f, err = lam[o], mu[o], amp[:, o], f[o], err[:, o]
    ref = reference[o]
    status = tuple(str(s) for s in status[o])
    n_full = system.n
    drift = np.zeros((2, split.R.shape[1] if split.count else 0))
    if split.count:
        Mf = np.asarray(system.M, float)
        drift = np.stack([split.R.T @ Mf @ y0[:n_full], split.R.T @ Mf @ y0[n_full:]])
    tl = TransientLines(outputs.names, outputs.units, lam, hs, amp, f, -lam.real, w, drift)
    n_under = status.count("underflow")
    n_inacc = status.count("inaccurate")
    det = N - n_under - n_inacc
    # modes left out as inaccurate missed the tolerance: not a success (those below
    # round-off are named and left out by design); nothing determined is no success
    success = bool(integrated and tail <= tail_max and n_inacc == 0 and det > 0)
    msgs = [f"{det} of {N} Floquet modes over the {T:.4g} s period determined "
            f"(error estimate <= {tol:g} of the strongest line between {between})"]
    if n_under:
        msgs.append(f"{n_under} multiplier(s) below round-off of the largest (strongly "
                    "damped modes): their lines left out")
    if n_inacc:
        msgs.append(f"{n_inacc} mode(s) whose lines differ by more than {tol:g} between "
                    "the runs: left out")
    msgs += list(notes)
    if tail > 1e-6:
        msgs.append(f"lines carry {tail:.1e} of their norm near the sampling limit "
                    f"({Ps} samples per period): aliasing")
    if split.note:
        msgs.append(split.note)
    wall = time.perf_counter() - tic if tic is not None else 0.0
    return LongPeriodTransient(tl, ref, status, err, sc, mu, Ps, tail, float(tol), success,
                               "; ".join(msgs), wall, dict(info or {}))


def long_period_transient(system: PeriodicSystem, y0, outputs: Outputs, *,
                          rtol: float = 1e-8, refine: float = 100.0, tol: float = 1e-6,
                          intervals: int = 64, samples: int | None = None,
                          fmax_hz: float | None = None, scale=None,
                          t0: float = 0.0) -> LongPeriodTransient:
    """Lines of the free response from ``y0`` over the period of ``system`` (see the
    module docstring).

    Parameters
    ----------
    system : PeriodicSystem
        Given by harmonics; M constant.  A rigid-body null space (free drive train) is
        split off (:func:`floquet.split_rigid_body`): its motion is a drift, no line.
    y0 : array_like, shape (2n,)
        State ``[x, v]`` of the free response at ``t0`` (the lines are those of the
        free response through it, amplitudes referred to ``t = 0``).
    outputs : floquet.modal.Outputs
        Rows on the state ``[x, x']`` (harmonics of this period) and derivatives.
    rtol : float
        Integration tolerance of the first run (modal coordinates of unit norm; atol
        ``rtol / 100``); the reported run uses ``rtol / refine``.
    refine : float
        Tolerance ratio of the second run (> 1).
    tol : float
        A mode is reported when its line amplitudes agree between the runs within ``tol``
        times ``scale`` (per output).
    intervals : int
        Sub-intervals integrated side by side.
    samples : int, optional
        Samples per period (rounded up to a multiple of ``intervals``); default enough for
        the mean frequencies plus twice the variation's bandwidth (as
        :func:`floquet.monodromy`'s batched route samples for its centroids).
    fmax_hz : float, optional
        Only lines with ``|f| <= fmax_hz`` enter the error estimate and ``scale``.
    t0 : float
        Time of ``y0``, a multiple of ``period / intervals`` in ``[0, period]`` (default
        0).  A state known where the coefficients are smooth (away from a stiffness step)
        is given there: ``c = V^-1 Phi(t0)^-1 y0``.
    scale : array_like, shape (p,), optional
        ``tol`` is relative, per output, to the larger of this amplitude (e.g. the
        strongest forced line) and the strongest determined free line of the band.

    Returns
    -------
    LongPeriodTransient
    """
    tic = time.perf_counter()
    if not isinstance(system, PeriodicSystem):
        raise TypeError("system: expected a PeriodicSystem")
    if system.is_piecewise or system.K_function is not None or system.C_function is not None:
        raise ValueError("system: long_period_transient needs a system given by its "
                         "harmonics")
    if not isinstance(outputs, Outputs):
        raise TypeError("outputs: expected a floquet.modal.Outputs")
    n = system.n
    if outputs.state_size != 2 * n:
        raise ShapeError("outputs", f"rows act on a state of size {outputs.state_size}, the "
                         f"system's is {2 * n}")
    y0 = np.asarray(y0, float)
    if y0.shape != (2 * n,) or not np.all(np.isfinite(y0)):
        raise ShapeError("y0", f"expected a finite vector of shape ({2 * n},), got "
                         f"{y0.shape}")
    if not refine > 1:
        raise ValueError(f"refine: expected a ratio > 1, got {refine!r}")
    split = split_rigid_body(system)
    md = _modal_setup(system, split)
    T = system.period
    w = system.omega
    P = int(intervals)
    if P < 1:
        raise ValueError(f"intervals: expected an integer >= 1, got {intervals!r}")
    J = int(md.jj.max()) if md.jj.size else 0
    L_out = int(max((abs(int(v)) for v in outputs.rows), default=0))
    if samples is None:
        kmax = np.abs(md.lam.imag).max(initial=0.0) / w + 2 * J + L_out + 4
        samples = int(np.ceil(4 * kmax))
    p0 = int(round(float(t0) / (T / P)))
    if not (0 <= p0 <= P and abs(float(t0) - p0 * T / P) <= 1e-9 * T):
        raise ValueError(f"t0 = {t0!r}: expected a multiple of period / intervals = "
                         f"{T / P:.6g} s in [0, {T:.6g}]")
    Q = max(2, int(np.ceil(int(samples) / P)))
    Ps = P * Q
    Cz = output_samples(outputs, md.to_state, Ps)
    z0 = md.from_state @ y0
    runs = []
    infos = []
    for rt in (rtol, rtol / refine):
        Phi, O, starts, info = _run(md, T, P, Q, Cz, rt, rt / 100)
        infos.append(info)
        if Phi is None:
            runs.append(None)
            continue
        runs.append(_lines(md, T, Phi, O, starts, z0, outputs, p0))
        del O, starts
    N = md.lam.size
    p = outputs.p
    hs = np.arange(-(Ps // 2), Ps - Ps // 2)
    if runs[1] is None:
        nan = np.full(N, np.nan + 1j * np.nan)
        tl = TransientLines(outputs.names, outputs.units, nan, hs,
                            np.full((p, N, Ps), np.nan + 0j), np.full((N, Ps), np.nan),
                            np.full(N, np.nan), w)
        return LongPeriodTransient(tl, md.lam, ("underflow",) * N, np.full((p, N), np.nan),
                                   np.full(p, np.nan), nan, Ps, np.nan, tol, False,
                                   f"integration failed: {infos[1].get('message', '')}",
                                   time.perf_counter() - tic, {"runs": infos})
    notes = []
    integrated = all(i.get("success", False) for i in infos)
    if not integrated:
        notes.append("the integration of a run failed: "
                     + "; ".join(str(i.get("message", "")) for i in infos))
    info = {"runs": infos, "rank": md.rank, "variation_harmonics": int(J),
            "state_size": int(N), "rigid_body": int(split.count)}
    return transient_result(runs[1], [runs[0]], md.lam, outputs, T, tol=tol,
                            fmax_hz=fmax_hz, scale=scale, system=system, split=split, y0=y0,
                            between=f"rtol {rtol:g} and {rtol / refine:g}",
                            integrated=integrated, notes=notes, info=info, tic=tic)
