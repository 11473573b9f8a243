"""The predicted spectrum per sensor: lines with amplitudes and origins, and the PSD.

:func:`predict_spectrum` builds the linear periodic model of a gearbox description (AMM by
default; the Exudyn models through :mod:`models.exudyn.sensors`) at one motor speed and
returns a :class:`SpectrumResult` with, per sensor (:mod:`models.sensors`), a list of
:class:`Line` (the documented layout a measurement comparison relies on):

``frequency_hz``, ``amplitude`` (peak amplitude of the real line, in ``unit``; PSD value for
noise peaks), ``unit``, ``origin`` (``"stage1 mesh x2"``, ``"7 f0"``, ``"basis mode 5"``,
``"mode 5 + 3 f0"``), ``kind`` (``"mesh"``, ``"forced"``, ``"basis"``, ``"sideband"``),
``mode`` (1-based basis mode, ascending frequency; None for forced lines), ``harmonic`` (of
the fundamental f0), ``decay_rate`` (1/s, 0 for forced lines).

Excitations:

``"load"``
    Periodic steady state under the load torque acting through the time-varying mesh
    stiffness (static transmission error excitation): harmonic balance
    (:func:`floquet.forced.periodic_response`, ``method="hbm"``); lines at ``j f0``.
``"transient"``
    The response from rest with the load applied at ``t = 0`` (or from the static
    deflection, ``initial="static"``): the forced lines above plus the free lines of every
    basis Floquet mode ``k`` and harmonic ``j`` at ``|f_k + j f0|`` with their initial
    amplitude and decay rate (:meth:`floquet.modal.FloquetModes.transient`, the
    monodromy route).
``"noise"``
    Stationary broadband force of one-sided PSD ``noise_psd`` (N^2/Hz) along each mesh's line
    of action (``noise_input="mesh"``) or at each bearing in Y and Z (``"bearing"``),
    mutually uncorrelated: the time-averaged output PSD (:func:`floquet.forced.output_psd`,
    modal HTF); lines are its peaks, labelled with the nearest free line.

The mesh stiffness enters as its Fourier series truncated at ``n_harmonics`` harmonics of
f0 (default: twice the band ``fmax``, at least four mesh harmonics); the figure
(:meth:`SpectrumResult.plot`) draws the lines at their amplitudes, over a simulated spectrum
when one is attached.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from floquet.resultstyle import Quantity, ResultStyle
from models.description.gearbox import Gearbox, with_value

__all__ = ["EXCITATIONS", "Line", "SensorSpectrum", "SpectrumInputError", "SpectrumResult",
           "predict_spectrum"]

EXCITATIONS = ("transient", "load", "noise")
NOISE_INPUTS = ("mesh", "bearing")


class SpectrumInputError(ValueError):
    """A bad argument of :func:`predict_spectrum`; the message names it."""


@dataclass(frozen=True)
class Line:
    """One predicted spectral line (see the module docstring for the fields)."""

    frequency_hz: float
    amplitude: float
    unit: str
    origin: str
    kind: str
    mode: int | None
    harmonic: int | None
    decay_rate: float = 0.0

    def to_dict(self) -> dict:
        return {"frequency_hz": float(self.frequency_hz), "amplitude": float(self.amplitude),
                "unit": self.unit, "origin": self.origin, "kind": self.kind,
                "mode": self.mode, "harmonic": self.harmonic,
                "decay_rate": float(self.decay_rate)}


@dataclass(frozen=True)
class SensorSpectrum:
    """Lines (strongest first) and optional PSD of one sensor.

    Attributes
    ----------
    name, unit : str
    lines : tuple of Line
    psd_frequency_hz, psd : ndarray or None
        One-sided PSD (``psd_unit``) on its frequency grid (noise excitation).
    psd_unit : str
    """

    name: str
    unit: str
    lines: tuple
    psd_frequency_hz: np.ndarray | None = None
    psd: np.ndarray | None = None
    psd_unit: str = ""

    def strongest(self, count: int = 15) -> tuple:
        return self.lines[:count]

    def to_dict(self) -> dict:
        d = {"unit": self.unit, "lines": [ln.to_dict() for ln in self.lines]}
        if self.psd is not None:
            d["psd"] = {"frequency_hz": self.psd_frequency_hz.tolist(),
                        "value": self.psd.tolist(), "unit": self.psd_unit}
        return d


@dataclass(frozen=True, repr=False)
class SpectrumResult(ResultStyle):
    """Predicted spectra of several sensors at one speed.

    In the project's result style (:mod:`floquet.resultstyle`): one-line repr, HTML table,
    ``to_dataframe`` (one row per line: sensor, frequency, amplitude, unit, kind, origin),
    ``save``/``load`` (NPZ; the lines and PSDs, not the simulated overlay) and ``plot``.

    Attributes
    ----------
    speed_rpm, fundamental_hz : float
    excitation : str
    model : str
    sensors : dict name -> SensorSpectrum
    mesh_frequencies_hz : dict mesh name -> Hz
    basis_frequencies_hz : ndarray
        Positive basis Floquet frequencies, ascending (mode k is entry k - 1; empty for the
        load excitation, which needs no modes).
    fmax_hz : float
    success : bool
    message : str
    simulated : dict name -> (f (m,), amplitude (m,)), optional
        Amplitude spectra of a simulation for the figure.
    details : dict
    """

    speed_rpm: float
    fundamental_hz: float
    excitation: str
    model: str
    sensors: dict
    mesh_frequencies_hz: dict
    basis_frequencies_hz: np.ndarray
    fmax_hz: float
    success: bool
    message: str
    simulated: dict = field(default_factory=dict)
    details: dict = field(default_factory=dict)

    # ------------------------------------------------ result style (floquet.resultstyle)
    def _summary(self) -> str:
        n = sum(len(s.lines) for s in self.sensors.values())
        return (f"{self.excitation} at {self.speed_rpm:g} rpm ({self.model}), "
                f"{len(self.sensors)} sensor(s), {n} lines up to {self.fmax_hz:g} Hz")

    def _line_arrays(self) -> dict:
        rows = [(nm, ln) for nm, s in self.sensors.items() for ln in s.lines]

        def col(fn, dtype=float):
            return np.array([fn(nm, ln) for nm, ln in rows], dtype=dtype)

        return {
            "sensor": col(lambda nm, ln: nm, str),
            "frequency_hz": col(lambda nm, ln: ln.frequency_hz),
            "amplitude": col(lambda nm, ln: ln.amplitude),
            "unit": col(lambda nm, ln: ln.unit, str),
            "origin": col(lambda nm, ln: ln.origin, str),
            "kind": col(lambda nm, ln: ln.kind, str),
            "mode": col(lambda nm, ln: np.nan if ln.mode is None else ln.mode),
            "harmonic": col(lambda nm, ln: np.nan if ln.harmonic is None else ln.harmonic),
            "decay_rate": col(lambda nm, ln: ln.decay_rate),
        }

    def _quantities(self) -> dict:
        a = self._line_arrays()
        units = {"frequency_hz": "Hz", "amplitude": "unit column", "decay_rate": "1/s"}
        q = {f"line.{k}": Quantity(v, units.get(k, "-"), f"per line: {k}")
             for k, v in a.items()}
        q["basis_frequencies_hz"] = Quantity(np.asarray(self.basis_frequencies_hz, float),
                                             "Hz", "positive basis Floquet frequencies")
        for nm, s in self.sensors.items():
            if s.psd is not None:
                q[f"psd.{nm}.frequency_hz"] = Quantity(np.asarray(s.psd_frequency_hz), "Hz")
                q[f"psd.{nm}.value"] = Quantity(np.asarray(s.psd), s.psd_unit)
        return q

    def _columns(self):
        a = self._line_arrays()
        units = {"frequency_hz": "Hz", "amplitude": "see unit", "decay_rate": "1/s"}
        return (("line", Quantity(np.arange(a["frequency_hz"].size), "-")),
                {k: Quantity(v, units.get(k, "-")) for k, v in a.items()})

    def _metadata(self) -> dict:
        return {"speed_rpm": float(self.speed_rpm), "fundamental_hz": float(self.fundamental_hz),
                "excitation": self.excitation, "model": self.model,
                "mesh_frequencies_hz": {k: float(v) for k, v in self.mesh_frequencies_hz.items()},
                "fmax_hz": float(self.fmax_hz), "success": bool(self.success),
                "message": self.message,
                "sensors": {nm: {"unit": s.unit, "psd_unit": s.psd_unit}
                            for nm, s in self.sensors.items()}}

    @classmethod
    def _from_saved(cls, arrays: dict, meta: dict):
        md = meta["metadata"]

        def opt_int(x):
            return None if not np.isfinite(x) else int(x)

        lines = {nm: [] for nm in md["sensors"]}
        for i in range(arrays["line.frequency_hz"].size):
            nm = str(arrays["line.sensor"][i])
            lines[nm].append(Line(float(arrays["line.frequency_hz"][i]),
                                  float(arrays["line.amplitude"][i]),
                                  str(arrays["line.unit"][i]), str(arrays["line.origin"][i]),
                                  str(arrays["line.kind"][i]),
                                  opt_int(arrays["line.mode"][i]),
                                  opt_int(arrays["line.harmonic"][i]),
                                  float(arrays["line.decay_rate"][i])))
        sensors = {}
        for nm, info in md["sensors"].items():
            fk, vk = f"psd.{nm}.frequency_hz", f"psd.{nm}.value"
            sensors[nm] = SensorSpectrum(nm, info["unit"], tuple(lines[nm]),
                                         arrays.get(fk), arrays.get(vk), info["psd_unit"])
        return cls(md["speed_rpm"], md["fundamental_hz"], md["excitation"], md["model"],
                   sensors, md["mesh_frequencies_hz"], arrays["basis_frequencies_hz"],
                   md["fmax_hz"], md["success"], md["message"])

    def to_dict(self) -> dict:
        """The JSON layout of ``gearbox-floquet spectrum --json``."""
        return {"speed_rpm": float(self.speed_rpm),
                "fundamental_hz": float(self.fundamental_hz),
                "excitation": self.excitation, "model": self.model,
                "mesh_frequencies_hz": {k: float(v) for k, v in self.mesh_frequencies_hz.items()},
                "basis_frequencies_hz": [float(f) for f in self.basis_frequencies_hz],
                "fmax_hz": float(self.fmax_hz), "success": bool(self.success),
                "message": self.message,
                "sensors": {k: s.to_dict() for k, s in self.sensors.items()}}

    def table(self, name: str, count: int = 15) -> str:
        """The strongest ``count`` lines of one sensor as an aligned text table."""
        s = self.sensors[name]
        head = f"{name} ({s.unit}), {self.excitation} at {self.speed_rpm:g} rpm"
        if self.excitation == "noise":
            head += " (PSD peaks)"
        rows = [f"{'f (Hz)':>10}  {'amplitude':>11}  {'kind':<8}  origin"]
        for ln in s.strongest(count):
            rows.append(f"{ln.frequency_hz:10.2f}  {ln.amplitude:11.4g}  {ln.kind:<8}  "
                        f"{ln.origin}")
        return "\n".join([head] + rows)

    def plot(self, path=None, sensors=None, fmax_hz: float | None = None,
             fmin_hz: float = 0.0):
        """Lines at their amplitudes (stems by kind) over the simulated spectrum if any,
        between ``fmin_hz`` and ``fmax_hz`` (default the band).

        Returns the figure, or the file name when ``path`` is given (PNG, atomic).
        """
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        names = list(self.sensors) if sensors is None else list(sensors)
        fmax = self.fmax_hz if fmax_hz is None else fmax_hz
        fig, axes = plt.subplots(len(names), 1, figsize=(9, 2.8 * len(names)), squeeze=False)
        colors = {"mesh": "C3", "forced": "C2", "basis": "C0", "sideband": "C1"}
        for ax, nm in zip(axes[:, 0], names, strict=True):
            s = self.sensors[nm]
            top = 0.0
            if self.excitation == "noise" and s.psd is not None:
                ax.semilogy(s.psd_frequency_hz, s.psd, "k-", lw=0.8, label="predicted PSD")
                ax.set_ylabel(f"PSD ({s.psd_unit})", fontsize=8)
                top = float(np.max(s.psd))
            else:
                sim = self.simulated.get(nm)
                if sim is not None:
                    f, a = sim
                    sel = (f <= fmax) & (f >= fmin_hz)
                    ax.semilogy(f[sel], np.maximum(a[sel], 1e-300), "k-", lw=0.5,
                                label=self.details.get("simulated_label",
                                                       "simulated (Hann)"))
                    top = float(a[sel].max(initial=0.0))
                seen = set()
                rec = self.details.get("simulated_record_s") if sim is not None else None
                tt = np.linspace(0.0, rec, 4001) if rec else None
                ww = np.hanning(tt.size) if rec else None
                for ln in s.lines:
                    if ln.frequency_hz > fmax or ln.frequency_hz < fmin_hz:
                        continue
                    amp = ln.amplitude
                    if rec and ln.decay_rate > 0:  # expected Hann amplitude over the record
                        amp *= float(np.sum(ww * np.exp(-ln.decay_rate * tt)) / ww.sum())
                    lab = ln.kind if ln.kind not in seen else None
                    seen.add(ln.kind)
                    ax.vlines(ln.frequency_hz, 1e-300, amp, color=colors[ln.kind],
                              lw=1.0, label=f"predicted {lab}" if lab else None)
                    ax.plot(ln.frequency_hz, amp, "o", ms=2.5, color=colors[ln.kind])
                    top = max(top, amp)
                if rec and any(ln.decay_rate > 0 for ln in s.lines):
                    ax.plot([], [], " ", label="(decaying lines: expected\nHann amplitude over "
                            f"the {rec:.2g} s record)")
                note = self.details.get("simulated_note")
                if sim is None and note:
                    ax.plot([], [], " ", label=note)
                ax.set_yscale("log")
                ax.set_ylabel(f"amplitude ({s.unit})", fontsize=8)
            if top > 0:
                ax.set_ylim(top * 1e-5, top * 3)
            ax.set_xlim(fmin_hz, fmax)
            ax.set_title(nm, fontsize=9)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
        axes[-1, 0].set_xlabel("frequency (Hz)")
        faults = self.details.get("faults")
        fig.suptitle(f"{self.model}: {self.excitation} spectrum at {self.speed_rpm:g} rpm "
                     f"(f0 = {self.fundamental_hz:.2f} Hz)"
                     + (f"; {'; '.join(faults)}" if faults else ""), fontsize=9)
        fig.tight_layout()
        if path is None:
            return fig
        from validation.figures import save

        return save(fig, Path(path))


# ---------------------------------------------------------------------------- building
def _check(gb, sensors, model, speed_rpm, excitation, noise_psd, noise_input, fmax_hz):
    from models.sensors import resolve
    from validation.analyses import MODELS

    if model not in MODELS:
        raise SpectrumInputError(f"model = {model!r}: expected one of {', '.join(MODELS)}")
    if excitation not in EXCITATIONS:
        raise SpectrumInputError(f"excitation = {excitation!r}: expected one of "
                                 f"{', '.join(EXCITATIONS)}")
    rpm = gb.operating.speed_rpm if speed_rpm is None else speed_rpm
    try:
        rpm = float(rpm)
    except (TypeError, ValueError):
        raise SpectrumInputError(f"speed_rpm = {speed_rpm!r}: expected a number") from None
    if not (rpm > 0 and math.isfinite(rpm)):
        raise SpectrumInputError(
            f"speed_rpm = {rpm:g}: expected a speed > 0 (the {excitation} excitation needs a "
            "rotating gearbox: at 0 rpm the mesh stiffness has no period and the load no "
            "parametric excitation)")
    if excitation == "noise":
        if noise_psd is None:
            raise SpectrumInputError("noise_psd = None: the noise excitation needs the "
                                     "one-sided force PSD in N^2/Hz (--noise-psd)")
        v = np.asarray(noise_psd, dtype=float)
        if v.ndim or not (v > 0 and np.isfinite(v)):
            raise SpectrumInputError(f"noise_psd = {noise_psd!r}: expected a PSD > 0 (N^2/Hz)")
        if noise_input not in NOISE_INPUTS:
            raise SpectrumInputError(f"noise_input = {noise_input!r}: expected one of "
                                     f"{', '.join(NOISE_INPUTS)}")
    if not (fmax_hz > 0 and math.isfinite(fmax_hz)):
        raise SpectrumInputError(f"fmax_hz = {fmax_hz!r}: expected a frequency > 0")
    names = default_sensors(gb) if not sensors else list(sensors)
    return rpm, resolve(gb, names)


def default_sensors(gb: Gearbox) -> list[str]:
    """Stage 1 mesh deflection and the housing acceleration (Z) at the bearing nearest to
    stage 1's driven gear."""
    m = gb.meshes[0]
    g = gb.gear(m.driven)
    bi = min((i for i, b in enumerate(gb.bearings) if b.shaft == g.shaft),
             key=lambda i: abs(gb.bearings[i].position - g.position))
    bname = gb.bearings[bi].name or f"bearing{bi}"
    return [f"{m.name}.deflection", f"{bname}.housing_acceleration_z"]


