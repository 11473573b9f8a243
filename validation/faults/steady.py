"""Faulted (revolution-periodic) AMM gearboxes over the long common period.

A fault on a gear of ``z`` teeth makes its mesh stiffness periodic over ``z`` mesh cycles
(:class:`models.gears.faults.RevolutionStiffness`).  The common fundamental of the model is then
``gcd(f_mesh_i / cycles_i)`` (:func:`long_fundamental_hz`; 5.7 Hz for a fault on gear 1 of
the testbed at 1710 rpm).  This module gives, for an :class:`validation.amm.model.AMMModel`:

* :func:`stiffness_series` -- the mean stiffness and the Fourier coefficients of each mesh's
  stiffness variation in harmonics of the long fundamental (exact coefficients of the
  interpolated/closed-form models);
* :func:`long_period_system` -- a :class:`floquet.PeriodicSystem` over the long period;
* :func:`steady_state` -- the periodic response to the static load by the low-rank harmonic
  balance of :func:`floquet.longperiod.harmonic.lowrank_periodic_response` (meshes in contact, no
  backlash; the linear in-contact model of :mod:`validation.amm.model`);
* :func:`housing_acceleration_rows` -- the sensor used for diagnosis data: the force a
  bearing transmits to the housing divided by a housing mass (a proxy of the housing
  acceleration, m/s^2: the housing as a rigid mass, no housing modes).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from floquet import PeriodicSystem
from floquet.longperiod.harmonic import lowrank_periodic_response
from floquet.period import common_fundamental
from floquet.resultstyle import ResultFields
from models.description.gearbox import gearbox_from_dict, gearbox_to_dict
from models.gears.faults import SAMPLES_PER_CYCLE, mesh_period_cycles, transmission_error
from models.gears.geometry import shaft_speeds_hz
from validation.amm.model import build_amm

__all__ = [
    "HOUSING_MASS",
    "long_fundamental_hz",
    "stiffness_series",
    "long_period_system",
    "steady_state",
    "transmission_error_load",
    "transmission_error_force",
    "housing_acceleration_rows",
    "nearest_bearing",
    "diagnosis_gearbox",
    "HousingSignal",
    "housing_signal",
    "with_noise",
]

#: Housing mass (kg) of the acceleration proxy F_bearing / m.
HOUSING_MASS = 10.0


def _cycles(model, i: int) -> int:
    return math.lcm(int(getattr(model.mesh_models[i], "cycles", 1)),
                    mesh_period_cycles(model.gearbox, i))


def long_fundamental_hz(model) -> float:
    """Common fundamental (Hz) of the meshes and their fault periods:
    ``gcd(f_mesh_i / cycles_i)`` (cycles_i: lcm of the teeth of the mesh's faulty gears,
    stiffness or transmission-error faults; 1 for healthy meshes)."""
    f = [float(fm) / _cycles(model, i) for i, fm in enumerate(model.mesh_frequencies_hz)]
    return float(common_fundamental(f))


def _series(coef, m_max: int) -> np.ndarray:
    """Two-sided coefficients, index m + m_max for m = -m_max..m_max, of a real function
    given its one-sided ones ``coef[m]`` (m >= 0)."""
    out = np.zeros(2 * m_max + 1, complex)
    c = np.asarray(coef, complex)[: m_max + 1]
    out[m_max: m_max + c.size] = c
    out[m_max - np.arange(1, c.size)] = np.conj(c[1:])
    return out


def _te_coefficients(gb, i: int, cycles: int, m_max: int) -> np.ndarray | None:
    """Two-sided Fourier coefficients (2 m_max + 1,) of mesh ``i``'s unloaded transmission
    error in harmonics of its fault period (``cycles`` mesh cycles), or None: the runout
    terms ``a cos(2 pi (p - tooth) / z)`` exactly (harmonic ``cycles / z``), the pitch-error
    part as the periodic linear interpolant of its samples at
    :data:`models.gears.faults.SAMPLES_PER_CYCLE` phases per cycle (exact coefficients of the
    interpolant: the function the time integrators evaluate)."""
    m = gb.meshes[i]
    mine = [f for f in gb.faults if f.type in ("runout", "pitch_error")
            and f.gear in (m.driver, m.driven)]
    if not mine:
        return None
    e = np.zeros(2 * m_max + 1, complex)
    for f in mine:
        if f.type != "runout":
            continue
        z = gb.gear(f.gear).teeth
        q = cycles // z
        if q <= m_max:
            c = 0.5 * f.amplitude * np.exp(-2j * np.pi * f.tooth / z)
            e[m_max + q] += c
            e[m_max - q] += np.conj(c)
    pitch = tuple(f for f in mine if f.type == "pitch_error")
    if pitch:
        n = cycles * SAMPLES_PER_CYCLE
        s = transmission_error(dataclasses.replace(gb, faults=pitch), i,
                               np.arange(n) / SAMPLES_PER_CYCLE)
        j = np.arange(m_max + 1)
        e += _series(np.sinc(j / n) ** 2 * (np.fft.fft(s) / n)[j % n], m_max)
    return e


def _stiffness_revolution_coefficients(mm, cycles: int, m_max: int) -> np.ndarray:
    """Two-sided coefficients (2 m_max + 1,) of a mesh stiffness model in harmonics of
    ``cycles`` mesh cycles (its own period divides it)."""
    own = int(getattr(mm, "cycles", 1))
    step = cycles // own
    coef = (mm.revolution_coefficients(m_max // step) if own > 1
            else mm.coefficients(m_max // step))
    one = np.zeros(m_max + 1, complex)
    one[: step * len(coef): step] = coef
    return _series(one, m_max)


def transmission_error_force(model, i: int, n_harmonics: int,
                             fundamental_hz: float | None = None) -> dict:
    """Harmonics ``{k: complex}`` (k = 0..n_harmonics of the fundamental, N) of ``k_i(t)
    e_i(t)``, the stiffness times the unloaded transmission error of mesh ``i`` (runout,
    pitch errors); empty without such faults on the mesh.  The product's coefficients are
    the convolution of the two exact series (truncated at twice the kept harmonics)."""
    f0 = _fundamental(model, fundamental_hz)
    cycles = _cycles(model, i)
    h = int(round(float(model.mesh_frequencies_hz[i]) / cycles / f0))
    m_keep = n_harmonics // h
    # both factors may jump (pair changes: 1/m tails) and, as linear interpolants, have
    # images at multiples of their sample count: keep four sample counts of each
    mm = model.mesh_models[i]
    n_samp = cycles * max(SAMPLES_PER_CYCLE, len(getattr(mm, "samples", ())) //
                          int(getattr(mm, "cycles", 1)))
    m_max = 2 * m_keep + 64 + 4 * n_samp
    e = _te_coefficients(model.gearbox, i, cycles, m_max)
    if e is None or not np.any(e):
        return {}
    k = _stiffness_revolution_coefficients(model.mesh_models[i], cycles, m_max)
    import scipy.signal  # heavy (about 1 s): imported when used

    g = scipy.signal.fftconvolve(k, e)  # index m + 2 m_max
    return {int(m_ * h): complex(g[2 * m_max + m_]) for m_ in range(m_keep + 1)}


def transmission_error_load(model, n_harmonics: int, fundamental_hz: float | None = None
                            ) -> dict:
    """Forcing harmonics ``{k: (n,)}`` (k = 0..n) of the transmission errors (runout, pitch
    errors, :func:`models.gears.faults.transmission_error`): with the mesh force ``k (u + e)`` the
    load is ``-W^T (k e)`` (:func:`transmission_error_force`).  Empty without such
    faults."""
    gb = model.gearbox
    if not any(f.type in ("runout", "pitch_error") for f in gb.faults):
        return {}
    out: dict[int, np.ndarray] = {}
    for i in range(len(model.mesh_models)):
        for k, g in transmission_error_force(model, i, n_harmonics, fundamental_hz).items():
            out[k] = out.get(k, 0) - g * model.W[i]  # e^{+i k w t} coefficient
    return out


def _fundamental(model, fundamental_hz):
    f0 = long_fundamental_hz(model)
    if fundamental_hz is None:
        return f0
    q = f0 / fundamental_hz
    if abs(q - round(q)) > 1e-9 * q:
        raise ValueError(f"fundamental_hz = {fundamental_hz!r}: expected a divisor of the "
                         f"model's fundamental {f0:g} Hz")
    return float(fundamental_hz)


def stiffness_series(model, n_harmonics: int, fundamental_hz: float | None = None):
    """Mean mesh stiffnesses (m,) and coefficients (m, 2 n + 1) of their variations at
    harmonics -n..n of :func:`long_fundamental_hz` (or of ``fundamental_hz``, a divisor of
    it); the j = 0 column is zero."""
    f0 = _fundamental(model, fundamental_hz)
    nm = len(model.mesh_models)
    mean = np.zeros(nm)
    c = np.zeros((nm, 2 * n_harmonics + 1), complex)
    for i, mm in enumerate(model.mesh_models):
        cycles = getattr(mm, "cycles", 1)
        h = int(round(float(model.mesh_frequencies_hz[i]) / cycles / f0))
        coef = (mm.revolution_coefficients(n_harmonics // h) if cycles > 1
                else mm.coefficients(n_harmonics // h))
        mean[i] = float(np.real(coef[0]))
        for m_ in range(1, len(coef)):
            j = m_ * h
            c[i, n_harmonics + j] = coef[m_]
            c[i, n_harmonics - j] = np.conj(coef[m_])
    return mean, c


def long_period_system(model, n_harmonics: int | None = None):
    """A :class:`floquet.PeriodicSystem` of an AMM model over the long period, harmonics up
    to ``n_harmonics`` of the long fundamental (default: 4 x the highest mesh frequency)."""
    f0 = long_fundamental_hz(model)
    if n_harmonics is None:
        n_harmonics = int(4 * float(np.max(model.mesh_frequencies_hz)) / f0)
    mean, c = stiffness_series(model, n_harmonics)
    out = {0: (model.K0 + (model.W.T * mean) @ model.W).astype(complex)}
    for i in range(len(mean)):
        ww = np.outer(model.W[i], model.W[i])
        for j in np.flatnonzero(c[i]):
            jj = int(j) - n_harmonics
            out[jj] = out.get(jj, 0) + c[i, j] * ww
    return PeriodicSystem.from_harmonics(model.M, model.C, {j: out[j] for j in sorted(out)},
                                         1.0 / f0)


def steady_state(model, n_harmonics: int | None = None, max_frequency_hz: float = 8000.0,
                 rtol: float = 1e-10, fundamental_hz: float | None = None):
    """Periodic steady state of the in-contact model under its static load, in harmonics
    -H..H of the long fundamental (or of ``fundamental_hz``, a divisor of it; H from
    ``max_frequency_hz`` unless given): a :class:`floquet.longperiod.harmonic.LowRankResponse`."""
    f0 = _fundamental(model, fundamental_hz)
    H = n_harmonics or int(max_frequency_hz / f0)
    mean, c = stiffness_series(model, 2 * H, f0)
    K = model.K0 + (model.W.T * mean) @ model.W
    load = transmission_error_load(model, H, f0)
    load[0] = load.get(0, 0) + model.f
    return lowrank_periodic_response(model.M, model.C, K, model.W, c, 2 * np.pi * f0,
                                     load, rtol=rtol)


def nearest_bearing(gb, gear: str) -> int:
    """Index of the bearing nearest a gear on its shaft."""
    g = gb.gear(gear)
    return min((i for i, b in enumerate(gb.bearings) if b.shaft == g.shaft),
               key=lambda i: abs(gb.bearings[i].position - g.position))


def housing_acceleration_rows(model, bearing: int, housing_mass: float = HOUSING_MASS):
    """Rows (2, n) for x and for v giving the housing acceleration proxy (y, z) in m/s^2:
    the bearing's force on the housing over ``housing_mass``."""
    kr, cr = model.bearing_force_rows(bearing)
    return kr / housing_mass, cr / housing_mass


