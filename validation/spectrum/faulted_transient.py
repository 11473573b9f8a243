"""The transient (from-rest) spectrum of a faulted gearbox: forced lines plus free lines
over the long fault period.

As the healthy ``transient`` excitation (:mod:`validation.spectrum.healthy`): the response from rest
(or from the static deflection, ``initial="static"``) with the load applied at ``t = 0`` is
the periodic steady state plus the free response from ``y0 - y_p(0)``.  On a faulted
gearbox the period is the long one (``1 / f0``, f0 the fault fundamental of
:func:`validation.faults.steady.long_fundamental_hz`, 5.7 Hz for a crack on gear 1 of the testbed
at 1710 rpm), so

* route ``"knots"`` (the default unless a transmission-error fault sits on a mesh whose
  stiffness is a series, which the knot route refuses): the
  stiffness kept exact (the periodic linear interpolant of the tabulated, faulted mesh
  stiffness on the knot grid of :mod:`validation.spectrum.faulted_knots`): the steady state and its
  lines from :func:`validation.spectrum.faulted_knots.knot_spectrum` (full model), the free lines
  from :func:`floquet.longperiod.localmodal.local_fault_transient` on the model reduced to
  ``cutoff_hz`` (default ``2 fmax``, plus the static correction on the mesh directions and
  the load), started from ``y0 - y_p(0)`` with ``y_p(0)`` that reduced system's own
  periodic steady state at the first knot (:func:`floquet.longperiod.localforced.
  local_periodic_response`, no Fourier sum); a mesh force's lines ``k(t) u + c u'``
  with ``k u`` the convolution of ``k``'s exact coefficients and ``u``'s lines
  (:func:`_knot_free`).  Measured on the testbed
  default model (1 mm crack on gear 1, 1710 rpm, 5 kHz, default sensors), side by side in
  one run, three runs at load ~2: 8.9-9.2 s against 66-119 s for the series route (7-13x;
  free lines 3.2 s against 62 s), the same modes left out, every line the same within
  1.6e-6 of the sensor's strongest (the free lines' estimates 1.6e-7 and 1.5e-9;
  tests/test_localmodal.py checks it against the from-rest record and against the series
  route);
* route ``"series"``: the steady state and its lines are the faulted ``load`` route's
  (:func:`validation.spectrum.faulted.faulted_spectrum`: low-rank harmonic balance on the
  full AMM model, origins and kinds as there);
  the free lines come from the Floquet modes over the long period
  (:func:`floquet.longperiod.modal.long_period_transient`: the monodromy of the AMM model's
  periodic system over ``1 / f0``, integrated in sub-intervals in mean-system modal
  coordinates, the sensor rows of the Floquet solutions sampled and FFT'd), on the model
  reduced as the healthy route reduces it (mean-system modes below ``cutoff_hz``, default
  ``2 fmax``, plus the static correction of the meshes' coupling and the load,
  :func:`floquet.reduction.reduce_modal`), with the stiffness series over the same
  frequency span as the healthy route's (``n_harmonics`` of the healthy fundamental,
  written in harmonics of f0).

A free line: frequency ``|f_k + j f0|``, amplitude ``2 |a|`` at ``t = 0``, decay rate, origin
``"basis mode 5"`` (j = 0, kind ``basis``) or ``"mode 5 + 32 f0"`` (kind ``sideband``; f0 the
long fundamental, so the healthy ``mode 5 + 1 f0`` of a 182.4 Hz gearbox is
``mode 5 + 32 f0`` here), ``mode`` numbered by ascending frequency over all modes of the
mean system, the left-out ones included (so the numbers do not shift when a mode is left
out).  Exponents are unfolded on the mean system's eigenvalues (the ``"mean"`` convention).

Left out and named in the message: the modes whose multiplier over the long period falls
below round-off of the largest (damped by about 31 f0 1/s more than the least damped
mode: ~180 1/s at 5.7 Hz), and those whose lines change by more than ``tol`` times the
sensor's strongest line between the two runs (series: integration tolerances; knots:
collocation nodes and every other sample).  ``success`` when the
steady state meets its tolerance, both integrations succeeded and the sampling does not
alias; the left-out modes do not make it fail (their lines are not reported, not
reported wrong).  On the testbed (1 mm crack on gear 1, 1710 rpm, 5 kHz band) 12 of the
40 mode pairs of the reduced model are left out, 8 of them in the band (2709-3405 Hz,
207-333 1/s); they would need the exponents without the product over the long period
(a periodic Schur decomposition of the sub-interval propagators, or Hill in low-rank
form), not available here.

Accuracy (tests/test_spectrum_faulted_transient.py, 17-DOF model, 1 mm crack, 2 kHz band):
against a least-squares fit of a from-rest record (Magnus on the exact interpolated
stiffness, :mod:`validation.faults.record`) the strongest free lines and fault sidebands
agree within 1e-6 of the strongest line for the slowly decaying modes and 2e-4..5e-4 for
the 907 and 934 Hz modes, all within the fit's standard errors; the fit's residual and
those differences are the stiffness content above the prediction's span (4 kHz there:
the fault sidebands move by 0.2 %, 1e-6 of the strongest line, from a 4 to an 8 kHz span;
``stiffness_span_hz`` of :func:`faulted_transient_model`).  The integration estimate
(``details["free_error_estimate"]``) is far below that (1e-10).  ``y_p(0)`` is the steady
state's Fourier sum at ``t = 0`` (see :func:`initial_offset`).
"""

