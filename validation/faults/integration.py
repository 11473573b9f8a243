"""Time-domain reference for the faulted steady state: a long integration by a Magnus propagator.

The linear in-contact AMM model with faults, ``M x'' + C x' + (K0 + sum_i k_i(p_i(t)) w_i
w_i^T) x = f - sum_i w_i k_i(p_i(t)) e_i(p_i(t))`` (stiffness from the mesh models' own
``value``: the faulted stiffness is a periodic linear interpolant of its samples; ``e_i``
the faults' unloaded transmission error as the time integrators and the harmonic balance
evaluate it, :func:`models.gears.transmission_error.mesh_transmission_error`: runout in closed
form, the pitch-error part the periodic linear interpolant of its samples), is integrated
in the state ``y = [x, x', 1]`` (the forcing in the last column) by the fourth-order Magnus
method on a grid that contains every sample point of the tabulated stiffnesses and
pitch-error parts (the kinks of the interpolants) and the output times: per step
``Omega = h/2 (A_1 + A_2) + sqrt(3)/12 h^2 [A_2, A_1]`` at the two Gauss points,
``y <- expm(Omega) y`` (:func:`floquet.magnus4_step`).  No Fourier series and no harmonic
truncation are involved: it is independent of the harmonic balance of
:mod:`validation.spectrum.faulted` except for the model matrices and the stiffness /
transmission-error functions it evaluates.

The step matrices repeat every long period, so the integration over ``N`` periods from the
static deflection is done as ``y(N T) = Phi^N y(0)`` with the one-period propagator ``Phi``
(the same numbers as stepping N periods), ``N`` from the slowest Floquet multiplier so that
the transients have decayed below ``decay_tol``; the next period is sampled through the
partial propagators from ``N T`` to each output time (stored in the one pass that builds
``Phi``).  ``substeps`` splits every step (the error estimate: a run with twice as many).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from floquet import magnus4_step
from floquet.resultstyle import ResultBunch, ResultFields
from models.gears.transmission_error import mesh_transmission_error
from models.sensors import amm_outputs
from validation.amm.simulate import static_state
from validation.faults.steady import long_fundamental_hz

__all__ = ["IntegratedPeriod", "LineErrors", "integrate_to_steady_state", "line_errors"]


@dataclass(frozen=True, repr=False)
class IntegratedPeriod(ResultFields):
    """The last long period of a long integration.

    Attributes
    ----------
    t : (P,) s, uniform over one period, t[0] = N T
    x, v : (P, n) displacement and velocity
    periods : int
        N, periods integrated before the sampled one.
    transient : float
        Largest Floquet multiplier modulus to the power N (the transients left, relative).
    wall_time_s : float
    steps_per_period : int
    """

    UNITS = {"t": "s", "transient": "-", "wall_time_s": "s"}
    DESCRIPTIONS = {"x": "displacement (P, n)", "v": "velocity (P, n)"}
    INDEX = "t"

    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    periods: int
    transient: float
    wall_time_s: float
    steps_per_period: int

    def harmonics(self, rows_x, rows_v=None) -> np.ndarray:
        """Fourier coefficients ``Y_k`` (P,) of ``rows_x @ x + rows_v @ v`` over the period
        (FFT / P; k = 0..P-1, the line amplitude is ``2 |Y_k|``)."""
        y = self.x @ np.asarray(rows_x)
        if rows_v is not None:
            y = y + self.v @ np.asarray(rows_v)
        return np.fft.fft(y, axis=0) / self.t.size


def _grid(model, T: float, samples: int, tes=()) -> tuple[np.ndarray, np.ndarray]:
    """Step boundaries over [0, T]: the kinks of every tabulated stiffness and pitch-error
    part (``tes``: per mesh a MeshTransmissionError or None) and the output times; returns
    (edges, index of each output time in edges)."""
    pts = [np.arange(samples) * (T / samples)]
    tabulated = [(i, getattr(mm, "samples", None), int(getattr(mm, "cycles", 1)))
                 for i, mm in enumerate(model.mesh_models)]
    tabulated += [(i, te.pitch_samples, int(te.cycles)) for i, te in enumerate(tes)
                  if te is not None and te.pitch_samples]
    for i, s, cyc in tabulated:
        if s is None:
            continue
        per_cycle = len(s) // cyc
        fm = float(model.mesh_frequencies_hz[i])
        nk = int(round(fm * T * per_cycle))
        pts.append(np.arange(nk) / (fm * per_cycle))
    t = np.unique(np.round(np.concatenate(pts + [np.array([T])]) / T * 2 ** 40) / 2 ** 40
                  ) * T
    idx = np.searchsorted(t, np.arange(samples) * (T / samples) - 1e-12 * T)
    return t, idx


def integrate_to_steady_state(model, *, samples: int = 4096, decay_tol: float = 1e-10,
                              substeps: int = 1, chunk: int = 1024,
                              fundamental_hz: float | None = None) -> IntegratedPeriod:
    """Integrate the faulted in-contact AMM model from its static deflection until the
    transients have decayed below ``decay_tol``; return the next period sampled at
    ``samples`` points (see the module docstring).

    Parameters
    ----------
    model : validation.amm.model.AMMModel
        With ``fix_motor=True`` (no free rotation).
    samples : int
        Output points per long period.
    decay_tol : float
        The slowest Floquet multiplier to the power of the periods integrated is below it.
    substeps : int
        Magnus steps per grid interval.
    """
    if not model.fix_motor:
        raise ValueError("integrate_to_steady_state: expected a model with the motor speed "
                         "prescribed (fix_motor=True)")
    tic = time.perf_counter()
    f0 = long_fundamental_hz(model) if fundamental_hz is None else float(fundamental_hz)
    T = 1.0 / f0
    n = model.n
    Minv = np.linalg.inv(model.M)
    MW = Minv @ model.W.T  # (n, m)
    base = np.zeros((2 * n + 1, 2 * n + 1))
    base[:n, n:2 * n] = np.eye(n)
    base[n:2 * n, :n] = -Minv @ model.K0
    base[n:2 * n, n:2 * n] = -Minv @ model.C
    base[n:2 * n, 2 * n] = Minv @ model.f
    gb = model.gearbox
    te = [mesh_transmission_error(gb, i) for i in range(len(model.mesh_models))]

    def A_at(t):  # (len(t), 2n+1, 2n+1)
        t = np.asarray(t, float)
        A = np.broadcast_to(base, (t.size,) + base.shape).copy()
        for i, mm in enumerate(model.mesh_models):
            p = t * float(model.mesh_frequencies_hz[i])
            k = np.asarray(mm.value(p), float)
            A[:, n:2 * n, :n] -= k[:, None, None] * np.outer(MW[:, i], model.W[i])[None]
            if te[i] is not None:
                e = te[i].value(p)
                A[:, n:2 * n, 2 * n] -= (k * e)[:, None] * MW[:, i][None]
        return A

    edges, out_idx = _grid(model, T, samples, te)
    if substeps > 1:
        fr = np.arange(substeps) / substeps
        edges = np.concatenate([(edges[:-1, None] + np.diff(edges)[:, None] * fr).ravel(),
                                edges[-1:]])
        out_idx = out_idx * substeps
    c = math.sqrt(3) / 6  # the Gauss points of magnus4_step about each step's midpoint

    def steps(j0, j1):  # per-matrix BLAS calls: faster than the batched ones here
        a, b = edges[j0:j1], edges[j0 + 1:j1 + 1]
        h = b - a
        tm = 0.5 * (a + b)
        A1, A2 = A_at(tm - c * h), A_at(tm + c * h)
        for hk, a1, a2 in zip(h, A1, A2, strict=True):
            yield magnus4_step(a1, a2, hk)

    nstep = edges.size - 1
    out_set = {int(j): q for q, j in enumerate(out_idx)}
    P_out = np.empty((samples, 2 * n, 2 * n + 1))  # partial propagators at the outputs
    Phi = np.eye(2 * n + 1)
    for j0 in range(0, nstep, chunk):
        for jj, S in enumerate(steps(j0, min(j0 + chunk, nstep))):
            q = out_set.get(j0 + jj)
            if q is not None:
                P_out[q] = Phi[:2 * n]
            Phi = S @ Phi
    mu = np.abs(np.linalg.eigvals(Phi[:2 * n, :2 * n])).max()
    if not mu < 1:
        raise ValueError(f"integrate_to_steady_state: Floquet multiplier {mu:.6g} >= 1: no "
                         "decaying transients (unstable or undamped)")
    N = max(1, int(math.ceil(math.log(decay_tol) / math.log(mu))))
    y = np.zeros(2 * n + 1)  # the static deflection at t = 0, at rest
    y[:n] = static_state(model, model.phases(0.0))
    y[2 * n] = 1.0
    for _ in range(N):  # N periods: y(N T) = Phi^N y(0)
        y = Phi @ y
    Y = P_out @ y
    t = N * T + np.arange(samples) * (T / samples)
    return IntegratedPeriod(t, Y[:, :n], Y[:, n:], int(N), float(mu ** N),
                            time.perf_counter() - tic, int(nstep))


class LineErrors(ResultBunch):
    """Per sensor (:func:`line_errors`): ``{"error": float, "f": (K,) Hz, "amplitude": (K,)}``."""

    def _summary(self) -> str:
        if not self:
            return "no sensors"
        worst = max(self, key=lambda k: self[k]["error"])
        return (f"{len(self)} sensors, largest line error {self[worst]['error']:.3g} "
                f"of the strongest line ({worst})")


def line_errors(prediction, period: IntegratedPeriod, model) -> LineErrors:
    """Per sensor of a :class:`validation.spectrum.healthy.SpectrumResult` (AMM sensors except mesh
    forces): ``max_k |2 |Y_k| - A_k|`` over its lines, relative to its strongest line, with
    ``Y_k`` the integrated period's harmonics (:meth:`IntegratedPeriod.harmonics`); and the
    integrated amplitude spectrum ``(f (K,), 2 |Y_k| (K,))`` up to the band."""
    names = list(prediction.sensors)
    out = amm_outputs(model, names, 1)
    R = np.asarray(out.rows[0]).real
    Y = period.harmonics(R[:, :model.n].T, R[:, model.n:].T)
    Y = Y * (1j * 2 * np.pi * prediction.fundamental_hz * np.arange(Y.shape[0]))[
        :, None] ** np.asarray(out.derivative)[None, :]
    kmax = int(prediction.fmax_hz / prediction.fundamental_hz + 1e-9)
    kmax = min(kmax, period.t.size // 2 - 1)
    f = np.arange(kmax + 1) * prediction.fundamental_hz
    res = {}
    for i, nm in enumerate(names):
        lines = {ln.harmonic: ln.amplitude for ln in prediction.sensors[nm].lines
                 if ln.harmonic <= kmax}
        top = max(lines.values())
        a = 2 * np.abs(Y[: kmax + 1, i])
        a[0] /= 2
        err = max(abs(a[k] - v) for k, v in lines.items()) / top
        res[nm] = {"error": float(err), "f": f, "amplitude": a}
    return LineErrors(res)