def _mesh_origin(j: int, mesh_names, mesh_h) -> tuple[str, str]:
    parts = [f"{nm} mesh x{j // h}" for nm, h in zip(mesh_names, mesh_h, strict=True)
             if j % h == 0]
    if parts:
        return " = ".join(parts), "mesh"
    return f"{j} f0", "forced"


def _forced_lines(h, coeffs, unit, f0, fmax, mesh_names, mesh_h):
    out = []
    for j, c in zip(h, coeffs, strict=True):
        if j <= 0 or j * f0 > fmax:
            continue
        origin, kind = _mesh_origin(int(j), mesh_names, mesh_h)
        out.append(Line(j * f0, 2 * abs(c), unit, origin, kind, None, int(j)))
    return out


def _free_lines(tl, i, unit, f0, fmax, mode_number):
    """One-sided free lines of output ``i`` from TransientLines ``tl``."""
    out = []
    ex = tl.exponents
    for k, lam in enumerate(ex):
        if not np.isfinite(lam) or lam.imag < 0 or k not in mode_number:
            continue
        num = mode_number[k]
        for jj, j in enumerate(tl.harmonics):
            a = tl.amplitude[i, k, jj]
            f = (lam.imag / (2 * np.pi)) + j * f0
            if lam.imag == 0 and j <= 0:
                continue
            if abs(f) > fmax or abs(f) == 0 or not np.isfinite(a):
                continue
            if j == 0:
                origin, kind = f"basis mode {num}", "basis"
            else:
                origin = f"mode {num} {'+' if j > 0 else '-'} {abs(int(j))} f0"
                kind = "sideband"
            out.append(Line(abs(f), 2 * abs(a), unit, origin, kind, num, int(j),
                            float(-lam.real)))
    return out


