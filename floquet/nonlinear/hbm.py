"""Harmonic balance with alternating frequency-time evaluation (AFT), condensed on the
nonlinear coordinates.

Unknowns: the real Fourier coefficients of ``u = W x`` (n_g coordinates) in the harmonics
``k = 0..H`` of ``nu = omega / m`` (period ``m`` times the excitation period; ``m > 1`` for
sub-harmonics).  Per harmonic the linear part is exact:
``X_k = D_k^-1 (s F_k - W^T G_k)``, ``D_k = K_l - (k nu)^2 M + i k nu C_l``, so

    R(U) = U - s P(omega) + H(omega) G(U) = 0,   P_k = W D_k^-1 F_k,   H_k = W D_k^-1 W^T,

with ``G`` the coefficients of the nonlinear remainder (:mod:`floquet.nonlinear.system`)
evaluated on ``N`` time samples (AFT).  The Jacobian ``I + H dG/dU`` is analytic:
``dG/dU = F diag(dg/du) E + nu F diag(dg/du') E'`` with the sample/coefficient maps E, F.
Its size is ``n_g (2H + 1)``, independent of the number of structural DOFs.

Damping-force jumps (the backlash law's ``f(u')`` switches with the contact) add point terms
``nu dc sgn(u_theta)`` at the contact switches to the Jacobian used for stability
(:meth:`HarmonicBalance.jacobian` with ``switch_terms=True``); Newton uses the sampled
Jacobian, consistent with the sampled residual.

Truncation control: after a solve the harmonics ``H+1..2H`` of the response are estimated
from the nonlinear force (one fixed-point step in the higher harmonics); their RMS relative
to the RMS of the fluctuating response is the ``truncation_error`` indicator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from floquet.nonlinear.system import NonlinearSystem
from floquet.resultstyle import ResultFields

__all__ = ["HarmonicBalance", "HBMSolution", "harmonic_balance"]


def _pos_fraction(x0, x1):
    """Fraction of a linear segment from x0 to x1 where it is positive (arrays)."""
    both = (x0 > 0) & (x1 > 0)
    mixed = (x0 > 0) != (x1 > 0)
    den = np.abs(x0) + np.abs(x1)
    frac = np.where(mixed, np.where(x0 > 0, x0, x1) / np.where(den > 0, den, 1.0), 0.0)
    return np.where(both, 1.0, frac)


def _modal_form(system: NonlinearSystem):
    """``(lam, WL, RW, Lt, Rt)`` of the first-order modal form of the linear part, or None.

    With ``A = [[0, I], [-M^-1 K_l, -M^-1 C_l]] = V diag(lam) V^-1``, the dynamic
    flexibility is ``(K_l - w^2 M + i w C_l)^-1 = Lt diag(1 / (i w - lam)) Rt`` with
    ``Lt = V[:n]`` and ``Rt = V^-1[:, n:] M^-1``: receptances at any frequency (and their
    frequency derivatives) without a solve.  Used only if the eigenvectors are well
    conditioned and the form reproduces direct solves at two frequencies to 1e-10 (else
    None: the solvers then solve ``D_k`` directly).  Cached on the system."""
    if "modal" in system._cache:
        return system._cache["modal"]
    out = None
    try:
        n = system.n
        Kl, Cl, M = system.K_lin, system.C_lin, system.M
        Minv = np.linalg.inv(M)
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        A[n:, :n] = -Minv @ Kl
        A[n:, n:] = -Minv @ Cl
        lam, V = np.linalg.eig(A)
        if np.all(np.isfinite(lam)) and np.linalg.cond(V) < 1e8 and np.min(np.abs(lam)) > 0:
            Vi = np.linalg.inv(V)
            Lt, Rt = V[:n], Vi[:, n:] @ Minv
            ok = True
            for w in (0.0, 0.5 * float(np.max(np.abs(lam.imag)))):
                D = Kl - w * w * M + 1j * w * Cl
                ref = np.linalg.inv(D)
                got = (Lt / (1j * w - lam)) @ Rt
                ok &= np.abs(got - ref).max() <= 1e-10 * np.abs(ref).max()
            if ok:
                W = system.W
                out = (lam, W @ Lt, Rt @ W.T, Lt, Rt)
    except np.linalg.LinAlgError:
        out = None
    system._cache["modal"] = out
    return out


def _default_samples(H: int) -> int:
    return max(256, 2 ** math.ceil(math.log2(16 * (2 * H + 1))))


class HarmonicBalance:
    """AFT harmonic-balance engine for one system, period multiple and truncation.

    Parameters
    ----------
    system : NonlinearSystem
    harmonics : int
        ``H`` >= 1.
    period_multiple : int
        ``m`` >= 1: the orbit period is ``m 2 pi / omega``.
    n_samples : int, optional
        AFT time samples per orbit period (default ``max(256, 2^ceil(log2(16 (2H+1))))``;
        at least ``4H + 2`` for the truncation indicator).
    """

    def __init__(self, system: NonlinearSystem, harmonics: int, period_multiple: int = 1,
                 n_samples: int | None = None):
        if isinstance(harmonics, bool) or not isinstance(harmonics, int | np.integer) \
                or harmonics < 1:
            raise ValueError(f"harmonics = {harmonics!r}: expected an integer >= 1")
        if isinstance(period_multiple, bool) or not isinstance(period_multiple, int | np.integer) \
                or period_multiple < 1:
            raise ValueError(f"period_multiple = {period_multiple!r}: expected an integer >= 1")
        H = int(harmonics)
        N = _default_samples(H) if n_samples is None else int(n_samples)
        if N < 4 * H + 2:
            raise ValueError(f"n_samples = {N}: expected >= 4 H + 2 = {4 * H + 2}")
        self.system, self.H, self.m, self.N = system, H, int(period_multiple), N
        self.S = 2 * H + 1
        self.ng = system.n_laws
        th = 2 * np.pi * np.arange(N) / N
        self.theta = th
        self.tau = self.m * th
        self.E, self.Ed = self.basis(th)
        k = np.arange(1, H + 1)
        F = np.empty((self.S, N))
        F[0] = 1.0 / N
        F[1::2] = np.cos(np.outer(k, th)) / N
        F[2::2] = -np.sin(np.outer(k, th)) / N
        self.F = F
        Fs = system.force_samples(self.tau)  # (N, n)
        self.force_hat = np.fft.rfft(Fs, axis=0) / N  # complex (N//2+1, n), harmonics of nu
        self._rec = {}
        self._Kl, self._Cl = system.K_lin, system.C_lin
        # symmetric structure: W D^-1 = (D^-1 W^T)^T, so d/domega of the receptances needs
        # no further solves (else dR/domega by central differences)
        self._symmetric = all(
            np.abs(A - A.T).max() <= 1e-10 * max(np.abs(A).max(), 1e-300)
            for A in (system.M, self._Cl, self._Kl))
        self._modal = _modal_form(system)
        if self._modal is not None:
            nf = min(self.force_hat.shape[0], 2 * H + 1)
            self._RF = self.force_hat[:nf] @ self._modal[4].T  # (nf, 2n) modal forces
        # time-varying stiffness of each law on the fixed phases (evaluated once)
        self._k_samples = [law.stiffness_at(self.tau) if hasattr(law, "stiffness_at")
                           else None for law in system.laws]

    # ------------------------------------------------------------------ bases
    def basis(self, theta):
        """Sample matrices E (coefficients -> values) and E' (-> d/dtheta): (len, S)."""
        th = np.atleast_1d(np.asarray(theta, float))
        k = np.arange(1, self.H + 1)
        c, s = np.cos(np.outer(th, k)), np.sin(np.outer(th, k))
        E = np.empty((th.size, self.S))
        Ed = np.empty((th.size, self.S))
        E[:, 0], Ed[:, 0] = 1.0, 0.0
        E[:, 1::2], E[:, 2::2] = 2 * c, -2 * s
        Ed[:, 1::2], Ed[:, 2::2] = -2 * k * s, -2 * k * c
        return E, Ed

    def to_complex(self, U):
        """(S, n_g) real coefficients -> (H + 1, n_g) complex ``c_k``."""
        U = np.asarray(U).reshape(self.S, -1)
        c = np.empty((self.H + 1, U.shape[1]), complex)
        c[0] = U[0]
        c[1:] = U[1::2] + 1j * U[2::2]
        return c

    def from_complex(self, c):
        c = np.asarray(c)
        U = np.empty((self.S, c.shape[1]))
        U[0] = c[0].real
        U[1::2], U[2::2] = c[1:self.H + 1].real, c[1:self.H + 1].imag
        return U

    # ------------------------------------------------------------------ linear part
    def _modal_q(self, omega: float, ks):
        """``1 / (i k nu - lam)`` (len(ks), 2n)."""
        lam = self._modal[0]
        return 1.0 / (1j * (omega / self.m) * np.asarray(ks)[:, None] - lam[None, :])

    def _modal_forces(self, ks):
        """``Rt F_k`` (len(ks), 2n) (zero beyond the forcing's harmonics)."""
        ks = np.asarray(ks)
        out = np.zeros((ks.size, self._RF.shape[1]), complex)
        inside = ks < self._RF.shape[0]
        out[inside] = self._RF[ks[inside]]
        return out

    def _dynamic_solves(self, omega: float, kmax: int):
        if self._modal is not None:
            _, _, RW, Lt, _ = self._modal
            ks = np.arange(kmax + 1)
            LQ = Lt[None] * self._modal_q(omega, ks)[:, None, :]  # (K, n, 2n)
            Z = LQ @ RW
            Y = (LQ @ self._modal_forces(ks)[:, :, None])[:, :, 0]
            return Z, Y
        sysm = self.system
        nu = omega / self.m
        Kl, Cl, M, W = self._Kl, self._Cl, sysm.M, sysm.W
        w = nu * np.arange(kmax + 1)
        D = Kl[None] - (w * w)[:, None, None] * M[None] + 1j * w[:, None, None] * Cl[None]
        nf = self.force_hat.shape[0]
        Fk = np.zeros((kmax + 1, sysm.n), complex)
        Fk[:min(nf, kmax + 1)] = self.force_hat[:kmax + 1]
        rhs = np.concatenate([np.broadcast_to(W.T, (kmax + 1,) + W.T.shape),
                              Fk[:, :, None]], axis=2)
        sol = np.linalg.solve(D, rhs)
        Z, Y = sol[:, :, :self.ng], sol[:, :, self.ng]
        return Z, Y

    def receptance(self, omega: float):
        """``(Hk, Pk, Z, Y)``: Hk (H+1, n_g, n_g), Pk (H+1, n_g) and the full-state
        solutions Z = D^-1 W^T, Y = D^-1 F, for k = 0..H at ``omega``."""
        key = float(omega)
        if key not in self._rec:
            if len(self._rec) > 8:
                self._rec.clear()
            Z, Y = self._dynamic_solves(key, self.H)
            W = self.system.W
            Hk = np.einsum("gn,knh->kgh", W, Z)
            Pk = Y @ W.T
            self._rec[key] = (Hk, Pk, Z, Y)
        return self._rec[key]

    def receptance_derivative(self, omega: float):
        """``(dHk/domega, dPk/domega)``, analytic: by the modal form, or (symmetric
        structures) ``dH_k = -Z_k^T D_k' Z_k``, ``dP_k = -Z_k^T D_k' Y_k`` with
        ``D_k' = (k / m) (-2 k nu M + i C_l)``."""
        key = ("d", float(omega))
        if key not in self._rec and self._modal is not None:
            _, WL, RW, _, _ = self._modal
            ks = np.arange(self.H + 1)
            q = self._modal_q(omega, ks)
            dq = -1j * (ks / self.m)[:, None] * q * q
            dH = (WL[None] * dq[:, None, :]) @ RW
            dP = np.einsum("gj,kj->kg", WL, dq * self._modal_forces(ks))
            self._rec[key] = (dH, dP)
        if key not in self._rec:
            _, _, Z, Y = self.receptance(omega)
            M, Cl = self.system.M, self._Cl
            k = np.arange(self.H + 1)
            nu = omega / self.m
            fa = (k / self.m)[:, None, None]
            ZY = np.concatenate([Z, Y[:, :, None]], axis=2)  # (H+1, n, n_g + 1)
            DZY = fa * (-2 * nu * k[:, None, None] * (M @ ZY) + 1j * (Cl @ ZY))
            out = -(Z.transpose(0, 2, 1) @ DZY)  # (H+1, n_g, n_g + 1)
            dH, dP = out[:, :, :self.ng], out[:, :, self.ng]
            self._rec[key] = (dH, dP)
        return self._rec[key]

    def _real_H(self, Hk):
        ng, S = self.ng, self.S
        R = np.zeros((S, ng, S, ng))
        R[0, :, 0, :] = Hk[0].real
        a = np.arange(1, S, 2)  # Re c_k, k = 1..H (Im c_k: a + 1)
        Hr, Hi = Hk[1:].real, Hk[1:].imag  # (H, ng, ng)
        R[a, :, a, :], R[a, :, a + 1, :] = Hr, -Hi
        R[a + 1, :, a, :], R[a + 1, :, a + 1, :] = Hi, Hr
        return R.reshape(S * ng, S * ng)

    def _apply_H(self, Hk, G):
        """H(omega) G for G (S, n_g) real coefficients."""
        c = self.to_complex(G)
        out = np.einsum("kgh,kh->kg", Hk, c)
        return self.from_complex(out)

    # ------------------------------------------------------------------ nonlinear part
    def samples(self, U, omega):
        Ug = np.asarray(U).reshape(self.S, self.ng)
        nu = omega / self.m
        return self.E @ Ug, nu * (self.Ed @ Ug)

    def force_samples(self, U, omega: float):
        """Nonlinear remainder and its derivatives on the samples, each (N, n_g).

        The damping-force jump at a contact switch is cell-averaged: on the sample whose
        cell (half a spacing either side, u linear in between) contains a switch, the
        contact indicator is the covered fraction of the cell instead of its value at the
        sample, so that the sampled residual is continuous in U (point sampling would make
        it jump by ~ c u' / N each time a switch passes a sample).
        """
        g, a, b, _, _ = self._force_terms(U, omega)
        return g, a, b

    def _force_terms(self, U, omega: float):
        """``(g, a, b, b_eff, du)`` on the samples; ``b_eff = dg/du'`` of the sampled
        (cell-averaged) remainder."""
        u, du = self.samples(U, omega)
        g, a, b = self.system.nonlinear_force(self.tau, u, du, stiffness=self._k_samples)
        beff = b
        for i, law in enumerate(self.system.laws):
            pts = tuple(getattr(law, "switch_points", ()))
            for p, sp in enumerate(pts):
                dj = law.velocity_jump(p)
                if dj == 0:
                    continue
                d = u[:, i] - sp
                pos = d > 0
                # only the samples next to a sign change have a cell average != (d > 0)
                ch = np.empty(self.N, bool)  # ch[j]: sign change between samples j-1, j
                ch[0] = pos[0] != pos[-1]
                np.not_equal(pos[1:], pos[:-1], out=ch[1:])
                near = ch.copy()
                near[:-1] |= ch[1:]
                near[-1] |= ch[0]
                j = np.flatnonzero(near)
                if not j.size:
                    continue
                dj_ = d[j]
                dl = 0.5 * (d[j - 1] + dj_)
                dr = 0.5 * (d[(j + 1) % self.N] + dj_)
                avg = 0.5 * (_pos_fraction(dl, dj_) + _pos_fraction(dj_, dr))
                corr = dj * (avg - pos[j])
                g[j, i] += corr * du[j, i]
                if beff is b:
                    beff = b.copy()
                beff[j, i] += corr
        return g, a, b, beff, du

    def residual(self, U, omega: float, scale: float = 1.0):
        """R (S n_g,) in the units of u."""
        Hk, Pk, _, _ = self.receptance(omega)
        g, _, _ = self.force_samples(U, omega)
        G = self.F @ g
        P = self.from_complex(Pk)
        R = np.asarray(U).reshape(self.S, self.ng) - scale * P + self._apply_H(Hk, G)
        return R.reshape(-1)

    def evaluate(self, U, omega: float, scale: float = 1.0, jacobian: bool = True):
        """``(R, dR/dU, dR/domega)`` from one evaluation of the nonlinear force on the
        samples (the Jacobian with the switch point terms; None for both without
        ``jacobian``).  dR/domega is analytic for a symmetric structure (else central
        differences, :meth:`d_omega`)."""
        Hk, Pk, _, _ = self.receptance(omega)
        g, a, b, beff, du = self._force_terms(U, omega)
        G = self.F @ g
        Ug = np.asarray(U).reshape(self.S, self.ng)
        R = (Ug - scale * self.from_complex(Pk) + self._apply_H(Hk, G)).reshape(-1)
        if not jacobian:
            return R, None, None
        Gam = self._gamma(U, omega, a, b, True)
        JU = np.eye(self.S * self.ng) + self._real_H(Hk) @ Gam
        if self._symmetric or self._modal is not None:
            dH, dP = self.receptance_derivative(omega)
            dG = self.F @ (beff * du) / omega
            Jw = (-scale * self.from_complex(dP) + self._apply_H(dH, G)
                  + self._apply_H(Hk, dG)).reshape(-1)
        else:
            Jw = self.d_omega(U, omega, scale)
        return R, JU, Jw

    def force_jacobian(self, U, omega: float, switch_terms: bool = False):
        """dG/dU (S n_g, S n_g) real, optionally with the damping-jump point terms."""
        u, du = self.samples(U, omega)
        _, a, b = self.system.nonlinear_force(self.tau, u, du, stiffness=self._k_samples)
        return self._gamma(U, omega, a, b, switch_terms)

    def _gamma(self, U, omega, a, b, switch_terms):
        nu = omega / self.m
        S, ng = self.S, self.ng
        Gam = np.zeros((S, ng, S, ng))
        # F diag(a) E + nu F diag(b) E' from the harmonics of a and b (exact: the sample
        # sums of e^{i q theta} are those of the DFT for |q| <= 2H < N)
        ahat = np.fft.rfft(a, axis=0)[:2 * self.H + 1] / self.N
        bhat = np.fft.rfft(b, axis=0)[:2 * self.H + 1] / self.N
        for i in range(ng):
            Gi = self._product_matrix(ahat[:, i], bhat[:, i], nu)
            imp = self.switch_impulses(U, omega, i) if switch_terms else []
            if imp:
                th, amp = np.array(imp).T
                e, _ = self.basis(th)
                fr = e.copy()
                fr[:, 1:] *= 0.5  # (1/2 pi) [1, cos k th, -sin k th] from E's factor 2
                Gi = Gi + (fr.T * (amp / (2 * np.pi))) @ e
            Gam[:, i, :, i] = Gi
        return Gam.reshape(S * ng, S * ng)

    def _product_matrix(self, ahat, bhat, nu: float):
        """(S, S) real: the coefficients of ``a(theta) u + nu b(theta) du/dtheta`` from those
        of ``u`` (the layout of :meth:`basis`), given the harmonics ``ahat``, ``bhat``
        (2H + 1,) complex (q = 0..2H) of ``a`` and ``b``: the same matrix as
        ``F diag(a) E + nu F diag(b) E'`` on the samples, without the (S, N) products."""
        H = self.H
        key = ("product_index", H)
        if key not in self._rec:
            j = np.arange(H + 1)[:, None]
            l = np.arange(1, H + 1)[None, :]
            self._rec[key] = (j, l, np.abs(j - l), j - l < 0, j + l)
        j, l, dmi, neg, dpl = self._rec[key]

        def at(c, q, qneg):
            # c_q for q = j - l (negative: conj c_-q) and j + l (<= 2H)
            return np.where(qneg, np.conj(c[q]), c[q])

        am, ap = at(ahat, dmi, neg), ahat[dpl]
        bm, bp = at(bhat, dmi, neg), bhat[dpl]
        out = np.empty((H + 1, S := 2 * H + 1), complex)
        out[:, 0] = ahat[j[:, 0]]
        out[:, 1::2] = am + ap + (1j * nu) * l * (bm - bp)
        out[:, 2::2] = 1j * (am - ap) - nu * l * (bm + bp)
        G = np.empty((S, S))
        G[0] = out[0].real
        G[1::2], G[2::2] = out[1:].real, out[1:].imag
        return G

    def jacobian(self, U, omega: float, switch_terms: bool = False):
        """dR/dU = I + H(omega) dG/dU."""
        Hk = self.receptance(omega)[0]
        Gam = self.force_jacobian(U, omega, switch_terms)
        return np.eye(self.S * self.ng) + self._real_H(Hk) @ Gam

    def d_omega(self, U, omega: float, scale: float = 1.0, rel: float = 1e-6):
        """dR/domega by a central difference (the check of, and the fallback for, the
        analytic derivative of :meth:`evaluate`)."""
        h = rel * omega
        return (self.residual(U, omega + h, scale) - self.residual(U, omega - h, scale)) / (2 * h)

    def d_scale(self, U, omega: float):
        return -self.from_complex(self.receptance(omega)[1]).reshape(-1)

    # ------------------------------------------------------------------ switches
    def switch_impulses(self, U, omega: float, i: int):
        """Contact switches of element i: list of (theta_c, nu * jump * sgn(u_theta))."""
        law = self.system.laws[i]
        pts = tuple(getattr(law, "switch_points", ()))
        if not pts:
            return []
        Ug = np.asarray(U).reshape(self.S, self.ng)[:, i]
        u = self.E @ Ug
        nu = omega / self.m
        out = []
        for p, sp in enumerate(pts):
            dj = law.velocity_jump(p)
            if dj == 0:
                continue
            th = np.asarray(self.crossings(Ug, sp, u))
            if th.size:
                slope = self.basis(th)[1] @ Ug
                out += [(float(a), nu * dj * float(np.sign(b))) for a, b in zip(th, slope,
                                                                                 strict=True)]
        return out

    def crossings(self, Ug, level: float, u=None):
        """Phases theta in [0, 2 pi) where the Fourier series ``E Ug`` crosses ``level``
        (linear interpolation between samples, then three Newton steps on the series, all
        crossings at once)."""
        if u is None:
            u = self.E @ Ug
        d = u - level
        d1 = np.empty_like(d)  # d shifted by one sample (np.roll(d, -1), without its cost)
        d1[:-1], d1[-1] = d[1:], d[0]
        sg = np.sign(d)
        sg1 = np.empty_like(sg)
        sg1[:-1], sg1[-1] = sg[1:], sg[0]
        idx = np.flatnonzero((sg != sg1) & (d != d1))
        if not idx.size:
            return []
        th = self.theta[idx] + (2 * np.pi / self.N) * d[idx] / (d[idx] - d1[idx])
        for _ in range(3):  # Newton on the series
            e, ed = self.basis(th)
            f, fp = e @ Ug - level, ed @ Ug
            th = th - np.where(fp != 0, f / np.where(fp != 0, fp, 1.0), 0.0)
        return list(np.mod(th, 2 * np.pi))

    # ------------------------------------------------------------------ truncation
    def truncation_error(self, U, omega: float, scale: float = 1.0) -> float:
        """RMS of the estimated harmonics H+1..2H of u over the RMS of its fluctuation."""
        g, _, _ = self.force_samples(U, omega)
        ghat = np.fft.rfft(g, axis=0) / self.N  # (N//2+1, n_g)
        kmax = min(2 * self.H, self.N // 2 - 1)
        sysm = self.system
        nu = omega / self.m
        Kl, Cl, M, W = sysm.K_lin, sysm.C_lin, sysm.M, sysm.W
        nf = self.force_hat.shape[0]
        ks = np.arange(self.H + 1, kmax + 1)
        tail = 0.0
        if ks.size and self._modal is not None:
            _, WL, _, _, Rt = self._modal
            rhs = scale * self._modal_forces(ks) - (ghat[ks] @ W) @ Rt.T
            uk = (self._modal_q(omega, ks) * rhs) @ WL.T
            tail = 2 * float(np.sum(np.abs(uk) ** 2))
        elif ks.size:
            w = ks * nu
            D = Kl[None] - (w * w)[:, None, None] * M[None] + 1j * w[:, None, None] * Cl[None]
            Fk = np.zeros((ks.size, sysm.n), complex)
            inside = ks < nf
            Fk[inside] = self.force_hat[ks[inside]]
            rhs = scale * Fk - ghat[ks] @ W
            uk = np.linalg.solve(D, rhs[:, :, None])[:, :, 0] @ W.T
            tail = 2 * float(np.sum(np.abs(uk) ** 2))
        Ug = np.asarray(U).reshape(self.S, self.ng)
        ac = 2 * float(np.sum(Ug[1:] ** 2)) / 1.0  # sum over k of 2|c_k|^2 = sum (Re^2+Im^2)*2
        ac = max(ac, 1e-300)
        return math.sqrt(tail / ac)

    # ------------------------------------------------------------------ Newton
    def newton(self, U0, omega: float, scale: float = 1.0, tol: float = 1e-10,
               max_iter: int = 40, length: float | None = None):
        """Damped Newton at fixed parameters: returns (U, converged, iterations, |R|/L)."""
        U = np.array(U0, float).reshape(-1)
        L = self.length_scale(omega, scale) if length is None else length
        R = self.residual(U, omega, scale)
        r = np.linalg.norm(R, np.inf) / L
        for it in range(1, max_iter + 1):
            J = self.jacobian(U, omega, switch_terms=True)
            dU = np.linalg.solve(J, -R)
            step = 1.0
            while True:
                Un = U + step * dU
                Rn = self.residual(Un, omega, scale)
                rn = np.linalg.norm(Rn, np.inf) / L
                if rn < r or step < 1e-3:
                    break
                step *= 0.5
            U, R, r = Un, Rn, rn
            # converged: the residual below tol and the step small, or the residual at
            # round-off (a near-singular Jacobian, e.g. close to a fold, leaves a step of
            # round-off times its condition number)
            if r < tol and (np.linalg.norm(step * dU, np.inf) / L < 1e3 * tol or r < 1e-5 * tol):
                return U, True, it, r
        return U, False, max_iter, r

    def length_scale(self, omega: float, scale: float = 1.0) -> float:
        """A length for the tolerances (m): the switch points or the linear response."""
        P = np.abs(self.receptance(omega)[1]).max() * max(abs(scale), 1e-300)
        pts = [abs(p) for law in self.system.laws for p in getattr(law, "switch_points", ())]
        return float(max([P] + pts + [1e-300]))

    def initial_guess(self, omega: float, scale: float = 1.0):
        """The linear (in-contact, mean-stiffness) response, shifted by each law's contact
        offset (the dead zone) where it has one."""
        U = scale * self.from_complex(self.receptance(omega)[1])
        for i, law in enumerate(self.system.laws):
            off = getattr(law, "contact_offset", None)
            if off is not None:
                U[0, i] += off(U[0, i])
        return U.reshape(-1)

    def embed(self, U, harmonics: int, period_multiple: int):
        """Coefficients of another truncation / period multiple in this one's layout."""
        other = np.asarray(U).reshape(2 * harmonics + 1, self.ng)
        c = np.zeros((self.H + 1, self.ng), complex)
        co = np.empty((harmonics + 1, self.ng), complex)
        co[0] = other[0]
        co[1:] = other[1::2] + 1j * other[2::2]
        if self.m % period_multiple:
            raise ValueError(f"period_multiple = {period_multiple}: cannot embed in m = {self.m}")
        r = self.m // period_multiple
        for k in range(harmonics + 1):
            if k * r <= self.H:
                c[k * r] = co[k]
        return self.from_complex(c).reshape(-1)

    def solution(self, U, omega, scale, converged, iterations, residual, message="",
                 with_truncation=True) -> HBMSolution:
        _, _, Z, Y = self.receptance(omega)
        G = self.F @ self.force_samples(U, omega)[0]
        Gc = self.to_complex(G)
        X = scale * Y - np.einsum("knh,kh->kn", Z, Gc)
        trunc = self.truncation_error(U, omega, scale) if with_truncation else float("nan")
        return HBMSolution(
            omega=float(omega), force_scale=float(scale), period_multiple=self.m,
            harmonics=self.H, n_samples=self.N, coefficients=np.asarray(U).reshape(self.S, self.ng),
            state_harmonics=X, success=bool(converged), iterations=int(iterations),
            residual=float(residual), truncation_error=trunc,
            smoothing=self.system.smoothing, laws=self.system.laws,
            message=message or ("converged" if converged else "Newton did not converge"),
        )


@dataclass(frozen=True, eq=False, repr=False)
class HBMSolution(ResultFields):
    """A periodic orbit from harmonic balance.

    Attributes
    ----------
    omega : float
        Excitation fundamental (rad/s); the orbit period is ``period_multiple 2 pi / omega``.
    coefficients : (2H + 1, n_g) array
        Real Fourier coefficients of ``u``: ``u = c_0 + sum_k 2 (Re c_k cos k theta -
        Im c_k sin k theta)`` with rows ``[c_0, Re c_1, Im c_1, ...]``, ``theta = nu t``.
    state_harmonics : (H + 1, n) complex array
        ``x = sum_{|k| <= H} X_k exp(i k theta)`` (``X_-k = conj X_k``).
    truncation_error : float
        Estimated RMS of the neglected harmonics over the RMS of the fluctuation of u.
    smoothing : tuple of float
        Dead-zone smoothing of each law (0: exact law).
    """

    omega: float
    force_scale: float
    period_multiple: int
    harmonics: int
    n_samples: int
    coefficients: np.ndarray
    state_harmonics: np.ndarray
    success: bool
    iterations: int
    residual: float
    truncation_error: float
    smoothing: tuple
    laws: tuple = field(repr=False)
    message: str = ""

    UNITS = {"omega": "rad/s", "force_scale": "-", "period_multiple": "-", "harmonics": "-",
             "coefficients": "m", "residual": "-", "truncation_error": "-"}
    DESCRIPTIONS = {"coefficients": "real Fourier coefficients of the element deflections u",
                    "state_harmonics": "complex harmonics X_k of the coordinates x"}

    def _summary(self) -> str:
        return (f"omega={self.omega:.4g} rad/s, force_scale={self.force_scale:.4g}, "
                f"H={self.harmonics}, period x{self.period_multiple}, "
                f"rms={np.max(self.rms, initial=0.0):.4g} m, "
                f"truncation_error={self.truncation_error:.3g}, iterations={self.iterations}")

    @property
    def period(self) -> float:
        return 2 * np.pi * self.period_multiple / self.omega

    def _series(self, c, theta, d=0):
        k = np.arange(1, c.shape[0])
        th = np.atleast_1d(np.asarray(theta, float))
        e = np.exp(1j * np.outer(th, k))
        if d == 0:
            return c[0].real + 2 * (e @ c[1:]).real
        return 2 * ((1j * k)[None, :] ** d * e @ c[1:]).real

    def _ccoef(self):
        U = self.coefficients
        c = np.empty((self.harmonics + 1, U.shape[1]), complex)
        c[0], c[1:] = U[0], U[1::2] + 1j * U[2::2]
        return c

    def u(self, t):
        """u(t) (len(t), n_g), m."""
        nu = self.omega / self.period_multiple
        return self._series(self._ccoef(), nu * np.asarray(t, float))

    def du(self, t):
        nu = self.omega / self.period_multiple
        return nu * self._series(self._ccoef(), nu * np.asarray(t, float), 1)

    def x(self, t):
        nu = self.omega / self.period_multiple
        return self._series(self.state_harmonics, nu * np.asarray(t, float))

    def v(self, t):
        nu = self.omega / self.period_multiple
        return nu * self._series(self.state_harmonics, nu * np.asarray(t, float), 1)

    def u_samples(self, n: int = 2048):
        """u on ``n`` uniform samples of the period (n, n_g), by an inverse FFT."""
        c = self._ccoef()
        if n <= 2 * self.harmonics:
            t = np.arange(n) * self.period / n
            return self.u(t)
        return np.fft.irfft(c * n, n, axis=0)

    @property
    def mean(self) -> np.ndarray:
        return self.coefficients[0].copy()

    @property
    def rms(self) -> np.ndarray:
        """RMS of the fluctuation u - mean (n_g,), m (exact from the coefficients)."""
        return np.sqrt(2 * np.sum(self.coefficients[1:] ** 2, axis=0))

    @property
    def first_harmonic_amplitude(self) -> np.ndarray:
        """Amplitude of the component at the excitation fundamental (n_g,)."""
        c = self._ccoef()
        k = self.period_multiple
        return 2 * np.abs(c[k]) if k <= self.harmonics else np.zeros(c.shape[1])

    def peak_to_peak(self, n: int = 4096) -> np.ndarray:
        u = self.u_samples(n)
        return u.max(0) - u.min(0)

    def contact_loss_fraction(self, n: int = 4096) -> np.ndarray:
        """Fraction of the period each element spends inside its dead zone (NaN if the law
        has none)."""
        u = self.u_samples(n)
        out = np.full(u.shape[1], np.nan)
        for i, law in enumerate(self.laws):
            mask = getattr(law, "contact_fraction_mask", None)
            if mask is not None:
                out[i] = float(np.mean(mask(u[:, i])))
        return out


def harmonic_balance(system: NonlinearSystem, omega: float, harmonics="auto", *,
                     period_multiple: int = 1, force_scale: float = 1.0, initial=None,
                     tol: float = 1e-10, harmonic_tol: float = 1e-3, max_harmonics: int = 200,
                     start_harmonics: int = 8, max_iter: int = 40,
                     n_samples: int | None = None) -> HBMSolution:
    """Periodic orbit of ``system`` at excitation frequency ``omega`` (rad/s).

    Parameters
    ----------
    harmonics : int or "auto"
        Truncation ``H``; ``"auto"`` doubles ``H`` from ``start_harmonics`` until the
        truncation indicator is below ``harmonic_tol`` (at most ``max_harmonics``).  With a
        fixed ``H`` whose indicator exceeds ``harmonic_tol``, ``success`` is False and the
        message says so.
    period_multiple : int
        Orbit period ``m 2 pi / omega``.
    initial : HBMSolution or array, optional
        Start (default: the linear in-contact response).
    tol : float
        Newton tolerance on ``|R|_inf`` relative to the length scale (switch points or the
        linear response).

    Returns
    -------
    HBMSolution
    """
    if not (np.isfinite(omega) and omega > 0):
        raise ValueError(f"omega = {omega!r}: expected a frequency > 0 (rad/s)")
    auto = harmonics == "auto"
    H = int(start_harmonics) if auto else harmonics
    prev = initial
    while True:
        hb = HarmonicBalance(system, H, period_multiple, n_samples)
        if prev is None:
            U0 = hb.initial_guess(omega, force_scale)
        elif isinstance(prev, HBMSolution):
            U0 = hb.embed(prev.coefficients, prev.harmonics, prev.period_multiple)
        else:
            U0 = np.asarray(prev, float).reshape(-1)
        U, ok, it, r = hb.newton(U0, omega, force_scale, tol, max_iter)
        sol = hb.solution(U, omega, force_scale, ok, it, r)
        if not ok:
            return _with_message(sol, f"Newton did not converge at omega = {omega:.6g} rad/s "
                                      f"(H = {H}, |R|/L = {r:.2e} after {it} iterations)")
        if sol.truncation_error <= harmonic_tol:
            return sol
        if not auto or 2 * H > max_harmonics:
            return _with_message(sol, f"harmonic count H = {H} too small: truncation "
                                      f"indicator {sol.truncation_error:.2e} > harmonic_tol "
                                      f"{harmonic_tol:g}", success=False)
        prev, H = sol, 2 * H


def _with_message(sol: HBMSolution, msg: str, success: bool | None = None) -> HBMSolution:
    from dataclasses import replace

    return replace(sol, message=msg, success=sol.success if success is None else success)
