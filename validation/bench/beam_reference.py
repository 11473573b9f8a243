"""What a converged Exudyn beam reference costs, and the Timoshenko default's basis size, for
:mod:`validation.bench.run` (the measurements behind the shaft-theory default switch).

``beam.frequency_error_<n>`` (n = 8, 16, 32)
    Largest relative deviation of the 22 lowest elastic frequencies of the Exudyn beam model
    at ``n`` elements per shaft (motor torque-driven, axial coordinates held, as the AMM)
    from the beam model h^2-extrapolated from 32 and 64 elements (``beam.extrapolation_change``:
    the extrapolation's change from the 16/32 one, its error bound).
``beam.timoshenko_amm_error_<m>`` (m = 3, 4)
    The same deviation of the AMM with Timoshenko shafts (lumped torsion) at ``m`` modes per
    plane; ``beam.rayleigh_amm_error_3`` the paper's Rayleigh shafts (today's default).
``beam.timoshenko_basis_error_<m>`` (m = 3, 4)
    The Timoshenko AMM's largest relative change below 3 kHz from its own converged basis (16
    per plane): the README's "within 0.1 % below 3 kHz" figure with Timoshenko shafts.
``beam.sim_cpu_<n>_over_8``, ``beam.sparse_over_dense_32``
    CPU time of a 10 ms (quick: 5 ms) beam simulation (V3's setting: no backlash or mesh
    damping, symbolic meshes, Exudyn's static start) at ``n`` elements with the sparse
    linear solver over 8 elements with the dense one (V3's reference before); at 32
    elements sparse over dense.
``beam.modes_timoshenko<m>_over_today`` / ``beam.floquet_timoshenko<m>_over_today``
    ``modes_data`` / ``floquet_data`` on the testbed with Timoshenko shafts at ``m`` modes per
    plane over Rayleigh shafts at 3 (today), interleaved, minimum of repeats.

Measured on a shared machine; the ratios are the figures to read.
"""

from __future__ import annotations

import math
import time

import numpy as np

from models import testbed
from models.description.loading import with_value
from models.description.schema import Gearbox
from validation.amm.model import build_amm
from validation.analyses import floquet_data, modes_data

__all__ = ["TARGETS", "bench_beam_reference", "beam_frequencies", "theory_variant"]

#: The issue's cost bound of the default switch: modes / floquet no more than 1.5x today.
TARGETS = (
    ("beam.modes_timoshenko4_over_today", "<=", 1.5),
    ("beam.floquet_timoshenko4_over_today", "<=", 1.5),
)

ELEMENTS = (8, 16, 32, 64)
N_MODES = 22


def theory_variant(gb: Gearbox, theory: str) -> Gearbox:
    """``gb`` with every shaft's ``shaft_theory`` set to ``theory``."""
    for i in range(len(gb.shafts)):
        gb = with_value(gb, f"shafts[{i}].shaft_theory", theory)
    return gb


def beam_frequencies(gb: Gearbox, elements: int, n: int = N_MODES) -> np.ndarray:
    """The ``n`` lowest elastic frequencies (Hz, (n,)) of the Exudyn beam model at
    ``elements`` per shaft, motor torque-driven, axial coordinates held (the AMM holds
    them), by Exudyn's sparse eigen solver."""
    import exudyn

    from models.exudyn.build import build_exudyn_gearbox, new_system

    SC, mbs = new_system()
    h = build_exudyn_gearbox(mbs, gb, shafts="beam", mesh_function="linear", drive="torque",
                             sensors=False, elements_per_shaft=elements)
    mbs.Assemble()
    cons = set(h.constrained_coordinates())
    cons |= {h.coordinate(nd, 0) for nodes in h.shaft_nodes.values() for nd in nodes}
    settings = exudyn.SimulationSettings()
    settings.linearSolver.solverType = exudyn.LinearSolverType.EigenSparse
    f = mbs.ComputeODE2Eigenvalues(settings, constrainedCoordinates=sorted(cons),
                                   convert2Frequencies=True, ignoreAlgebraicEquations=True,
                                   useSparseSolver=True, numberOfEigenvalues=n + 10)[0]
    f = np.sort(np.asarray(f))
    return f[f >= 0.5][:n]


