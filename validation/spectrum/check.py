"""Independent time-domain references for the forced-response predictions of
:mod:`floquet.forced` (used by the tests and by ``validation.bench.run``).

* :func:`steady_state_by_integration`: DOP853 from rest under the periodic force until the
  slowest transient has decayed below a tolerance, then the Fourier coefficients of the last
  period (FFT of ``N`` samples).
* :func:`montecarlo_psd`: random forcing, white samples interpolated linearly between the
  sub-steps ``dt = T / P`` (its time-averaged one-sided PSD is ``2 sigma^2 dt sinc^4(f dt)``,
  :func:`interpolated_white_psd`), propagated exactly by the per-sub-step transition matrices
  of the linear periodic system (integrated once to 1e-12), many realizations side by side;
  the output PSD by Welch (Hann, 50 % overlap) averaged over segments and realizations.
  Its statistical error is :func:`welch_relative_std`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.signal
from scipy.integrate import solve_ivp

from floquet import analyze
from floquet.resultstyle import ResultFields

__all__ = ["MonteCarloPSD", "interpolated_white_psd", "montecarlo_psd", "state_blocks",
           "steady_state_by_integration", "welch_relative_std"]


def state_blocks(system):
    """The first-order form ``y' = sum_j A_j exp(i j w t) y`` of a periodic system.

    Parameters
    ----------
    system : floquet.PeriodicSystem
        ``M x'' + C(t) x' + K(t) x = f``, n DOF.

    Returns
    -------
    harmonics : ndarray (q,) float
        The harmonics ``j`` of the stiffness and damping.
    blocks : ndarray (q, 2n, 2n) complex
        ``A_j`` on the state ``[x, x']``.
    Minv : ndarray (n, n)
        The inverse mass matrix.
    """
    n = system.n
    Minv = np.linalg.inv(system.M)
    js = sorted(set(system.K_harmonics) | set(system.C_harmonics))
    blocks = []
    for j in js:
        A = np.zeros((2 * n, 2 * n), complex)
        if j == 0:
            A[:n, n:] = np.eye(n)
        A[n:, :n] = -Minv @ system.K_harmonic(j)
        A[n:, n:] = -Minv @ system.C_harmonic(j)
        blocks.append(A)
    return np.array(js, float), np.array(blocks), Minv


def steady_state_by_integration(system, forcing: dict, decay_tol: float = 1e-6,
                                samples: int = 256, rtol: float = 1e-12):
    """Fourier coefficients of the state after the transients have decayed.

    Parameters
    ----------
    system : floquet.PeriodicSystem (no rigid-body mode)
    forcing : dict {int: (n,) complex}, ``j >= 0`` (negative ones completed)
    decay_tol : float
        Integrate for ``ln(1 / decay_tol) / sigma_min`` (``sigma_min``: slowest decay rate of
        the basis exponents) plus one period.
    samples : int
        FFT samples of the last period.

    Returns
    -------
    harmonics (samples,), coefficients (samples, 2n), seconds (wall), t_end (s)
    """
    n = system.n
    js, blocks, Minv = state_blocks(system)
    F = dict(forcing)
    for j in [j for j in F if j > 0]:
        F.setdefault(-j, np.conj(F[j]))
    fj = np.array(sorted(F), float)
    Fb = np.array([np.concatenate([np.zeros(n), Minv @ np.asarray(F[int(j)])]) for j in fj])
    w, T = system.omega, system.period
    sigma = -float(np.max(analyze(system, check_rtol=None).exponents.real))
    t_end = np.ceil(np.log(1 / decay_tol) / sigma / T + 1) * T

    def rhs(t, y):
        return (np.tensordot(np.exp(1j * js * w * t), blocks, 1) @ y).real + \
            (np.exp(1j * fj * w * t) @ Fb).real

    t0 = time.perf_counter()
    tt = t_end - T + np.arange(samples) * T / samples
    sol = solve_ivp(rhs, (0.0, t_end), np.zeros(2 * n), method="DOP853", rtol=rtol,
                    atol=1e-20, t_eval=tt)
    wall = time.perf_counter() - t0
    if not sol.success:
        raise RuntimeError(f"steady_state_by_integration: {sol.message}")
    # phase of the samples: t = t_end - T + k T / N = (integer periods) + k T / N
    c = np.fft.fftshift(np.fft.fft(sol.y, axis=1) / samples, axes=1)
    h = np.arange(-(samples // 2), samples - samples // 2)
    return h, c.T, wall, t_end


def interpolated_white_psd(f, sigma: float, dt: float):
    """One-sided time-averaged PSD of white samples (variance sigma^2, spacing dt)
    interpolated linearly: ``2 sigma^2 dt sinc^4(f dt)``."""
    return 2 * sigma ** 2 * dt * np.sinc(np.asarray(f, float) * dt) ** 4


def welch_relative_std(averages: int, bins: int = 1) -> float:
    """Relative standard deviation of a Welch PSD (Hann, 50 % overlap) from ``averages``
    segments, averaged over ``bins`` adjacent bins.

    Neighbouring Hann bins of a smooth spectrum are correlated (coefficients 2/3 and 1/6
    for the first and second neighbour), so the mean of ``bins`` bins has the variance of
    ``bins / (1 + 2 (4/9) + 2 (1/36)) = bins / 1.94`` independent ones; the 50 % overlap of
    Hann segments raises the variance by 1.08 over independent segments.  Measured on the
    test system: 0.035 and 0.0155 for 192 and 768 averages over 10 bins (this formula: 0.033
    and 0.016)."""
    return float(np.sqrt(1.08 * 1.944 / (averages * max(bins, 1))))


@dataclass(frozen=True, repr=False)
class MonteCarloPSD(ResultFields):
    """Welch estimate: ``frequency_hz`` (nf,), ``value`` (nf, p), ``averages``, ``seconds``,
    ``dt``, ``sigma``."""

    UNITS = {"frequency_hz": "Hz", "seconds": "s", "dt": "s"}
    DESCRIPTIONS = {"value": "output PSD per row (output unit^2 / Hz)",
                    "seconds": "wall time of the simulation"}
    INDEX = "frequency_hz"

    frequency_hz: np.ndarray
    value: np.ndarray
    averages: int
    seconds: float
    dt: float
    sigma: float


def montecarlo_psd(system, B, rows, sigma: float, substeps: int, segment_s: float,
                   realizations: int, segments: int = 1, settle_s: float = 1.0,
                   seed: int = 1) -> MonteCarloPSD:
    """Output PSD of a periodic system under random forcing by simulation.

    Parameters
    ----------
    system : floquet.PeriodicSystem
    B : (n, m) force distribution of the m inputs
    rows : (p, 2n) constant output rows on ``[x, x']``
    sigma : float
        Standard deviation of the input samples.
    substeps : int
        ``P``: input samples per period (``dt = T / P``).
    segment_s : float
        Welch segment length (s), rounded to whole periods.
    realizations, segments : int
        Independent runs side by side, and Welch segments (50 % overlap) per run.
    settle_s : float
        Discarded start (transients from rest).
    """
    n = system.n
    B = np.asarray(B, float).reshape(n, -1)
    m = B.shape[1]
    js, blocks, Minv = state_blocks(system)
    w, T = system.omega, system.period
    dt = T / substeps
    Bh = np.zeros((2 * n, m))
    Bh[n:] = Minv @ B
    q = 2 * n + 2 * m
    t0 = time.perf_counter()
    trans = []
    for i in range(substeps):
        a = i * dt

        def rhs(t, z, a=a):
            Z = z.reshape(q, q)
            A = (np.tensordot(np.exp(1j * js * w * t), blocks, 1)).real
            out = np.zeros_like(Z)
            out[:2 * n] = A @ Z[:2 * n] + Bh @ (Z[2 * n:2 * n + m] + Z[2 * n + m:]
                                               * (t - a) / dt)
            return out.ravel()

        sol = solve_ivp(rhs, (a, a + dt), np.eye(q).ravel(), method="DOP853", rtol=1e-12,
                        atol=1e-14)
        Z = sol.y[:, -1].reshape(q, q)
        trans.append((Z[:2 * n, :2 * n], Z[:2 * n, 2 * n:2 * n + m], Z[:2 * n, 2 * n + m:]))
    rng = np.random.default_rng(seed)
    L = int(round(segment_s / T)) * substeps
    n_settle = int(np.ceil(settle_s / T)) * substeps
    n_keep = L * (segments + 1) // 2 if segments > 1 else L
    n_total = n_settle + n_keep
    rows = np.asarray(rows, float)
    y = np.zeros((2 * n, realizations))
    u = sigma * rng.standard_normal((m, realizations))
    out = np.empty((rows.shape[0], realizations, n_keep))
    for k in range(n_total):
        E, G0, G1 = trans[k % substeps]
        u_next = sigma * rng.standard_normal((m, realizations))
        y = E @ y + G0 @ u + G1 @ (u_next - u)
        u = u_next
        j = k + 1 - n_settle
        if 0 <= j < n_keep:
            out[:, :, j] = rows @ y
    f, P = scipy.signal.welch(out, fs=1 / dt, window="hann", nperseg=L, noverlap=L // 2,
                              axis=-1)
    val = P.mean(axis=1).T  # (nf, p)
    K = realizations * (1 + (n_keep - L) // (L // 2))
    return MonteCarloPSD(f, val, int(K), time.perf_counter() - t0, dt, sigma)