def _mode_numbers(exponents):
    """1-based number of each exponent with Im >= 0, ascending frequency."""
    idx = [k for k, lam in enumerate(exponents) if np.isfinite(lam) and lam.imag >= 0]
    idx.sort(key=lambda k: exponents[k].imag)
    return {k: i + 1 for i, k in enumerate(idx)}


@dataclass(frozen=True)
class _Model:
    system: object
    outputs: object
    load: np.ndarray
    n_state: int
    mesh_names: tuple
    mesh_h: tuple
    mesh_frequencies_hz: dict
    f0: float
    amm: object = None
    inputs: dict = field(default_factory=dict)


def _amm_model(gb, sensors, rpm, fmax, n_harmonics, modes_per_plane, basis,
               housing_mass_kg):
    from models.sensors import amm_outputs
    from validation.amm.model import build_amm

    kw = {} if basis is None else {"basis": basis}
    amm = build_amm(gb, modes_per_plane, fix_motor=gb.motor.drive == "speed",
                    speed_rpm=rpm, **kw)
    f0 = amm.fundamental_hz
    hmax = int(max(amm.harmonics))
    H = n_harmonics or min(400, max(4 * hmax, int(math.ceil(2 * fmax / f0))))
    system = amm.to_periodic_system(n_harmonics=H)
    outputs = amm_outputs(amm, [s.name for s in sensors], H, housing_mass_kg)
    n = amm.n
    inputs = {"mesh": amm.W.T.copy()}
    cols = []
    for i in range(len(gb.bearings)):
        kr, _ = amm.bearing_force_rows(i)
        b = gb.bearings[i]
        for d, k in enumerate((b.stiffness_y, b.stiffness_z)):
            cols.append(kr[d] / k)
    inputs["bearing"] = np.array(cols).T if cols else np.zeros((n, 0))
    return _Model(system, outputs, amm.f.copy(), 2 * n, amm.mesh_names,
                  tuple(int(h) for h in amm.harmonics),
                  dict(zip(amm.mesh_names, amm.mesh_frequencies_hz.tolist(), strict=True)),
                  f0, amm, inputs), H