from __future__ import annotations

import math
import time

import numpy as np

from floquet.longperiod.localforced import local_periodic_response
from floquet.longperiod.localmodal import local_fault_transient
from floquet.longperiod.modal import long_period_transient
from floquet.modal import Outputs
from floquet.reduction import reduce_modal
from models.sensors import amm_outputs
from validation.amm.simulate import static_state
from validation.faults.steady import long_fundamental_hz, long_period_system, stiffness_series
from validation.spectrum.faulted import faulted_spectrum
from validation.spectrum.faulted_knots import (
    forcing_options,
    knot_load_system,
    knot_spectrum,
    knots_applicable,
)
from validation.spectrum.lines import SensorSpectrum, SpectrumResult, free_lines

__all__ = ["faulted_transient_spectrum", "faulted_transient_model", "initial_offset"]


def _outputs(amm, sel, f0: float, n_harmonics: int, housing_mass_kg: float):
    """Output rows (floquet.modal.Outputs) of the sensors on the full AMM state, mesh forces
    with the faulted stiffness series (harmonics of the long f0)."""
    n = amm.n
    p = len(sel)
    rows = {0: np.zeros((p, 2 * n), complex)}
    deriv = np.zeros(p, int)
    other = [s for s in sel if s.kind != "mesh_force"]
    if other:
        out = amm_outputs(amm, [s.name for s in other], 1, housing_mass_kg)
        R = np.asarray(out.rows[0])
        for r, s in enumerate(other):
            rows[0][sel.index(s)] = R[r]
            deriv[sel.index(s)] = int(out.derivative[r])
    if any(s.kind == "mesh_force" for s in sel):
        mean, c = stiffness_series(amm, n_harmonics, f0)
        for i, s in enumerate(sel):
            if s.kind != "mesh_force":
                continue
            m = s.index
            w = amm.W[m]
            rows[0][i, :n] = mean[m] * w
            rows[0][i, n:] = amm.mesh_damping[m] * w
            for j in np.flatnonzero(c[m, n_harmonics + 1:]) + 1:
                rows.setdefault(int(j), np.zeros((p, 2 * n), complex))
                rows[int(j)][i, :n] += c[m, n_harmonics + j] * w
    return Outputs.from_rows([s.name for s in sel], rows, deriv, [s.unit for s in sel])