def _amm_frequencies(gb: Gearbox, modes_per_plane: int, n: int = N_MODES) -> np.ndarray:
    f = build_amm(gb, modes_per_plane).natural_frequencies().frequencies_hz
    return np.asarray(f[:n])


def _sim_cpu(elements: int, sparse: bool, duration: float = 0.01) -> float:
    """CPU seconds of a beam simulation in V3's setting."""
    import exudyn

    from models.exudyn.build import simulate_exudyn
    from models.exudyn.simulate import default_simulation_settings
    from validation.suite.cases.v3_spectra import linear_variant

    lin = linear_variant(testbed())
    s = default_simulation_settings(duration, None, 20000.0)
    if sparse:
        s.linearSolver.solverType = exudyn.LinearSolverType.EigenSparse
    out = simulate_exudyn(lin, model="beam", duration=duration, mesh_function="symbolic",
                          elements_per_shaft=elements, static_start=True, static_solve=True,
                          simulation_settings=s)
    return float(out["cpu_time_s"])


def _timings(repeat: dict) -> dict:
    """Interleaved minimum wall times of modes_data / floquet_data per variant."""
    today = theory_variant(testbed(), "rayleigh")
    timo = theory_variant(testbed(), "timoshenko")
    variants = (("today", today, 3), ("timoshenko3", timo, 3), ("timoshenko4", timo, 4))
    times = {}
    for m, fn in (("modes", modes_data), ("floquet", floquet_data)):
        for _ in range(repeat[m]):
            for k, gb, n in variants:
                t0 = time.perf_counter()
                fn(gb, modes_per_plane=n)
                times[m, k] = min(times.get((m, k), math.inf), time.perf_counter() - t0)
    return times


def bench_beam_reference(quick: bool = False) -> dict:
    """Measure the keys above; returns ``{"figures": {...}, "details": {...}}``."""
    timo = theory_variant(testbed(), "timoshenko")
    fb = {e: beam_frequencies(timo, e) for e in ELEMENTS}
    ref = fb[64] + (fb[64] - fb[32]) / 3  # h^2 Richardson
    ref16 = fb[32] + (fb[32] - fb[16]) / 3
    figures = {f"beam.frequency_error_{e}": float(np.max(np.abs(fb[e] / ref - 1)))
               for e in (8, 16, 32)}
    figures["beam.extrapolation_change"] = float(np.max(np.abs(ref16 / ref - 1)))
    for m in (3, 4):
        figures[f"beam.timoshenko_amm_error_{m}"] = float(np.max(np.abs(
            _amm_frequencies(timo, m) / ref - 1)))
    figures["beam.rayleigh_amm_error_3"] = float(np.max(np.abs(
        _amm_frequencies(theory_variant(testbed(), "rayleigh"), 3) / ref - 1)))
    conv = build_amm(timo, 16).natural_frequencies().frequencies_hz
    nb = int(np.sum(conv < 3000.0))
    for m in (3, 4):
        f = build_amm(timo, m).natural_frequencies().frequencies_hz
        figures[f"beam.timoshenko_basis_error_{m}"] = float(np.max(np.abs(
            f[:nb] / conv[:nb] - 1)))
    dur = 0.005 if quick else 0.01
    cpu = {(e, sp): _sim_cpu(e, sp, dur) for e, sp in ((8, False), (16, True), (32, True),
                                                      (32, False))}
    for e in (16, 32):
        figures[f"beam.sim_cpu_{e}_over_8"] = cpu[e, True] / cpu[8, False]
    figures["beam.sparse_over_dense_32"] = cpu[32, True] / cpu[32, False]
    repeat = {"modes": 3 if quick else 9, "floquet": 1 if quick else 3}
    times = _timings(repeat)
    for m in repeat:
        for k in ("timoshenko3", "timoshenko4"):
            figures[f"beam.{m}_{k}_over_today"] = times[m, k] / times[m, "today"]
    details = {"beam_hz": {e: np.round(fb[e], 2).tolist() for e in ELEMENTS},
               "extrapolated_hz": np.round(ref, 2).tolist(),
               "sim_cpu_s": {f"{e}_{'sparse' if sp else 'dense'}": c
                             for (e, sp), c in cpu.items()},
               "seconds": {f"{m}_{k}": t for (m, k), t in times.items()}, "repeat": repeat}
    return {"figures": figures, "details": details}
