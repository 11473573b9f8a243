"""A from-rest time record of a faulted gearbox: the reference of the faulted transient lines.

The linear in-contact AMM model ``M x'' + C x' + (K0 + sum_i k_i(p_i(t)) w_i w_i^T) x = f``
(each mesh stiffness from its model's own ``value``: the faulted stiffness is the periodic
linear interpolant of its samples, evaluated exactly, no Fourier series) is integrated from
rest (or from the static deflection) in the state ``y = [x, x', 1]`` by the fourth-order
Magnus method with the two Gauss points per step, on a grid holding every sample point of
the tabulated stiffnesses (their kinks) and the output times, ``substeps`` steps per grid
interval.  The step matrices repeat every long period ``T``, so the record over ``N``
periods is ``y(N T + t_s) = Phi(t_s) Phi(T)^N y(0)`` with the partial propagators at the
output times of the first period (the numbers of stepping the N periods, at the cost of
one).  Nothing is Fourier-expanded and no Floquet mode is formed: it is independent of
:mod:`floquet.longperiod.modal` except for the model matrices and the stiffness functions.
Transmission-error faults (runout, pitch errors) are not handled (ValueError).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from floquet.resultstyle import ResultFields
from validation.amm.simulate import static_state

__all__ = ["FromRestRecord", "from_rest_record"]


@dataclass(frozen=True, repr=False)
class FromRestRecord(ResultFields):
    """Sensor record from ``t = 0``.

    Attributes
    ----------
    t : (K,) s, uniform, ``samples`` per period
    y : (K, p) outputs (rows on x and v, then ``derivative`` time derivatives: 0 or 1)
    period : float, s
    steps_per_period : int
    wall_time_s : float
    """

    UNITS = {"t": "s", "period": "s", "wall_time_s": "s"}
    DESCRIPTIONS = {"y": "outputs (K, p)"}
    INDEX = "t"

    t: np.ndarray
    y: np.ndarray
    period: float
    steps_per_period: int
    wall_time_s: float


def _edges(model, T: float, samples: int) -> tuple[np.ndarray, np.ndarray]:
    pts = [np.arange(samples) * (T / samples), np.array([T])]
    for i, mm in enumerate(model.mesh_models):
        s = getattr(mm, "samples", None)
        if s is None:
            continue
        per_cycle = len(s) // int(getattr(mm, "cycles", 1))
        fm = float(model.mesh_frequencies_hz[i])
        pts.append(np.arange(int(round(fm * T * per_cycle))) / (fm * per_cycle))
    t = np.unique(np.round(np.concatenate(pts) / T * 2 ** 40) / 2 ** 40) * T
    idx = np.searchsorted(t, np.arange(samples) * (T / samples) - 1e-12 * T)
    return t, idx


def from_rest_record(model, rows, derivative, *, periods: int, samples: int,
                     fundamental_hz: float, initial: str = "rest",
                     substeps: int = 1) -> FromRestRecord:
    """Record of outputs ``(d/dt)^d (rows @ [x, v])`` from rest over ``periods`` periods.

    Parameters
    ----------
    model : validation.amm.model.AMMModel
        Motor speed prescribed (``fix_motor=True``); stiffness faults only.
    rows : (p, 2n) array
        Output rows on ``[x, x']``.
    derivative : (p,) int
        0 or 1 (1: the time derivative, ``rows @ A(t) y``).
    periods, samples : int
        Record length in periods of ``1 / fundamental_hz`` and samples per period.
    fundamental_hz : float
        The model's (long) fundamental.
    initial : {"rest", "static"}
    substeps : int
        Magnus steps per grid interval (the error estimate: a run with twice as many).
    """
    gb = model.gearbox
    if any(f.type in ("runout", "pitch_error") for f in gb.faults):
        raise ValueError("from_rest_record: transmission-error faults are not handled")
    if not model.fix_motor:
        raise ValueError("from_rest_record: expected a model with the motor speed prescribed")
    tic = time.perf_counter()
    T = 1.0 / float(fundamental_hz)
    n = model.n
    Minv = np.linalg.inv(model.M)
    MW = Minv @ model.W.T
    base = np.zeros((2 * n + 1, 2 * n + 1))
    base[:n, n:2 * n] = np.eye(n)
    base[n:2 * n, :n] = -Minv @ model.K0
    base[n:2 * n, n:2 * n] = -Minv @ model.C
    base[n:2 * n, 2 * n] = Minv @ model.f
    outer = [np.outer(MW[:, i], model.W[i]) for i in range(model.W.shape[0])]

    def A_at(t):
        t = np.atleast_1d(np.asarray(t, float))
        A = np.broadcast_to(base, (t.size,) + base.shape).copy()
        for i, mm in enumerate(model.mesh_models):
            k = np.asarray(mm.value(t * float(model.mesh_frequencies_hz[i])), float)
            A[:, n:2 * n, :n] -= k[:, None, None] * outer[i][None]
        return A

    edges, out_idx = _edges(model, T, int(samples))
    if substeps > 1:
        fr = np.arange(substeps) / substeps
        edges = np.concatenate([(edges[:-1, None] + np.diff(edges)[:, None] * fr).ravel(),
                                edges[-1:]])
        out_idx = out_idx * substeps
    rows = np.asarray(rows, float)
    d = np.asarray(derivative, int)
    Ry = np.zeros((rows.shape[0], 2 * n + 1))
    Ry[:, :2 * n] = rows
    out_of = {int(j): q for q, j in enumerate(out_idx)}
    ts = np.arange(samples) * (T / samples)
    A_out = A_at(ts)
    Rp = np.empty((samples, rows.shape[0], 2 * n + 1))
    c = math.sqrt(3) / 6
    Phi = np.eye(2 * n + 1)
    nstep = edges.size - 1
    chunk = 2048
    for j0 in range(0, nstep, chunk):
        j1 = min(j0 + chunk, nstep)
        a, b = edges[j0:j1], edges[j0 + 1:j1 + 1]
        h = b - a
        tm = 0.5 * (a + b)
        A1, A2 = A_at(tm - c * h), A_at(tm + c * h)
        for jj in range(j1 - j0):
            q = out_of.get(j0 + jj)
            if q is not None:
                R = Ry.copy()
                if np.any(d):
                    R[d == 1] = Ry[d == 1] @ A_out[q]
                Rp[q] = R @ Phi
            a1, a2, hk = A1[jj], A2[jj], h[jj]
            om = 0.5 * hk * (a1 + a2) + (math.sqrt(3) / 12 * hk * hk) * (a2 @ a1 - a1 @ a2)
            Phi = scipy.linalg.expm(om) @ Phi
    y = np.zeros(2 * n + 1)
    if initial == "static":
        y[:n] = static_state(model, model.phases(0.0))
    elif initial != "rest":
        raise ValueError(f"initial = {initial!r}: expected 'rest' or 'static'")
    y[2 * n] = 1.0
    out = np.empty((periods * samples, rows.shape[0]))
    for N in range(periods):
        out[N * samples:(N + 1) * samples] = Rp @ y
        y = Phi @ y
    t = np.arange(periods * samples) * (T / samples)
    return FromRestRecord(t, out, T, int(nstep), time.perf_counter() - tic)