def _reduce(mdl: _Model, cutoff_hz: float, noise_input: str | None):
    """Modal truncation with static correction (see :func:`predict_spectrum`).

    ``x = T q`` with ``T`` = the undamped modes of the mean system below ``cutoff_hz``
    (rigid-body ones included, mass-normalised) and the residual static response of the
    modes left out to the load, to each mesh's coupling vector (the parametric excitation
    acts through ``w_i w_i^T``) and to the noise inputs, M-orthonormalised against the kept
    modes.  Returns the reduced model and a dict of details (None when nothing is dropped).
    """
    from floquet.reduction import reduce_modal

    sysm = mdl.system
    n = sysm.n
    # the static correction covers the mesh coupling vectors (the time-varying part of K
    # and C), the static load and the noise inputs
    vecs = [mdl.load[:, None]]
    if noise_input is not None and mdl.inputs.get(noise_input) is not None:
        vecs.append(np.asarray(mdl.inputs[noise_input]).reshape(n, -1))
    rs = reduce_modal(sysm, cutoff_hz, loads=np.hstack(vecs))
    if not np.isfinite(rs.dropped_min_hz):
        return mdl, None
    T, red = rs.basis, rs.system
    r = T.shape[1]
    TT = np.zeros((2 * n, 2 * r))
    TT[:n, :r] = T
    TT[n:, r:] = T
    from floquet.modal import Outputs

    o = mdl.outputs
    outs = Outputs.from_rows(o.names, {j: np.asarray(v) @ TT for j, v in o.rows.items()},
                             o.derivative, o.units)
    inputs = {k: T.T @ v for k, v in mdl.inputs.items()}
    red_mdl = _Model(red, outs, T.T @ mdl.load, 2 * r, mdl.mesh_names, mdl.mesh_h,
                     mdl.mesh_frequencies_hz, mdl.f0, mdl.amm, inputs)
    return red_mdl, {"cutoff_hz": float(cutoff_hz), "kept_modes": rs.n_modes,
                     "static_vectors": rs.n_static,
                     "lowest_dropped_hz": rs.dropped_min_hz, "reduced_dof": int(r),
                     "full_dof": int(n)}


