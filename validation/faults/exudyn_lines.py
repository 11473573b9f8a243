"""The faulty gear's sideband lines in an Exudyn simulation against the AMM's periodic state.

A root crack on a tooth of ``gear`` (diagnosis description of
:func:`validation.faults.steady.diagnosis_gearbox`: meshes in contact, the description's own
stiffness model) makes the response periodic over the long period ``1 / f0``
(:func:`models.gears.transmission_error.fault_fundamental_hz`; 5.7 Hz for gear 1 of the testbed
at 1710 rpm).  Reference: the AMM's periodic steady state by harmonic balance
(:func:`validation.faults.steady.steady_state`, exact lines ``k f0``).  Simulation:
:func:`models.exudyn.build.simulate_exudyn` (``modal``: the same equations, so the
comparison tests the fault path and the line estimate; ``beam``: the independent
beam-element model), sampled at ``3600 f0`` so that one long period is 3600 samples; after
``transient_s`` the last long period is analysed with a periodic Hann window, whose line
coefficient ``X_k / 2 - (X_{k-1} + X_{k+1}) / 4`` is formed from the reference lines
likewise (exact for a periodic signal; the window suppresses the leakage of the start
transient's free vibration).

Lines compared: the mesh harmonics of the faulty gear's mesh (``n f_mesh``, n = 1, 2) and
their sidebands ``n f_mesh +- j f_gear`` (j = 1 .. ``sidebands``).  Band
(:attr:`FaultLineComparison.success`): every line that is not near a resonance within
``band_db`` (3 dB, the forced-line band of V3; the complex coefficient within the same
factor, ``10^(3/20) - 1 = 0.41``, so that a sideband of the wrong phase, from a crack on
another tooth, fails); near a resonance means within the two
models' difference of that mode's undamped frequency at mean mesh stiffness (V1's
comparison: each AMM mode paired with the nearest mode of the Exudyn model) plus 1 % of
it, where a line's amplitude follows the resonance's position (listed, not judged).

Measured (testbed, crack 3 mm on gear 1 tooth 0, 1710 rpm, 8 beam elements per shaft,
60 ms transient, generalized-alpha at 4 steps per sample, stage-1 mesh deflection):
Exudyn modal vs AMM within 0.19 dB (complex difference <= 3.6 %), Exudyn beam vs AMM
within 0.17 dB (<= 2.7 %), every line.  The mesh-deflection sidebands are dominated by the
cracked tooth's compliance (nearly quasi-static), so the beam model's 1-3 % modal
differences hardly show; gear 1's angular velocity sidebands are dynamic, but in records
this short they still carry free vibration from the start (the modal model, the AMM's own
equations, differs from the AMM state by up to 5 dB there, with opposite signs at 60 ms and
300 ms), so they are not judged.  Run ``python -m validation.faults.exudyn_lines [beam]``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from floquet.resultstyle import ResultFields
from models.exudyn.build import exudyn_natural_frequencies, simulate_exudyn
from models.gears.geometry import shaft_speeds_hz
from models.gears.transmission_error import fault_fundamental_hz
from models.testbed import testbed
from validation.amm.model import build_amm
from validation.faults.steady import diagnosis_gearbox, steady_state

__all__ = ["FaultLineComparison", "compare_fault_lines", "SAMPLES_PER_PERIOD"]

SAMPLES_PER_PERIOD = 3600


@dataclass(frozen=True, repr=False)
class FaultLineComparison(ResultFields):
    """Line-by-line comparison; arrays (n_lines,).

    Attributes
    ----------
    harmonic : int array
        Line index k (frequency ``k f0``).
    frequency_hz, reference, simulated : arrays
        Frequencies (Hz) and complex Hann line coefficients (signal unit: m for
        ``mesh_deflection``) of the AMM state and the Exudyn record, phase at t = 0.
    db : array
        ``20 log10(|simulated| / |reference|)``.
    relative_difference : array
        ``|simulated - reference| / |reference|``.
    near_resonance : bool array
        Within the modal difference plus 1 % of a mode (not judged).
    success : bool
        Every line not near a resonance within ``band_db`` in amplitude and within
        ``10^(band_db / 20) - 1`` in complex coefficient (so a wrong phase fails too);
        False when every line is near a resonance (nothing judged) or the AMM reference
        did not converge.
    simulation : dict
        The Exudyn result analysed (to reuse, e.g. against another reference).
    """

    UNITS = {"f0_hz": "Hz", "harmonic": "-", "frequency_hz": "Hz", "db": "dB",
             "relative_difference": "-", "near_resonance": "-", "band_db": "dB"}
    DESCRIPTIONS = {"reference": "AMM Hann line coefficient (signal unit)",
                    "simulated": "Exudyn Hann line coefficient (signal unit)"}
    INDEX = "harmonic"

    model: str
    signal: str
    f0_hz: float
    harmonic: np.ndarray
    frequency_hz: np.ndarray
    reference: np.ndarray
    simulated: np.ndarray
    db: np.ndarray
    relative_difference: np.ndarray
    near_resonance: np.ndarray
    band_db: float
    success: bool
    message: str
    simulation: dict | None = field(default=None, repr=False, compare=False)

    def table(self) -> str:
        rows = [f"{self.model} {self.signal}: lines k f0 (f0 = {self.f0_hz:g} Hz), |Hann "
                "coefficient| (half the line amplitude), m"]
        for k, f, r, s, d, e, n in zip(self.harmonic, self.frequency_hz, self.reference,
                                       self.simulated, self.db, self.relative_difference,
                                       self.near_resonance, strict=True):
            rows.append(f"  k {k:4d}  {f:8.1f} Hz  AMM {abs(r):.4e}  Exudyn {abs(s):.4e}  "
                        f"{d:+6.2f} dB  complex {e:.2e}" + ("  near a resonance" if n else ""))
        rows.append(self.message)
        return "\n".join(rows)


def _paired_frequencies(gb, model: str, modes_per_plane: int, elements_per_shaft: int):
    fa = build_amm(gb, modes_per_plane, fix_motor=True).natural_frequencies().frequencies_hz
    opts = ({"modes_per_plane": modes_per_plane} if model == "modal"
            else {"elements_per_shaft": elements_per_shaft})
    fb = np.asarray(exudyn_natural_frequencies(gb, model, fix_motor=True, **opts)
                    ["frequencies_hz"])
    fbp = np.array([fb[np.argmin(np.abs(fb - f))] for f in fa])
    return fa, fbp


def compare_fault_lines(gb=None, gear: str = "gear1", tooth: int = 0, depth: float = 3e-3,
                        model: str = "beam", transient_s: float = 0.06,
                        sidebands: int = 6, elements_per_shaft: int = 8,
                        modes_per_plane: int = 3, band_db: float = 3.0,
                        reference_faults=None, simulation=None,
                        faults=None) -> FaultLineComparison:
    """Compare the stage mesh deflection lines of the cracked gear (module docstring).

    Parameters
    ----------
    gb : Gearbox, optional
        Healthy description (default the testbed).
    gear, tooth, depth : str, int, float
        The crack (m).
    model : {"beam", "modal"}
        Exudyn shaft model.
    transient_s : float
        Simulated time (s) before the analysed long period.
    reference_faults : list of dict, optional
        Faults of the AMM reference instead of the crack (a negative control: the wrong
        tooth).
    simulation : dict, optional
        A :func:`models.exudyn.build.simulate_exudyn` result of this set-up to reuse.
    faults : list of dict, optional
        Other faults instead of the crack (``gear`` still names the mesh and the sideband
        spacing), e.g. a runout.
    """
    base = testbed() if gb is None else gb
    crack = (list(faults) if faults is not None else
             [{"gear": gear, "type": "crack", "tooth": int(tooth), "depth": float(depth)}])
    g = diagnosis_gearbox(base, crack, stiffness_model=None)
    ref_gb = g if reference_faults is None else diagnosis_gearbox(base, reference_faults,
                                                                   stiffness_model=None)
    mesh = next(i for i, m in enumerate(g.meshes) if gear in (m.driver, m.driven))
    f0 = fault_fundamental_hz(g)
    fs = SAMPLES_PER_PERIOD * f0
    amm = build_amm(ref_gb, modes_per_plane, fix_motor=True)
    resp = steady_state(amm, max_frequency_hz=4000.0)
    if abs(resp.omega / (2 * np.pi) - f0) > 1e-9 * f0:
        raise ValueError(f"steady state at {resp.omega / 2 / np.pi:g} Hz, expected {f0:g} Hz")
    H = (resp.harmonics.size - 1) // 2
    if simulation is None:
        opts = ({"modes_per_plane": modes_per_plane} if model == "modal"
                else {"elements_per_shaft": elements_per_shaft})
        simulation = simulate_exudyn(g, model, duration=transient_s + 1 / f0,
                                     sample_rate_hz=fs, step=1 / (4 * fs), **opts)
    name = g.meshes[mesh].name
    x = np.asarray(simulation["mesh_deflection"][name])
    t = np.asarray(simulation["t"])
    N = SAMPLES_PER_PERIOD
    if x.size < N + 1:
        raise ValueError(f"record of {x.size} samples: expected more than one long period "
                         f"({N} samples)")
    seg, t0 = x[-N - 1:-1], float(t[-N - 1])
    X = np.fft.fft(seg) / N * np.exp(-1j * np.arange(N) * resp.omega * t0)
    U = resp.U[:, mesh]
    f_mesh = float(amm.mesh_frequencies_hz[mesh])
    f_gear = shaft_speeds_hz(g)[g.gear(gear).shaft]
    km, kg = int(round(f_mesh / f0)), int(round(f_gear / f0))
    if kg < 3:
        raise ValueError(f"sidebands {kg} harmonic(s) of f0 apart: the Hann coefficients "
                         "(k - 1, k, k + 1) would mix them; expected >= 3 (a fault on a gear "
                         "whose revolution is not the long period)")
    ks = sorted({n * km + j * kg for n in (1, 2) for j in range(-sidebands, sidebands + 1)})
    ref = np.array([0.5 * U[H + k] - 0.25 * (U[H + k - 1] + U[H + k + 1]) for k in ks])
    sim = np.array([0.5 * X[k] - 0.25 * (X[k - 1] + X[k + 1]) for k in ks])
    fa, fb = _paired_frequencies(g, model, modes_per_plane, elements_per_shaft)
    width = np.abs(fb - fa) + 0.01 * np.minimum(fa, fb)
    f = np.array(ks) * f0
    near = np.array([bool(np.any(np.abs(fi - fa) < width) or np.any(np.abs(fi - fb) < width))
                     for fi in f])
    db = 20 * np.log10(np.abs(sim) / np.abs(ref))
    rel = np.abs(sim - ref) / np.abs(ref)
    judged = ~near
    rel_band = 10 ** (band_db / 20) - 1  # the same band on the complex coefficient (phase)
    ok = bool(resp.success and np.any(judged)  # an unconverged reference or none judged: fail
              and np.all(np.abs(db[judged]) <= band_db)
              and np.all(rel[judged] <= rel_band))
    worst = float(np.max(np.abs(db[judged]))) if np.any(judged) else float("nan")
    worst_rel = float(np.max(rel[judged])) if np.any(judged) else float("nan")
    msg = (f"{'within' if ok else 'OUTSIDE'} {band_db:g} dB (complex {rel_band:.2f}) on "
           f"{int(judged.sum())} lines not near a resonance (largest {worst:.2f} dB, complex "
           f"{worst_rel:.2e}; all lines: {np.max(np.abs(db)):.2f} dB, complex "
           f"{np.max(rel):.2e}); {int(near.sum())} near a resonance listed"
           + ("" if resp.success else f"; AMM reference not converged: {resp.message}"))
    return FaultLineComparison(f"exudyn-{model}", f"{name}.deflection", f0, np.array(ks), f,
                               ref, sim, db, rel, near, float(band_db), ok, msg, simulation)


if __name__ == "__main__":  # pragma: no cover - measurement script
    import sys

    for m in sys.argv[1:] or ["modal", "beam"]:
        print(compare_fault_lines(model=m).table())