def faulted_transient_model(amm, sel, fmax_hz: float, housing_mass_kg: float,
                            cutoff_hz: float | None = -1.0,
                            stiffness_span_hz: float | None = None):
    """The periodic system over the long period, reduced, with its outputs.

    Returns ``(system, outputs, basis, info)``: ``x = basis @ q`` (identity when not
    reduced), the outputs on the reduced state, and a dict (stiffness harmonics, the
    reduction's sizes or None).  ``stiffness_span_hz``: the stiffness series up to this
    frequency instead of the healthy route's span."""
    f0 = long_fundamental_hz(amm)
    f0_h = float(amm.fundamental_hz)
    hmax = int(max(amm.harmonics))
    # the healthy route's stiffness span: n_harmonics of the healthy fundamental
    H_h = min(400, max(4 * hmax, int(math.ceil(2 * fmax_hz / f0_h))))
    Hs = int(round((H_h * f0_h if stiffness_span_hz is None else stiffness_span_hz) / f0))
    system = long_period_system(amm, n_harmonics=Hs)
    outputs = _outputs(amm, sel, f0, Hs, housing_mass_kg)
    n = amm.n
    basis = np.eye(n)
    red = None
    if cutoff_hz is not None:
        cut = 2.0 * fmax_hz if cutoff_hz == -1.0 else float(cutoff_hz)
        rs = reduce_modal(system, cut, loads=amm.f[:, None])
        if np.isfinite(rs.dropped_min_hz):
            basis = rs.basis
            r = basis.shape[1]
            TT = np.zeros((2 * n, 2 * r))
            TT[:n, :r] = basis
            TT[n:, r:] = basis
            outputs = Outputs.from_rows(outputs.names, {j: np.asarray(v) @ TT
                                                        for j, v in outputs.rows.items()},
                                        outputs.derivative, outputs.units)
            system = rs.system
            red = {"cutoff_hz": float(cut), "kept_modes": rs.n_modes,
                   "static_vectors": rs.n_static, "lowest_dropped_hz": rs.dropped_min_hz,
                   "reduced_dof": int(r), "full_dof": int(n)}
    return system, outputs, basis, {"stiffness_harmonics": Hs,
                                    "stiffness_span_hz": Hs * f0, "reduction": red}


def initial_offset(amm, resp, basis, initial: str) -> np.ndarray:
    """``y0 - y_p(0)`` on the reduced state ``[q, q']`` (``q = basis^+ x``, M-weighted).

    ``y_p(0)`` is the steady state's Fourier sum at ``t = 0``.  Next to a stiffness step
    (a cracked tooth entering contact near ``t = 0``) that sum converges slowly in the
    velocity (the testbed's 1 mm crack: the mesh velocity at ``t = 0`` moves by 9 %
    between 20 and 80 kHz), but that error is a kink of the mesh deflection: it projects
    on the mesh-dominated modes far above the band, which are damped below round-off over
    the long period and left out anyway (measured: the free lines of the small test model
    the same to 1e-13 with ``y_p`` from the 20 kHz sum at ``t = 0`` and from an exact
    integration to a smooth point of the period)."""
    n = amm.n
    y0 = np.zeros(2 * n)
    if initial == "static":
        y0[:n] = static_state(amm, amm.phases(0.0))
    xp = np.real(resp.X.sum(axis=0))
    vp = np.real((1j * resp.harmonics * resp.omega) @ resp.X)
    dx, dv = y0[:n] - xp, y0[n:] - vp
    G = basis.T @ amm.M @ basis
    proj = np.linalg.solve(G, basis.T @ amm.M)
    return np.concatenate([proj @ dx, proj @ dv])


