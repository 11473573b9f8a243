"""Helical-gear figures for :mod:`validation.bench.run`: the cost of the helical mesh coupling,
measured side by side with the same gearbox at beta = 0 with the same DOFs.

The helical gearbox is ``models/examples/testbed_helical.toml`` (beta = 20 deg, one thrust
bearing per shaft: 66 DOF with the motor held, the three axial ones included); its spur twin
is the same description without helix angles and hands (the thrust bearings kept, so the
same 66 DOF, the axial ones decoupled).

``helical.modes_over_spur``
    :func:`validation.analyses.modes_data` (``gearbox-floquet modes``) on the helical
    gearbox over the spur twin.
``helical.floquet_over_spur``
    :func:`validation.analyses.floquet_data` with the command line's route for these
    descriptions (``method="hill"``, converged in H).
``helical.floquet_equal_h_over_spur``
    The same at one truncation for both (``harmonics`` = :data:`EQUAL_H`): the cost of one
    Hill solve of the same size (the converged route above stops at a lower H for the
    helical gearbox, whose overlap averaging weakens the stiffness modulation; no target).
``helical.spectrum_over_spur``
    :func:`validation.spectrum.predict_spectrum` (``gearbox-floquet spectrum``, its default
    sensors and options).

Timings are the minimum over interleaved repeats (the machine may be shared: read the
ratios).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

from models import gearbox_from_dict, load_gearbox
from models.description.schema import Gearbox, gearbox_to_dict
from validation.analyses import floquet_data, modes_data
from validation.bench.helical_simulate import simulate_figures
from validation.spectrum.healthy import predict_spectrum

__all__ = ["EQUAL_H", "HELICAL_EXAMPLE", "bench_helical", "spur_twin"]

#: Hill truncation of ``helical.floquet_equal_h_over_spur``.
EQUAL_H = 15

#: The helical example description.
HELICAL_EXAMPLE = Path(__file__).resolve().parents[2] / "models" / "examples" / \
    "testbed_helical.toml"


def spur_twin(gb: Gearbox) -> Gearbox:
    """``gb`` with every gear's helix angle and hand removed (spur), bearings unchanged."""
    d = gearbox_to_dict(gb)
    for g in d["gears"]:
        g.pop("helix_angle_deg", None)
        g.pop("hand", None)
    return gearbox_from_dict(d)


def bench_helical(quick: bool = False) -> dict:
    """Measure the keys above; returns ``{"figures": {...}, "details": {...}}``."""
    helical = load_gearbox(HELICAL_EXAMPLE)
    spur = spur_twin(helical)
    calls = {
        "modes": lambda gb: modes_data(gb),
        "floquet": lambda gb: floquet_data(gb, method="hill"),
        "floquet_equal_h": lambda gb: floquet_data(gb, method="hill", harmonics=EQUAL_H),
        "spectrum": lambda gb: predict_spectrum(gb),
    }
    repeat = 2 if quick else 5
    variants = (("helical", helical), ("spur", spur))
    times = {(c, k): math.inf for c in calls for k, _ in variants}
    out = {}
    for c, fn in calls.items():
        for _ in range(repeat):  # interleaved
            for k, gb in variants:
                t0 = time.perf_counter()
                out[c, k] = fn(gb)
                times[c, k] = min(times[c, k], time.perf_counter() - t0)
    figures = {f"helical.{c}_over_spur": times[c, "helical"] / times[c, "spur"]
               for c in calls}
    details = {
        "seconds": {f"{c}_{k}": t for (c, k), t in times.items()},
        "n_dof": {k: int(out["modes", k]["n_dof"]) for k, _ in variants},
        "floquet_harmonics": {k: int(out["floquet", k]["harmonics"]) for k, _ in variants},
        "equal_h": EQUAL_H,
        "floquet_success": {k: bool(out["floquet", k]["success"]) for k, _ in variants},
        "spectrum_success": {k: bool(out["spectrum", k].success) for k, _ in variants},
        "repeat": repeat,
    }
    sim_figures, sim_details = simulate_figures(helical, spur, repeat)  # helical.simulate_*
    figures.update(sim_figures)
    details.update(sim_details)
    return {"figures": figures, "details": details}