def diagnosis_gearbox(gb, faults=(), speed_rpm: float | None = None,
                      load_torque: float | None = None, stiffness_model="potential_energy"):
    """The description used for diagnosis signals: ``faults`` (dicts or
    :class:`models.gears.faults.Fault`) on ``gb``, every mesh in contact (backlash 0: the linear
    in-contact model) and on the ``stiffness_model`` (default the potential-energy
    stiffness; None keeps the description's), optional speed and load torque.  Healthy and
    faulted variants differ only by the faults."""
    d = gearbox_to_dict(gb)
    for m in d["meshes"]:
        m["backlash"] = 0.0
        if stiffness_model:
            m.setdefault("stiffness", {})
            m["stiffness"] = {k: v for k, v in m["stiffness"].items()
                              if k in ("mean", "contact_ratio")}
            m["stiffness"]["model"] = stiffness_model
    d["faults"] = list(d.get("faults", [])) + [
        f if isinstance(f, dict) else {k: v for k, v in dataclasses.asdict(f).items()
                                       if v is not None} for f in faults]
    if speed_rpm is not None:
        d["operating"]["speed_rpm"] = float(speed_rpm)
    if load_torque is not None:
        d["load"]["torque"] = float(load_torque)
    return gearbox_from_dict(d)


@dataclass(frozen=True, repr=False)
class HousingSignal(ResultFields):
    """A housing acceleration record of the periodic steady state plus sensor noise.

    ``x`` (m/s^2) sampled at ``fs`` = ``samples_per_revolution * shaft_hz``, starting at
    t = 0 (the gear's tooth 0 at the pitch point); ``clean`` without noise.  Harmonics above
    the Nyquist frequency are left out (an ideal anti-aliasing filter).
    """

    UNITS = {"x": "m/s^2", "clean": "m/s^2", "fs": "Hz", "shaft_hz": "Hz", "noise_rms": "m/s^2"}
    DESCRIPTIONS = {"x": "housing acceleration with noise", "clean": "without noise"}

    x: np.ndarray
    clean: np.ndarray
    fs: float
    shaft_hz: float
    teeth: int
    revolutions: int
    samples_per_revolution: int
    noise_rms: float
    seed: int
    response: object  # LowRankResponse
    rows: tuple  # (rows for x, rows for v) of the sensor
    model: object

    @property
    def t(self) -> np.ndarray:
        return np.arange(self.x.size) / self.fs


