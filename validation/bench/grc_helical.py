"""GRC 750 kW with its helix angles, for :mod:`validation.bench.run`.

``models/examples/grc_750kw_helical.toml``: the helical planetary stage (three-dimensional
lumped model, :mod:`models.core.planetary_helical`) joined to the two helical parallel stages,
through the command line's analyses (:mod:`validation.cli.planetary_chain`), measured side by
side in the same run with the same gearbox at beta = 0 with the same DOFs (every helix angle
and hand removed from the loaded description; the thrust bearings, the stage's axial and tilt
supports and so its axial and tilt coordinates kept: 115 DOF both):

``planetary.grc_helical_modes_s``
    :func:`validation.cli.planetary_chain.chain_modes_data` (``gearbox-floquet modes``).
``planetary.grc_helical_floquet_s``
    :func:`validation.cli.planetary_chain.chain_floquet_data` (``gearbox-floquet floquet``:
    the quasi-periodic Hill method; its flags in ``details["floquet"]``).
``planetary.grc_helical_modes_over_beta0``, ``planetary.grc_helical_floquet_over_beta0``
    Those times over the beta = 0 gearbox's, in process CPU time (one BLAS thread: the ratio
    of the work, not of a shared machine's load); informational, no target (issue 23's 1.5x
    is on the ``helical.*`` keys; ``modes`` takes some 0.05 s of CPU here, so its ratio
    carries the few milliseconds of the parallel helical meshes' sliced laws and the noise
    of the machine).

Timings are the minimum over repeats (the machine may be shared); the ``_s`` figures are wall
time.
"""

from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path

from models import load_gearbox
from models.shaft_basis import DEFAULT_BASIS, DEFAULT_MODES_PER_PLANE
from validation.cli.planetary_chain import chain_floquet_data, chain_modes_data

__all__ = ["GRC_HELICAL_EXAMPLE", "TARGETS", "bench_grc_helical", "beta_zero"]

#: The shipped helical GRC example.
GRC_HELICAL_EXAMPLE = (Path(__file__).resolve().parents[2] / "models" / "examples"
                       / "grc_750kw_helical.toml")
#: Targets of the figures (the planetary targets of the issue: modes < 1 s, floquet < 10 s).
TARGETS = (("planetary.grc_helical_modes_s", "<=", 1.0),
           ("planetary.grc_helical_floquet_s", "<=", 10.0))


def beta_zero(gb):
    """The same gearbox at beta = 0 with the same DOFs: helix angles and hands removed from
    the gears and the stage (the description's other fields, thrust and tilt supports
    included, unchanged; the gears' module then read as transverse)."""
    st = [dataclasses.replace(s, helix_angle_deg=None, sun_hand=None) for s in gb.planetary]
    return dataclasses.replace(gb, gears=tuple(dataclasses.replace(
        g, helix_angle_deg=None, hand=None) for g in gb.gears), planetary=tuple(st))


def bench_grc_helical(quick: bool = False) -> dict:
    """Measure the keys above; returns ``{"figures": {...}, "details": {...}}``."""
    gb = load_gearbox(GRC_HELICAL_EXAMPLE)
    books = {"helical": gb, "beta0": beta_zero(gb)}
    times = {(b, c): math.inf for b in books for c in ("modes", "floquet")}
    cpu = dict(times)
    out = {}
    for _ in range(2 if quick else 3):
        for b, gb in books.items():
            for c, fn in (("modes", lambda g: chain_modes_data(g, DEFAULT_MODES_PER_PLANE,
                                                               DEFAULT_BASIS)),
                          ("floquet", chain_floquet_data)):
                t0, c0 = time.perf_counter(), time.process_time()
                out[b, c] = fn(gb)
                times[b, c] = min(times[b, c], time.perf_counter() - t0)
                cpu[b, c] = min(cpu[b, c], time.process_time() - c0)
    figures = {
        "planetary.grc_helical_modes_s": times["helical", "modes"],
        "planetary.grc_helical_floquet_s": times["helical", "floquet"],
        "planetary.grc_helical_modes_over_beta0": cpu["helical", "modes"]
        / cpu["beta0", "modes"],
        "planetary.grc_helical_floquet_over_beta0": cpu["helical", "floquet"]
        / cpu["beta0", "floquet"],
    }
    fq = out["helical", "floquet"]
    details = {"n_dof": {b: int(out[b, "modes"]["n_dof"]) for b in books},
               "floquet": {k: fq[k] for k in ("route", "success", "stable", "change",
                                              "edge_energy", "max_growth_rate", "modes_kept",
                                              "hill_size", "harmonics")}}
    if not (fq["success"] and out["beta0", "floquet"]["success"]):
        figures["planetary.grc_helical_floquet_s"] = math.nan
        figures["planetary.grc_helical_floquet_over_beta0"] = math.nan
        details["undetermined"] = ["planetary.grc_helical_floquet_s: the quasi-periodic Hill "
                                   "method did not meet its tolerance: " + fq["message"]]
    return {"figures": figures, "details": details}