def _knot_free(gb, sel, rpm: float, fmax_hz: float, modes_per_plane, basis,
               housing_mass_kg: float, cutoff_hz, initial: str, tol: float, nodes: int,
               forced_top):
    """The free lines on the knot route: the loaded faulted system of
    :func:`validation.spectrum.faulted_knots.knot_load_system` (reduced to ``cutoff_hz``, default
    ``2 fmax_hz``), its own periodic steady state at ``t = 0``
    (:func:`floquet.longperiod.localforced.local_periodic_response`, the stiffness exact), and
    :func:`floquet.longperiod.localmodal.local_fault_transient` from ``y0 - y_p(0)``; a mesh force
    ``k(t) u + c u'`` with the lines of ``k u`` the convolution of ``k``'s exact Fourier
    coefficients (the knot interpolant's) with those of ``u``.
    Returns ``(transient, info)``."""
    cut = None if cutoff_hz is None else (2.0 * fmax_hz if cutoff_hz == -1.0
                                          else float(cutoff_hz))
    system, load, B, amm, info = knot_load_system(gb, rpm, modes_per_plane, basis, cut)
    n, r = amm.n, B.shape[1]
    p = len(sel)
    R = np.zeros((p, 2 * r))
    deriv = np.zeros(p, int)
    other = [s for s in sel if s.kind != "mesh_force"]
    if other:
        out = amm_outputs(amm, [s.name for s in other], 1, housing_mass_kg)
        Ro = np.asarray(out.rows[0])
        if np.abs(Ro.imag).max(initial=0.0) > 0:
            raise ValueError("sensors: complex output rows are not supported on the knot "
                             "route")
        for i, s in enumerate(other):
            j = sel.index(s)
            R[j, :r] = Ro[i, :n].real @ B
            R[j, r:] = Ro[i, n:].real @ B
            deriv[j] = int(out.derivative[i])
    forces = [(sel.index(s), s.index, amm.W[s.index] @ B) for s in sel
              if s.kind == "mesh_force"]
    D = np.zeros((p, 2 * r))
    for j, m, wB in forces:
        R[j, r:] = amm.mesh_damping[m] * wB
        D[j, :r] = wB
    outputs = Outputs.from_rows([s.name for s in sel], R, deriv, [s.unit for s in sel])
    T = system.period
    N = system.knots

    def modulation(ll):
        """Fourier coefficients over the long period of each mesh force's stiffness: a
        knot mesh's interpolant exactly (sinc^2 times the knot values' DFT), a series
        mesh's from its values (band-limited)."""
        out = np.zeros((p, ll.size), complex)
        for j, m, _ in forces:
            name = gb.meshes[m].name
            mm = amm.mesh_models[m]
            if name in info["knot_meshes"]:
                vals = system.values[info["knot_meshes"].index(name)] + float(mm.mean)
                out[j] = np.sinc(ll / N) ** 2 * (np.fft.fft(vals) / N)[ll % N]
            else:
                Nf = 4 * ll.size
                t = np.arange(Nf) * (T / Nf)
                k = np.asarray(mm.value(t * float(amm.mesh_frequencies_hz[m])), float)
                out[j] = (np.fft.fft(k) / Nf)[ll % Nf]
        return out

    # the reduced system's own steady state at t = 0 (exact: the state at the first knot),
    # transmission-error forcing included
    ss = local_periodic_response(system, load, rows=np.eye(2 * r), nodes=nodes, tol=np.inf,
                                 max_harmonic=1,
                                 **forcing_options(info.get("transmission_error")))
    y0 = np.zeros(2 * r)
    if initial == "static":
        G = B.T @ amm.M @ B
        y0[:r] = np.linalg.solve(G, B.T @ amm.M @ static_state(amm, amm.phases(0.0)))
    mods = dict(modulated_rows=D, modulation=modulation) if forces else {}
    tr = local_fault_transient(system, y0 - ss.y[0], outputs, nodes=nodes, tol=tol,
                               fmax_hz=fmax_hz, scale=forced_top, **mods)
    red = None
    if cut:
        red = {"cutoff_hz": float(cut), "kept_modes": info["modes"],
               "static_vectors": info["static_correction"], "reduced_dof": int(r),
               "full_dof": int(info["full_n_dof"])}
    return tr, {"reduction": red, "n_dof": int(r), "full_n_dof": int(amm.n),
                "knots": info["knots"], "steady_state_at_0_s": ss.wall_time_s}


def _route(gb, route):
    """The route of the free lines: ``"knots"`` (default) unless the knot route does not
    take ``gb`` (:func:`validation.spectrum.faulted_knots.knots_applicable`: a transmission-error
    fault on a mesh whose stiffness is a series)."""
    if route is None:
        return "knots" if knots_applicable(gb) else "series"
    if route not in ("knots", "series"):
        raise ValueError(f"route = {route!r}: expected 'knots' or 'series'")
    return route


def _numbers(tr):
    """1-based number of each mode with Im >= 0, ascending frequency over all modes (the
    determined exponent's, else its mean-system eigenvalue's)."""
    lam = tr.lines.exponents
    key = np.where(np.isfinite(lam), lam, tr.reference)
    idx = [k for k in range(key.size) if key[k].imag >= 0]
    idx.sort(key=lambda k: key[k].imag)
    return {k: i + 1 for i, k in enumerate(idx)}, key