def predict_spectrum(gb: Gearbox, sensors=None, *, model: str = "amm",
                     speed_rpm: float | None = None, excitation: str = "load",
                     noise_psd: float | None = None, noise_input: str = "mesh",
                     fmax_hz: float = 5000.0, n_harmonics: int | None = None,
                     initial: str = "rest", min_relative: float = 1e-6,
                     housing_mass_kg: float | None = None, modes_per_plane: int = 3,
                     basis: str | None = None, elements_per_shaft: int = 4,
                     psd_resolution_hz: float | None = None,
                     cutoff_hz: float | None = -1.0,
                     fault_max_frequency_hz: float | None = None,
                     fault_route: str = "auto") -> SpectrumResult:
    """Predicted lines (and PSD) per sensor; see the module docstring.

    Parameters
    ----------
    gb : Gearbox
    sensors : sequence of str, optional
        Sensor names (:func:`models.sensors.sensor_names`); default :func:`default_sensors`.
    model : {"amm", "exudyn-modal", "exudyn-beam"}
    speed_rpm : float, optional
        Motor speed (> 0); default the description's.
    excitation : {"load", "transient", "noise"}
    noise_psd : float
        One-sided force PSD (N^2/Hz) of each noise input (noise excitation).
    noise_input : {"mesh", "bearing"}
    fmax_hz : float
        Upper end of the band (Hz).
    n_harmonics : int, optional
        Harmonics of f0 kept in the mesh stiffness series.
    initial : {"rest", "static"}
        Initial state of the transient excitation.
    min_relative : float
        Lines below this fraction of a sensor's strongest line are left out.
    housing_mass_kg : float, optional
        Effective housing mass (:data:`models.sensors.HOUSING_MASS_KG`).
    modes_per_plane, basis : AMM / Exudyn modal basis (default: build_amm's).
    elements_per_shaft : int
        Beam mesh of ``exudyn-beam``.
    psd_resolution_hz : float, optional
        PSD grid spacing (default f0 / 20).
    cutoff_hz : float or None
        Modal truncation of the model before the Floquet analysis: modes of the mean
        system above ``cutoff_hz`` are replaced by their static response to the load, the
        mesh coupling and the noise inputs (default ``2 fmax_hz``; None: the full model).
        The modes far above the band cost the analysis most of its time (the monodromy
        steps with the highest frequency) and add only their quasi-static part below it;
        ``details["reduction"]`` says what was kept.  Measured on the testbed (63 DOF,
        transient from the static deflection, 5 kHz band): cutoff 10 kHz (40 DOF) against
        20 kHz (54 DOF), the strongest 15 lines agree within 7e-4 (housing acceleration)
        and 2e-5 (mesh deflection); 16 s against 59 s on a loaded 2-core machine.
    fault_max_frequency_hz : float, optional
        With ``[[faults]]``: the harmonic-balance truncation (Hz) of the long-period route
        (:mod:`validation.spectrum.faulted`; default ``max(4 fmax_hz, 20 kHz)``).  That
        route answers the ``load`` excitation on the AMM model only (no modal reduction:
        ``cutoff_hz`` does not apply) and the ``transient`` one (its free part on the
        model reduced at ``cutoff_hz``,
        :mod:`validation.spectrum.faulted_transient`); ``noise`` raises
        :class:`SpectrumInputError`.
    fault_route : {"auto", "harmonic-balance", "knots"}
        With ``[[faults]]`` and the ``load`` excitation: the long-period steady state by
        the harmonic balance or with the stiffness kept exact in time; ``"auto"``
        (default) takes the knots for tabulated (potential-energy) stiffness
        (:func:`validation.spectrum.faulted.faulted_spectrum`)
        (:mod:`validation.spectrum.faulted_knots`: faster and more accurate on tabulated,
        potential-energy stiffness; transmission errors only on tabulated meshes).
        With the ``transient`` excitation: ``"knots"`` or ``"harmonic-balance"`` (the
        series route) of :func:`validation.spectrum.faulted_transient.
        faulted_transient_spectrum`; ``"auto"`` its default.

    Returns
    -------
    SpectrumResult

    Raises
    ------
    SpectrumInputError, models.sensors.SensorError
        Bad input (one line naming the field).
    """
    from floquet.forced import output_psd, periodic_response
    from floquet.modal import floquet_modes
    from models.sensors import HOUSING_MASS_KG

    rpm, sel = _check(gb, sensors, model, speed_rpm, excitation, noise_psd, noise_input,
                      fmax_hz)
    if initial not in ("rest", "static"):
        raise SpectrumInputError(f"initial = {initial!r}: expected 'rest' or 'static'")
    hm = HOUSING_MASS_KG if housing_mass_kg is None else float(housing_mass_kg)
    gb_r = with_value(gb, "operating.speed_rpm", rpm) if gb.operating.profile is None else gb
    if getattr(gb, "faults", ()):  # revolution-periodic: the long-period route
        from validation.spectrum.faulted import faulted_spectrum, unsupported

        why = unsupported(gb, model, excitation)
        if why:
            raise SpectrumInputError(why)
        if fault_route not in ("auto", "harmonic-balance", "knots"):
            raise SpectrumInputError(f"fault_route = {fault_route!r}: expected 'auto', "
                                     "'harmonic-balance' or 'knots'")
        if excitation == "transient":  # + the free lines over the long period
            from validation.spectrum.faulted_transient import faulted_transient_spectrum

            return faulted_transient_spectrum(
                gb_r, sel, rpm, fmax_hz, modes_per_plane=modes_per_plane, basis=basis,
                housing_mass_kg=hm, min_relative=min_relative,
                max_frequency_hz=fault_max_frequency_hz, initial=initial,
                cutoff_hz=cutoff_hz,
                route={"auto": None, "harmonic-balance": "series"}.get(fault_route,
                                                                       fault_route))
        return faulted_spectrum(gb_r, sel, rpm, fmax_hz, modes_per_plane=modes_per_plane,
                                basis=basis, housing_mass_kg=hm, min_relative=min_relative,
                                max_frequency_hz=fault_max_frequency_hz, route=fault_route)
    if model == "amm":
        mdl, H = _amm_model(gb_r, sel, rpm, fmax_hz, n_harmonics, modes_per_plane, basis, hm)
    else:
        from models.exudyn.sensors import exudyn_spectrum_model

        fields, H = exudyn_spectrum_model(gb_r, sel, model, rpm, fmax_hz, n_harmonics,
                                          modes_per_plane, basis, elements_per_shaft, hm)
        mdl = _Model(**fields)
    if cutoff_hz is not None:
        cut = 2.0 * fmax_hz if cutoff_hz == -1.0 else float(cutoff_hz)
        if not cut > 0:
            raise SpectrumInputError(f"cutoff_hz = {cutoff_hz!r}: expected a frequency > 0 "
                                     "or None")
        mdl, red = _reduce(mdl, cut, noise_input if excitation == "noise" else None)
    else:
        red = None
    f0 = mdl.f0
    msgs = []
    ok = True
    lines = {s.name: [] for s in sel}
    psd = {}
    basis_f = np.zeros(0)
    details = {"stiffness_harmonics": H, "n_dof": mdl.system.n, "reduction": red}
    if excitation in ("load", "transient"):
        ss = periodic_response(mdl.system, mdl.load, "hbm")
        ok &= ss.success
        msgs.append(f"steady state: {ss.message}")
        details["steady_state_error"] = ss.error_estimate
        h, Yo = ss.outputs(mdl.outputs)
        for i, s in enumerate(sel):
            lines[s.name] += _forced_lines(h, Yo[:, i], s.unit, f0, fmax_hz, mdl.mesh_names,
                                           mdl.mesh_h)
    if excitation in ("transient", "noise"):
        modes = floquet_modes(mdl.system)
        ok &= modes.success
        msgs.append(f"modes: {modes.message}")
        numbers = _mode_numbers(modes.exponents)
        basis_f = np.sort(np.array([modes.exponents[k].imag for k in numbers])) / (2 * np.pi)
        details["modes_tail"] = modes.tail
    if excitation == "transient":
        n = mdl.system.n
        y0 = np.zeros(2 * n)
        if initial == "static":
            y0[:n] = _static(mdl.system, mdl.load)
        yp0 = ss.at(0.0)[0]
        tl = modes.transient(y0 - yp0, mdl.outputs)
        for i, s in enumerate(sel):
            lines[s.name] += _free_lines(tl, i, s.unit, f0, fmax_hz, numbers)
    if excitation == "noise":
        B = mdl.inputs.get(noise_input)
        if B is None or B.shape[1] == 0:
            raise SpectrumInputError(f"noise_input = {noise_input!r}: the model has no such "
                                     "inputs")
        df = psd_resolution_hz or f0 / 20
        fgrid = np.arange(df, fmax_hz + df / 2, df)
        orders = range(-max(8, 2 * max(mdl.mesh_h)), max(8, 2 * max(mdl.mesh_h)) + 1)
        P = output_psd(modes, B, mdl.outputs, float(noise_psd), fgrid, orders)
        n = mdl.system.n
        weights = {s.name: [] for s in sel}
        for col in B.T:  # impulse response of each input: energy of each free line
            y0 = np.concatenate([np.zeros(n), np.linalg.solve(mdl.system.M, col)])
            tl = modes.transient(y0, mdl.outputs)
            for i, s in enumerate(sel):
                for ln in _free_lines(tl, i, s.unit, f0, fmax_hz, numbers):
                    weights[s.name].append((ln.frequency_hz, ln.amplitude ** 2 / max(
                        ln.decay_rate, 1e-300), ln.mode, ln.harmonic))
        for i, s in enumerate(sel):
            psd[s.name] = (fgrid, P.value[:, i], P.units[i])
            lines[s.name] = _psd_peaks(fgrid, P.value[:, i], P.units[i], weights[s.name])
    out = {}
    for s in sel:
        ls = sorted(lines[s.name], key=lambda ln: -ln.amplitude)
        if ls:
            top = ls[0].amplitude
            ls = [ln for ln in ls if ln.amplitude >= min_relative * top]
        pf = psd.get(s.name)
        out[s.name] = SensorSpectrum(s.name, s.unit, tuple(ls),
                                     None if pf is None else pf[0],
                                     None if pf is None else pf[1],
                                     "" if pf is None else pf[2])
    return SpectrumResult(rpm, f0, excitation, model, out, mdl.mesh_frequencies_hz, basis_f,
                          float(fmax_hz), bool(ok), "; ".join(msgs), details=details)


