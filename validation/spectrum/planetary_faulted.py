"""The ring-transducer spectrum of a planetary stage with tooth faults on sun, planet or ring.

A faulted tooth (:mod:`models.gears.planetary_faults`) makes the stage's mesh stiffnesses
periodic over ``L = lcm(Z of the faulted members)`` mesh cycles in the carrier frame (``Z_s``
for a sun fault, ``Z_p`` for a planet's, ``Z_r`` for the ring's): the exact long period
``L / f_m``, a whole number of mesh periods, named in the result (``period_cycles``).

Route: the load case of :func:`validation.amm.planetary_simulate.planetary_load_case` (the
stage's healthy model, its mesh damping rule and load), the faulted stiffnesses' exact Fourier
coefficients in harmonics ``l`` of ``f_0 = f_m / L``
(:func:`models.gears.planetary_faults.faulted_mesh_coefficients`), the periodic steady state of
the elastic coordinates by the low-rank harmonic balance
(:func:`floquet.longperiod.harmonic.lowrank_periodic_response`, harmonics ``-H..H`` of
``f_0``), the ring-planet mesh forces as the stiffness series times the deflection series, and
the transducer's window: with the ring held the line at ``(m L + l Z_r) f_c / L`` collects
``c_m sum_n exp(i m (psi_n - theta_s)) F_nl`` (the planets pass at ``f_c``; ``f_0 = Z_r f_c /
L``); with the carrier held the line at ``l f_0`` is ``sum_n T(psi_n - theta_s) F_nl``. ``H``
starts at the band plus four mesh harmonics; the result's ``error_estimate`` is the largest
change of a line (relative to the strongest) when ``H`` is raised by four more mesh harmonics,
``H`` raised that way until the change is below ``tol`` (at most 4x the first ``H``: the lines
near the band's top converge about as ``1/H^2``, the mesh force being the truncated stiffness
series times the truncated deflection series), and the result is a success when the change is
below ``tol`` and the harmonic balance converged.

The harmonic balance runs in the stage's elastic coordinates (the rigid-body rotation of the
drive train left out): that is the full model exactly when no damper acts on a rigid-body
mode; a torsional damper to ground on an otherwise free member couples it (measured: 4e-7 of
the strongest line against the mesh-period route on a star stage with the ring's damper kept
and its spring removed; 5.8e-11 without it).

Lines whose strongest part has ``l`` a multiple of ``L`` are the healthy stage's (named as in
:mod:`validation.spectrum.planetary`); the others are fault lines, kind ``fault``, named
``"<stage> fault l x f_m/L + m f_c"``. The closed-form fault frequencies (Feng & Zuo 2012,
:mod:`models.gears.planetary_kinematics`) are in ``details["fault_frequencies_hz"]``.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

import numpy as np

from floquet.longperiod.harmonic import lowrank_periodic_response
from models.core.planetary_ltp import mesh_damping_note
from models.core.planetary_transducer import static_weights, window_coefficients
from models.gears.planetary_faults import (
    fault_pulses,
    faulted_mesh_coefficients,
    stage_faults,
)
from models.gears.planetary_kinematics import train_speed_ratios
from validation.amm.planetary_pieces import elastic_basis
from validation.amm.planetary_simulate import planetary_load_case
from validation.figures import save
from validation.spectrum.planetary import PlanetarySpectrum, line_name, transducer_window

__all__ = ["FaultedPlanetarySpectrum", "faulted_planetary_spectrum", "faulted_ring_forces"]


@dataclass(frozen=True, repr=False)
class FaultedPlanetarySpectrum(PlanetarySpectrum):
    """Lines at the ring transducer of a faulted stage (module docstring).

    As :class:`validation.spectrum.planetary.PlanetarySpectrum`, except ``orders``: the ``k``
    of ``k f_c / L`` (ring held) or ``l`` of ``l f_m / L`` (carrier held); plus
    ``period_cycles`` (``L``, mesh cycles of the exact long period) and ``period_s``.
    """

    period_cycles: int = 1
    period_s: float = 0.0

    def plot(self, path=None, count: int = 12, simulated=None):
        """The healthy kinds as :meth:`PlanetarySpectrum.plot`, the fault lines added as red
        stems (Hz, N, log scale); returns the figure, or the file name with ``path``."""
        fig = PlanetarySpectrum.plot(self, None, count, simulated)
        ax = fig.axes[0]
        top = float(self.amplitudes.max(initial=0.0))
        sel = (np.array(self.kinds) == "fault") & (self.amplitudes >= 1e-6 * top)
        if sel.any():
            ax.vlines(self.frequencies_hz[sel], 1e-6 * top, self.amplitudes[sel], color="C3",
                      lw=0.5, alpha=0.6, zorder=1)
            ax.plot(self.frequencies_hz[sel], self.amplitudes[sel], "v", color="C3", ms=3,
                    ls="none", alpha=0.6, zorder=1,
                    label=f"fault line (period {self.period_cycles} mesh cycles)")
            ax.legend(loc="upper right", fontsize=7)
        if path is None:
            return fig
        save(fig, path)
        return str(path)


def faulted_ring_forces(case, pulses, L: int, H: int, rtol: float = 1e-10):
    """Ring-planet mesh force coefficients of the faulted stage's periodic steady state.

    Parameters
    ----------
    case : PlanetaryLoadCase
    pulses : list of FaultPulse
    L : int
        Period in mesh cycles.
    H : int
        Harmonics ``-H..H`` of ``f_m / L`` of the response.
    rtol : float
        Tolerance of the low-rank harmonic balance.

    Returns
    -------
    (l, F, response) : int ndarray (2H+1,), complex ndarray (N, 2H+1), LowRankResponse
        ``F_rn(t) = sum_l F[n, l] exp(2 pi i l f_m t / L)`` (N).
    """
    m = case.model
    E = elastic_basis(m)
    c = faulted_mesh_coefficients(m, L, pulses, 2 * H)  # (2N, 4H+1), l = -2H..2H
    mean = c[:, 2 * H].real
    dk = c.copy()
    dk[:, 2 * H] = 0.0
    K = m.K0 + (m.W.T * mean) @ m.W
    We = m.W @ E
    res = lowrank_periodic_response(E.T @ m.M @ E, E.T @ m.C @ E, E.T @ K @ E, We, dk,
                                    2 * np.pi * case.mesh_hz / L, {0: E.T @ case.force},
                                    rtol=rtol)
    n_p = case.planet_count
    U = res.U[:, n_p:].T  # (N, 2H+1) ring-mesh deflections
    F = np.array([np.convolve(c[n_p + i], U[i])[2 * H:4 * H + 1] for i in range(n_p)])
    return np.arange(-H, H + 1), F, res


def _lines(case, tw, l, F, L, fmax):
    """``(orders, total, best_l, best_m)`` of the lines in ``(0, fmax]`` (module docstring)."""
    psi = case.psi
    if case.carrier_hz == 0:
        f0 = case.mesh_hz / L
        keep = (l > 0) & (l * f0 <= fmax)
        total = static_weights(psi, tw) @ F[:, keep]
        return l[keep], total, l[keep], np.zeros(int(keep.sum()), int)
    z = case.mesh_order
    kmax = int(math.floor(fmax * L / case.carrier_hz + 1e-9))
    acc = np.zeros(kmax + 1, complex)
    best = np.zeros(kmax + 1)
    bl = np.zeros(kmax + 1, int)
    bm = np.zeros(kmax + 1, int)
    for i, li in enumerate(l):
        lo = math.ceil((1 - li * z) / L)
        hi = math.floor((kmax - li * z) / L)
        if hi < lo:
            continue
        ms = np.arange(lo, hi + 1)
        part = window_coefficients(ms, tw) * (np.exp(1j * ms[:, None] * (psi[None, :]
                                                                          - tw.angle))
                                              @ F[:, i])
        k = ms * L + li * z
        acc[k] += part
        a = np.abs(part)
        better = a > best[k]
        best[k[better]], bl[k[better]], bm[k[better]] = a[better], li, ms[better]
    ks = np.arange(1, kmax + 1)
    return ks, acc[1:], bl[1:], bm[1:]


def _name(stage, l, m, L, n_p):
    if l % L == 0:
        h = l // L
        return line_name(stage, h, int(m), n_p), "forced" if h == 0 else (
            "mesh" if m == 0 else "sideband")
    return (f"{stage} fault {l} x f_m/{L} {'+' if m >= 0 else '-'} {abs(m)} f_c", "fault")


def faulted_planetary_spectrum(gb, stage_index: int = 0, *, speed_rpm: float | None = None,
                               torque: float | None = None, fmax_hz: float | None = None,
                               mesh_damping_ratio: float | None = None, faults=None,
                               transducer=None, tol: float = 1e-3, rtol: float = 1e-11,
                               period_cycles: int | None = None) -> FaultedPlanetarySpectrum:
    """The ring-transducer lines of planetary stage ``stage_index`` with its faults.

    Parameters
    ----------
    gb : Gearbox
        Its ``[[faults]]`` on ``"<stage>.sun"``, ``"<stage>.ring"``, ``"<stage>.planet[k]"``.
    stage_index : int
    speed_rpm, torque, mesh_damping_ratio
        As :func:`validation.amm.planetary_simulate.planetary_load_case`.
    fmax_hz : float, optional
        Band (Hz); default 3.5 f_m.
    faults : sequence of (Fault, member, planet), optional
        Instead of the description's (:func:`models.gears.planetary_faults.stage_faults`);
        ``()`` gives the healthy stage through the same route.
    transducer : TransducerWindow, optional
    tol : float
        Line convergence required for ``success`` (relative to the strongest line).
    rtol : float
        Harmonic-balance tolerance.
    period_cycles : int, optional
        A multiple of the faults' ``L`` to analyse over instead (a check: the healthy stage
        over ``Z_s`` mesh cycles is the mesh-period analysis).

    Returns
    -------
    FaultedPlanetarySpectrum
    """
    t0 = time.perf_counter()
    stage = gb.planetary[stage_index]
    case = planetary_load_case(gb, stage_index, speed_rpm=speed_rpm, torque=torque,
                               mesh_damping_ratio=mesh_damping_ratio)
    if case.carrier_hz != 0 and case.mesh_order is None:
        raise ValueError(f"planetary[{stage_index}].held: {stage.held!r}; expected a held ring "
                         "or carrier (the fixed-transducer spectrum)")
    fl = stage_faults(gb, stage_index) if faults is None else tuple(faults)
    sun_drives = case.input_member == "sun"
    L, pulses = fault_pulses(case.model, stage, fl, sun_drives)
    if period_cycles is not None:
        if int(period_cycles) < 1 or int(period_cycles) % L:
            raise ValueError(f"period_cycles = {period_cycles!r}: expected a multiple of the "
                             f"faults' period {L} (mesh cycles)")
        pulses = [dataclasses.replace(pu, start=pu.start + r * L, end=pu.end + r * L)
                  for r in range(int(period_cycles) // L) for pu in pulses]
        L = int(period_cycles)
    tw = transducer or transducer_window(stage, case)
    fmax = float(fmax_hz) if fmax_hz is not None else 3.5 * case.mesh_hz
    f0 = case.mesh_hz / L
    H = int(math.ceil(fmax / f0)) + 4 * L
    h_cap = 4 * H  # the lines near the band's top converge ~1/H^2 (the mesh force is the
    # stiffness series times the deflection series, both truncated): raise H until they agree

    def solve(hh):
        ll, F, rr = faulted_ring_forces(case, pulses, L, hh, rtol)
        return _lines(case, tw, ll, F, L, fmax), rr

    prev = solve(H)
    while True:
        cur = solve(H + 4 * L)
        amp = 2 * np.abs(cur[0][1])
        change = float(np.abs(amp - 2 * np.abs(prev[0][1])).max() / max(amp.max(), 1e-300))
        if change <= tol or H + 8 * L > h_cap or not (cur[1].success and prev[1].success):
            break
        H, prev = H + 4 * L, cur
    (ks, tot, bl, bm), res = cur
    ok = bool(res.success and prev[1].success and change <= tol)
    unit = case.carrier_hz / L if case.carrier_hz else f0
    freqs = ks * unit
    named = [_name(stage.name, int(a), int(b), L, case.planet_count) for a, b in zip(bl, bm,
                                                                                  strict=True)]
    _, kins = train_speed_ratios(gb)
    kin = kins[stage_index]
    f_motor = float(gb.operating.speed_rpm if speed_rpm is None else speed_rpm) / 60.0
    ff = {k: float(getattr(kin, k)) * f_motor for k in ("sun_fault", "planet_fault",
                                                        "planet_fault_both", "ring_fault")}
    what = ", ".join(f"{f.type} on {f.gear} tooth {f.tooth}" for f, _, _ in fl) or "healthy"
    msg = (f"periodic steady state in the carrier frame over the exact long period L = {L} "
           f"mesh cycles ({L / case.mesh_hz:.6g} s; {what}) by low-rank harmonic balance, H = "
           f"{H + 4 * L} harmonics of f_m/L (line change {change:.1e} from H = {H}); "
           f"transducer Hann {math.degrees(tw.width):.4g} deg at "
           f"{math.degrees(tw.angle):.4g} deg, {tw.direction}; signal: windowed ring-mesh "
           f"force (N); {mesh_damping_note(stage, f'planetary[{stage_index}]')}")
    sidebands: dict = {}
    return FaultedPlanetarySpectrum(
        stage.name, stage.ring.transducer.name if stage.ring.transducer else "transducer",
        np.asarray(freqs, float), amp, np.asarray(ks, int), tuple(n for n, _ in named),
        tuple(k for _, k in named), float(case.carrier_hz), float(case.mesh_hz),
        float(case.planet_count * case.carrier_hz), case.planet_count, int(stage.ring.teeth),
        sidebands, change, ok, msg, time.perf_counter() - t0,
        {"fault_frequencies_hz": ff, "fundamental_hz": f0, "harmonics": H + 4 * L,
         "residual": float(res.residual), "faults": what},
        period_cycles=L, period_s=L / case.mesh_hz)