def _left_out_text(tr, numbers, key) -> str:
    parts = []
    why = {"underflow": "multiplier below round-off of the largest over the "
                        f"{2 * np.pi / tr.lines.omega:.4g} s period (strongly damped)",
           "inaccurate": f"lines changed by more than {tr.tol:g} of the strongest line "
                         "between the check and the reported run"}
    for kind in ("underflow", "inaccurate"):
        ks = sorted((k for k, s in enumerate(tr.status) if s == kind and k in numbers),
                    key=lambda k: numbers[k])
        if not ks:
            continue
        names = ", ".join(f"mode {numbers[k]} ({key[k].imag / (2 * np.pi):.1f} Hz, "
                          f"{-key[k].real:.0f} 1/s)" for k in ks)
        parts.append(f"{len(ks)} mode(s) left out, {why[kind]}: {names} (mean-system "
                     "frequency and decay rate)")
    return "; ".join(parts)


def faulted_transient_spectrum(gb, sel, rpm: float, fmax_hz: float, *,
                               modes_per_plane: int = 3, basis: str | None = None,
                               housing_mass_kg: float, min_relative: float = 1e-6,
                               max_frequency_hz: float | None = None, initial: str = "rest",
                               cutoff_hz: float | None = -1.0, rtol: float = 1e-6,
                               refine: float = 100.0, tol: float = 1e-5,
                               intervals: int = 64, route: str | None = None,
                               nodes: int = 3):
    """The transient spectrum of the faulted description ``gb`` at ``rpm``.

    Parameters
    ----------
    gb : Gearbox
        With ``[[faults]]``; its operating speed already ``rpm``.
    sel : tuple of models.sensors.Sensor
    rpm, fmax_hz : float
        Motor speed (rpm) and the band's upper end (Hz).
    modes_per_plane, basis : the AMM basis (default build_amm's)
    housing_mass_kg : float
    min_relative : float
        Lines below this fraction of a sensor's strongest line are left out.
    max_frequency_hz : float, optional
        Harmonic-balance truncation of the steady state (see
        :func:`validation.spectrum.faulted.faulted_spectrum`).
    initial : {"rest", "static"}
    cutoff_hz : float or None
        Modal truncation of the free part (default ``2 fmax_hz``; None: the full model).
    rtol, refine : float
        Integration tolerance of the first run of the long-period monodromy and the ratio
        to the second, reported one (:func:`floquet.longperiod.modal.long_period_transient`).
    tol : float
        Accepted change of a mode's lines between the two runs, relative to the sensor's
        strongest line.
    intervals : int
        Sub-intervals integrated side by side (series route).
    route : {"knots", "series"}, optional
        ``"knots"`` (default unless a transmission-error fault sits on a series-stiffness
        mesh): the steady state and the
        free lines with the stiffness exact on the knot intervals
        (:func:`validation.spectrum.faulted_knots.knot_spectrum`, :func:`_knot_free`);
        ``"series"``: the harmonic balance and the DOP853 monodromy of the truncated
        stiffness series (``rtol``, ``refine``, ``intervals``, ``max_frequency_hz``).
    nodes : int
        Collocation nodes of the knot route's check solve (the reported one ``+ 2``).

    Returns
    -------
    validation.spectrum.healthy.SpectrumResult
    """
    tic = time.perf_counter()
    sel = tuple(sel)
    route = _route(gb, route)
    if route == "knots":
        load = knot_spectrum(gb, sel, rpm, fmax_hz, modes_per_plane=modes_per_plane,
                             basis=basis, housing_mass_kg=housing_mass_kg, min_relative=0.0,
                             tol=tol)
        t_load = time.perf_counter() - tic
        tr, kinfo = _knot_free(gb, sel, rpm, fmax_hz, modes_per_plane, basis,
                               housing_mass_kg, cutoff_hz, initial, tol, nodes,
                               _forced_top(load, sel))
        extra = {"route": "faulted knot-interval steady state + knot-interval Floquet modes",
                 "reduction": kinfo["reduction"], "n_dof": kinfo["n_dof"],
                 "full_n_dof": kinfo["full_n_dof"], "knots": kinfo["knots"]}
    else:
        load, resp, amm = faulted_spectrum(gb, sel, rpm, fmax_hz,
                                           modes_per_plane=modes_per_plane, basis=basis,
                                           housing_mass_kg=housing_mass_kg, min_relative=0.0,
                                           max_frequency_hz=max_frequency_hz,
                                           return_response=True)
        t_load = time.perf_counter() - tic
        system, outputs, B, info = faulted_transient_model(amm, sel, fmax_hz,
                                                           housing_mass_kg, cutoff_hz)
        dy = initial_offset(amm, resp, B, initial)
        tr = long_period_transient(system, dy, outputs, rtol=rtol, refine=refine, tol=tol,
                                   intervals=intervals, fmax_hz=fmax_hz,
                                   scale=_forced_top(load, sel))
        extra = {"route": "faulted low-rank harmonic balance + long-period Floquet modes",
                 "stiffness_harmonics": info["stiffness_harmonics"],
                 "stiffness_span_hz": info["stiffness_span_hz"],
                 "reduction": info["reduction"], "n_dof": int(system.n),
                 "full_n_dof": int(amm.n)}
    f0 = load.fundamental_hz
    numbers, key = _numbers(tr)
    sensors = _sensor_spectra(load, tr, sel, f0, fmax_hz, numbers, min_relative)
    basis_f = np.array([key[k].imag / (2 * np.pi) if np.isfinite(tr.lines.exponents[k])
                        else np.nan for k in sorted(numbers, key=numbers.get)])
    left = _left_out_text(tr, numbers, key)
    ok = bool(load.success and tr.success)
    msg = f"steady state: {load.message}; modes: {tr.message}" + (f"; {left}" if left else "")
    details = dict(load.details)
    details.update(extra)
    details.update({"initial": initial, "free_route": route, "modes_tail": tr.tail,
                    **_free_line_details(tr, sel, numbers),
                    "samples_per_period": tr.samples, "wall_time_s": time.perf_counter() - tic,
                    "steady_state_s": t_load, "modes_s": tr.wall_time_s,
                    "integration": tr.info})
    return SpectrumResult(rpm, f0, "transient", "amm", sensors, load.mesh_frequencies_hz,
                          basis_f, float(fmax_hz), ok, msg, details=details)