def _static(system, f):
    """Static deflection at phase 0 (elastic part; rigid-body coordinates 0)."""
    from floquet import split_rigid_body

    sp = split_rigid_body(system)
    E = sp.E
    K = E.T @ system.K_at(0.0) @ E
    return E @ np.linalg.solve(K, E.T @ f)


def _psd_peaks(f, S, unit, weights):
    """Peaks of a PSD, each labelled with the free line of largest energy within two grid
    steps: ``weights`` = list of (frequency_hz, energy, mode, harmonic) of the impulse
    response lines of the sensor (energy ``|a|^2 / (2 decay)``)."""
    import scipy.signal

    idx, _ = scipy.signal.find_peaks(np.log(np.maximum(S, 1e-300)), prominence=np.log(1.25))
    df = f[1] - f[0] if f.size > 1 else 1.0
    wf = np.array([w[0] for w in weights]) if weights else np.zeros(0)
    we = np.array([w[1] for w in weights]) if weights else np.zeros(0)
    out = []
    for i in idx:
        near = np.flatnonzero(np.abs(wf - f[i]) <= 2 * df)
        if near.size == 0:
            out.append(Line(float(f[i]), float(S[i]), unit, "PSD peak", "forced", None, None))
            continue
        _, _, num, j = weights[int(near[np.argmax(we[near])])]
        origin = f"basis mode {num}" if j == 0 else \
            f"mode {num} {'+' if j > 0 else '-'} {abs(j)} f0"
        out.append(Line(float(f[i]), float(S[i]), unit, f"PSD peak at {origin}",
                        "basis" if j == 0 else "sideband", num, j))
    return out