def housing_signal(gb, gear: str, revolutions: int = 20, samples_per_revolution: int = 1024,
                   noise_rms: float = 0.01, seed: int = 0, max_frequency_hz: float = 32000.0,
                   bearing: int | None = None, direction: int = 1, basis: str = "modes",
                   modes_per_plane: int = 3) -> HousingSignal:
    """Housing acceleration (proxy, see :func:`housing_acceleration_rows`) at the bearing
    nearest ``gear`` (or ``bearing``), direction 0 = Y, 1 = Z, over ``revolutions`` of that
    gear, from the periodic steady state (:func:`steady_state`) of the AMM model
    (``basis``, ``modes_per_plane``; the motor speed prescribed), plus white Gaussian sensor
    noise of rms ``noise_rms`` (m/s^2) from ``numpy.random.default_rng(seed)``."""
    model = build_amm(gb, modes_per_plane, basis=basis, fix_motor=True)
    g = gb.gear(gear)
    f_shaft = shaft_speeds_hz(gb)[g.shaft]
    f_long = long_fundamental_hz(model)
    f_c = float(common_fundamental([f_long, f_shaft]))
    R = int(round(f_shaft / f_c))  # gear revolutions per common period
    n = int(samples_per_revolution)
    resp = steady_state(model, max_frequency_hz=max_frequency_hz, fundamental_hz=f_c)
    bi = nearest_bearing(gb, gear) if bearing is None else int(bearing)
    kr, cr = housing_acceleration_rows(model, bi)
    Y = resp.X @ kr[direction] + 1j * resp.harmonics * resp.omega * (resp.X @ cr[direction])
    H = (resp.harmonics.size - 1) // 2
    NL = R * n
    spec = np.zeros(NL // 2 + 1, complex)
    keep = min(H, NL // 2 - 1)
    spec[1: keep + 1] = Y[H + 1: H + keep + 1]  # no DC: an accelerometer is AC-coupled
    period = np.fft.irfft(spec * NL, NL)
    reps = math.ceil(revolutions / R)
    clean = np.tile(period, reps)[: revolutions * n]
    noise = noise_rms * np.random.default_rng(seed).standard_normal(clean.size)
    return HousingSignal(clean + noise, clean, n * f_shaft, f_shaft, g.teeth, int(revolutions),
                         n, float(noise_rms), int(seed), resp, (kr[direction], cr[direction]),
                         model)


def with_noise(sig: HousingSignal, noise_rms: float, seed: int) -> HousingSignal:
    """The same record with new white Gaussian sensor noise (rms m/s^2, seeded)."""
    noise = noise_rms * np.random.default_rng(seed).standard_normal(sig.clean.size)
    return dataclasses.replace(sig, x=sig.clean + noise, noise_rms=float(noise_rms),
                               seed=int(seed))
