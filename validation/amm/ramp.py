"""Time response of a modally reduced linear AMM gearbox under a motor speed profile.

The project's default AMM (enriched basis, 63 DOF with the motor speed prescribed) has
bending modes up to ~45 kHz; integrated in full under a speed ramp they set LSODA's step
and cost ~10x the 23-DOF basis (measured: 0.3 s of ramp, 24 s against 2.6 s).  The model
the Floquet analyses use is the same AMM reduced to the modes of its mean system below a
cutoff plus the static correction of the modes left out (:func:`floquet.reduction.
reduce_modal`, as in :func:`validation.spectrum.healthy.predict_spectrum`); this module integrates
that reduced model, ``x = T q``::

    T^T M T q'' + T^T C T q' + T^T (K0 + W^T diag(k(p(t))) W) T q
        = T^T f - T^T M r alpha(t),

the linear case of :mod:`validation.amm.simulate` (no backlash, no mesh damping: the V3/V4
setting): ``p_i = order_i theta_m(t) / (2 pi)`` the mesh phases following the motor angle of
the profile, ``r`` the nominal rigid rotation, ``alpha`` the motor's angular acceleration
(piecewise constant, the integration restarted at the profile's corners).  The state is
integrated as the deviation from the static deflection at the start (as in
:mod:`validation.amm.simulate`) by the trapezoidal rule at a fixed step (:func:`simulate_reduced`:
LSODA on the reduced model, whose static-correction vectors reach 15 kHz, cost ~8 s per
0.3 s of ramp in Python right-hand sides; the fixed-step rule with its rank-2 Woodbury
solve ~1 s).  Tested against :func:`validation.amm.simulate.simulate` on the unreduced
model (``T = I``; tests/test_ramp_sim.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from floquet.reduction import reduce_modal
from floquet.resultstyle import ResultFields
from validation.amm.simulate import SimulationError, nominal_rotation

__all__ = ["RampResponse", "period_error_hz", "reduced_basis", "simulate_reduced"]


@dataclass(frozen=True, repr=False)
class RampResponse(ResultFields):
    """``t`` (n_t,) s; ``x``, ``v`` (n_t, n) full coordinates and velocities (m, rad);
    ``u_mesh`` (n_t, n_mesh) mesh deflections (m); ``motor_speed_rpm`` (n_t,);
    ``n_reduced`` (size of q); ``lowest_dropped_hz``."""

    UNITS = {"t": "s", "u_mesh": "m", "motor_speed_rpm": "rpm", "lowest_dropped_hz": "Hz"}
    DESCRIPTIONS = {"x": "full coordinates (n_t, n), m and rad",
                    "v": "full velocities (n_t, n), m/s and rad/s",
                    "u_mesh": "mesh deflections (n_t, n_mesh)"}
    INDEX = "t"

    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    u_mesh: np.ndarray
    motor_speed_rpm: np.ndarray
    n_reduced: int
    lowest_dropped_hz: float


def reduced_basis(amm, cutoff_hz: float | None):
    """``(T (n, r), lowest dropped frequency)``: the basis of
    :func:`validation.spectrum.healthy.predict_spectrum`'s reduction (modes below ``cutoff_hz``,
    static correction on the mesh coupling vectors and the load); identity for None."""
    if cutoff_hz is None:
        return np.eye(amm.n), float("nan")
    rs = reduce_modal(amm.to_periodic_system(n_harmonics=4 * int(max(amm.harmonics))),
                      float(cutoff_hz), loads=amm.f[:, None])
    return rs.basis, float(rs.dropped_min_hz)


def simulate_reduced(amm, T, profile, duration: float, dt_out: float, substeps: int = 8,
                     lowest_dropped_hz: float = float("nan")) -> RampResponse:
    """Integrate the reduced linear model from rest (load applied at t = 0).

    Trapezoidal rule (implicit, A-stable, no numerical damping) on the first-order form
    ``y' = A(t) y + b(t)``, fixed step ``h = dt_out / substeps``; ``A(t)`` differs from
    its mean by the mesh stiffnesses, rank ``n_mesh``, so each step's implicit solve is a
    constant inverse plus a Woodbury correction of that rank.  Its error is the
    trapezoidal period error: a line at ``f`` is shifted by ``f (2 pi f h)^2 / 12``
    (:func:`period_error_hz`), 0.1 Hz at 900 Hz for the default 6.25 us.

    Parameters
    ----------
    amm : validation.amm.model.AMMModel
        Built with ``fix_motor=True``, no backlash, no mesh damping.
    T : (n, r) ndarray
        Reduction basis (:func:`reduced_basis`).
    profile : models.description.gearbox.SpeedProfile
        Its corners should lie on the step grid (the inertial load jumps there).
    duration, dt_out : float
        Simulated time and output spacing (s).
    substeps : int
        Steps per output interval.
    """
    if not amm.fix_motor:
        raise ValueError("amm: expected a model with the motor speed prescribed")
    if np.any(np.asarray(amm.backlash_half) != 0) or np.any(np.asarray(amm.mesh_damping)):
        raise ValueError("amm: expected the linear variant (no backlash, no mesh damping)")
    T = np.asarray(T, float)
    r = T.shape[1]
    Minv = np.linalg.inv(T.T @ amm.M @ T)
    A_K0 = Minv @ (T.T @ amm.K0 @ T)
    A_C = Minv @ (T.T @ amm.C @ T)
    Wr = amm.W @ T  # (nm, r)
    B = Minv @ Wr.T  # (r, nm)
    nm = Wr.shape[0]
    a_f = Minv @ (T.T @ amm.f)
    a_alpha = -Minv @ (T.T @ (amm.M @ nominal_rotation(amm)))
    orders = np.asarray(amm.mesh_orders, float) / (2 * math.pi)
    ts = np.asarray(profile.times_s, float)
    ws = np.asarray(profile.speeds_rpm, float) * (2 * math.pi / 60)
    h = dt_out / int(substeps)
    n_out = int(math.floor(duration / dt_out + 1e-9)) + 1
    n_steps = (n_out - 1) * int(substeps)
    tg = h * np.arange(n_steps + 1)
    theta = np.asarray(profile.angle(tg), float)
    kg = np.stack([np.asarray(m.value(o * theta), float) * np.ones(theta.size)
                   for m, o in zip(amm.mesh_models, orders, strict=True)], 1)
    # angular acceleration on each step interval (piecewise constant between corners)
    mid = tg[:-1] + 0.5 * h
    seg = np.clip(np.searchsorted(ts, mid, side="right") - 1, 0, max(ts.size - 2, 0))
    slope = np.diff(ws) / np.diff(ts) if ts.size > 1 else np.zeros(1)
    alpha = np.where((mid >= ts[0]) & (mid < ts[-1]), slope[seg], 0.0)
    alpha0 = float(alpha[0]) if alpha.size else 0.0
    # static reference at the start (load and the initial inertial load)
    q_ref = np.linalg.solve(A_K0 + (B * kg[0]) @ Wr, a_f + alpha0 * a_alpha)
    u_ref = Wr @ q_ref
    g_ref = a_f - A_K0 @ q_ref
    # y = [z, v], z = q - q_ref:  y' = A0 y + U diag(k) V^T y + b
    I2 = np.eye(2 * r)
    A0 = np.zeros((2 * r, 2 * r))
    A0[:r, r:] = np.eye(r)
    A0[r:, :r] = -A_K0
    A0[r:, r:] = -A_C
    U = np.zeros((2 * r, nm))
    U[r:] = -B
    Vt = np.zeros((nm, 2 * r))
    Vt[:, :r] = Wr
    # trapezoidal step: (I - h/2 A_{j+1}) y' = (I + h/2 A_j) y + h/2 (b_j + b_{j+1}); with
    # P = (I - h/2 A0)^-1, Q = P (I + h/2 A0):  y' = Q y + e_j + P U (d + c),
    # d = h/2 k_j V^T y, c = (diag(2 / (h k_{j+1})) - V^T P U)^-1 V^T (Q y + e_j + P U d)
    P = np.linalg.inv(I2 - 0.5 * h * A0)
    Q = P @ (I2 + 0.5 * h * A0)
    PU = P @ U
    S = Vt @ PU
    Z = np.vstack([Q, Vt, Vt @ Q])  # one product per step gives Q y, V^T y, V^T Q y
    hk = 0.5 * h * kg  # (n_steps + 1, nm)
    Dinv = np.linalg.inv(np.eye(nm)[None] / hk[1:, :, None] - S[None])  # (n_steps, nm, nm)
    Pv = 0.5 * h * P[:, r:]  # e_j = Pv @ (b_j + b_{j+1}) velocity rows
    y = np.concatenate([-q_ref, np.zeros(r)])
    Y = np.empty((n_out, 2 * r))
    Y[0] = y
    chunk = 4096
    for j0 in range(0, n_steps, chunk):
        j1 = min(n_steps, j0 + chunk)
        sb = (2 * g_ref[None] - ((kg[j0:j1] + kg[j0 + 1:j1 + 1]) * u_ref) @ B.T
              + 2 * alpha[j0:j1, None] * a_alpha[None])  # b_j + b_{j+1}, (m, r)
        E = sb @ Pv.T  # (m, 2r)
        VE = E @ Vt.T  # (m, nm)
        for j in range(j0, j1):
            zy = Z @ y
            d = hk[j] * zy[2 * r:2 * r + nm]
            c = Dinv[j] @ (zy[2 * r + nm:] + VE[j - j0] + S @ d)
            y = zy[:2 * r] + E[j - j0] + PU @ (d + c)
            if (j + 1) % substeps == 0:
                Y[(j + 1) // substeps] = y
    if not np.all(np.isfinite(Y)):
        raise SimulationError("simulate_reduced: non-finite state")
    t_out = dt_out * np.arange(n_out)
    q = Y[:, :r] + q_ref
    x = q @ T.T
    v = Y[:, r:] @ T.T
    return RampResponse(t_out, x, v, x @ amm.W.T, profile.speed_rpm(t_out), int(r),
                        lowest_dropped_hz)


def period_error_hz(f, h: float):
    """Frequency shift (Hz) of a line at ``f`` (Hz) by the trapezoidal rule of step ``h``:
    ``f (2 pi f h)^2 / 12`` (leading term; the rule lengthens the period)."""
    f = np.asarray(f, float)
    return f * (2 * np.pi * f * h) ** 2 / 12