def simulated_spectra(gb: Gearbox, result: SpectrumResult, duration_s: float = 0.5,
                      sample_rate_hz: float = 20000.0, modes_per_plane: int = 3,
                      basis: str | None = None) -> SpectrumResult:
    """The result with amplitude spectra (Hann) of an AMM time simulation attached.

    Transient: from rest (the whole record); load: from the static deflection, the second
    half of the record (transients left to decay over the first).  Rows are the
    prediction's (harmonic-0 part); mesh forces come from the simulator (backlash
    included); acceleration spectra are ``2 pi f`` times the velocity spectra.
    """
    from dataclasses import replace

    from models.sensors import amm_outputs
    from validation.amm.model import build_amm
    from validation.amm.simulate import simulate
    from validation.spectrum.sampled import amplitude_spectrum

    if result.excitation == "noise":
        return result
    if getattr(gb, "faults", ()):  # revolution-periodic: not this record length / window
        return replace(result, details={
            **result.details, "simulated_note": "no simulated overlay on a faulted gearbox\n"
            "(validation.faults.integration;\nV6 report)"})
    kw = {} if basis is None else {"basis": basis}
    gb_r = with_value(gb, "operating.speed_rpm", result.speed_rpm)
    amm = build_amm(gb_r, modes_per_plane, fix_motor=gb_r.motor.drive == "speed", **kw)
    init = "rest" if result.excitation == "transient" else "static"
    res = simulate(amm, duration_s, dt_out=1.0 / sample_rate_hz, initial=init)
    keep = slice(None) if init == "rest" else slice(res.t.size // 2, None)
    names = list(result.sensors)
    out = amm_outputs(amm, names, 1)
    n = amm.n
    C0 = np.asarray(out.rows[0]).real
    sim = {}
    for i, nm in enumerate(names):
        if nm.endswith(".force") and nm[:-6] in amm.mesh_names:
            x = res.f_mesh[:, amm.mesh_names.index(nm[:-6])]
        else:
            x = res.x @ C0[i, :n] + res.v @ C0[i, n:]
        s = amplitude_spectrum(x[keep], sample_rate_hz)
        a = s.amplitude * (2 * np.pi * s.f) ** int(out.derivative[i])
        sim[nm] = (s.f, a)
    return replace(result, simulated=sim, details={**result.details,
                                                   "simulated_s": duration_s,
                                                   "simulated_record_s":
                                                   float(res.t[keep][-1] - res.t[keep][0])})