def _forced_top(load, sel) -> list:
    """Each sensor's strongest forced line (its unit; 0 without lines): the scale of the
    free lines' tolerance."""
    return [max((ln.amplitude for ln in load.sensors[s.name].lines), default=0.0)
            for s in sel]


def _sensor_spectra(load, tr, sel, f0: float, fmax_hz: float, numbers,
                    min_relative: float) -> dict:
    """Per sensor the forced lines of ``load`` plus the free lines of ``tr``, strongest
    first, those below ``min_relative`` of the strongest left out."""
    sensors = {}
    for i, s in enumerate(sel):
        lines = list(load.sensors[s.name].lines)
        lines += free_lines(tr.lines, i, s.unit, f0, fmax_hz, numbers)
        lines.sort(key=lambda ln: -ln.amplitude)
        if lines:
            top = lines[0].amplitude
            lines = [ln for ln in lines if ln.amplitude >= min_relative * top]
        sensors[s.name] = SensorSpectrum(s.name, s.unit, tuple(lines))
    return sensors


def _free_line_details(tr, sel, numbers) -> dict:
    """``free_error_estimate`` (per sensor, the estimate of the reported modes' lines
    relative to its strongest forced line; the left-out ones carry theirs too; NaN where no
    mode is reported) and ``left_out_modes`` (mode numbers per reason)."""
    reported = np.array(tr.status) == "ok"
    return {"free_error_estimate": {
        s.name: (float(np.max(tr.error_estimate[i, reported]) / tr.scale[i])
                 if tr.scale[i] > 0 else 0.0) if reported.any() else float("nan")
        for i, s in enumerate(sel)},
        "left_out_modes": {kind: [numbers[k] for k, st in enumerate(tr.status)
                                  if st == kind and k in numbers]
                           for kind in ("underflow", "inaccurate")}}
