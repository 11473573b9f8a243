"""The analyses a sweep case can run, in one table.

Each entry of :data:`SWEEP_ANALYSES` names the function one case calls (a gearbox
description and keyword options in, a JSON-ready dict out), the function whose signature
gives the options a sweep file may set (with their defaults), the key under which cases
share a model in one worker (or None) and the modules a pool worker imports when it starts.
The sweep file checks (:mod:`validation.sweep.file`), the case runner and the executors
(:mod:`validation.sweep.pool`) all read this table.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from floquet.resultstyle import ResultBunch
from validation.analyses import floquet_data, modes_data, simulate_data
from validation.spectrum.sampled import amplitude_spectrum
from validation.sweep.bearing_dataset import bearing_dataset_case
from validation.sweep.bearing_dataset import share_key as bearing_share_key
from validation.sweep.dataset import dataset_case, share_key
from validation.sweep.planetary_dataset import planetary_dataset_case
from validation.sweep.rotor_dataset import rotor_dataset_case

__all__ = ["SweepAnalysis", "SWEEP_ANALYSES", "ANALYSES", "WARM_ALL", "analysis_for",
           "analysis_options", "run_analysis", "simulate_summary", "SimulateSummary"]

#: Modules every pool worker imports when it starts (besides an analysis' own ``warm``).
WARM_ALL = ("validation.analyses", "validation.common.limits")


@dataclass(frozen=True)
class SweepAnalysis:
    """One analysis a sweep case can run.

    Attributes
    ----------
    name : str
        The ``sweep.analysis`` value.
    run : callable
        ``run(gb, **options) -> dict``: the case's JSON-ready result.
    signature : callable
        The function whose keyword parameters (``gb`` and ``model`` left out) are the
        analysis options, with their defaults.
    share_key : callable or None
        ``share_key(task) -> str``: cases of equal key share a model and go to one worker
        together (:meth:`validation.sweep.file.Case.task`); None: every case alone.
    warm : tuple of str
        Modules a pool worker imports at start-up for this analysis.
    """

    name: str
    run: Callable[..., dict]
    signature: Callable[..., Any]
    share_key: Callable[[dict], str] | None = None
    warm: tuple[str, ...] = ()


class SimulateSummary(ResultBunch):
    """The ``simulate`` sweep case (:func:`simulate_summary`): scalars per signal."""

    UNITS = {"wall_time_s": "s"}


def simulate_summary(gb, **options) -> SimulateSummary:
    """The ``simulate`` sweep case: :func:`validation.analyses.simulate_data` reduced to
    scalars per signal over the second half of the record.

    Parameters
    ----------
    gb : Gearbox
        The case's description.
    **options
        The keyword options of :func:`validation.analyses.simulate_data`.

    Returns
    -------
    SimulateSummary
        A dict with attribute access: ``model``, ``wall_time_s``, ``realtime_factor`` and
        per signal ``<name>.rms`` (its RMS about the mean, in the signal's unit) and
        ``<name>.peak_hz`` (frequency of the largest amplitude-spectrum line, Hz).
    """
    d = simulate_data(gb, **options)
    t = d["t"]
    fs = 1.0 / (t[1] - t[0])
    half = t >= t[0] + 0.5 * (t[-1] - t[0])
    out = {"model": d["model"], "wall_time_s": d["wall_time_s"],
           "realtime_factor": d["realtime_factor"]}
    for k, v in d["signals"].items():
        s = amplitude_spectrum(v[half], fs)
        out[f"{k}.rms"] = float(np.sqrt(np.mean((v[half] - v[half].mean()) ** 2)))
        out[f"{k}.peak_hz"] = float(s.f[np.argmax(s.amplitude)])
    return SimulateSummary(out)


SWEEP_ANALYSES: dict[str, SweepAnalysis] = {
    "modes": SweepAnalysis("modes", modes_data, modes_data),
    "floquet": SweepAnalysis("floquet", floquet_data, floquet_data),
    "simulate": SweepAnalysis("simulate", simulate_summary, simulate_data),
    # labelled diagnosis data (validation.sweep.dataset): the seeds of a case share a model
    "dataset": SweepAnalysis("dataset", dataset_case, dataset_case, share_key=share_key,
                             warm=("validation.sweep.dataset", "validation.faults.steady",
                                   "validation.faults.indicators", "validation.amm.model",
                                   "floquet.longperiod.harmonic")),
    # labelled rolling-element bearing faults (validation.sweep.bearing_dataset)
    "bearing_dataset": SweepAnalysis("bearing_dataset", bearing_dataset_case,
                                     bearing_dataset_case, share_key=bearing_share_key,
                                     warm=("validation.sweep.bearing_dataset",
                                           "validation.amm.rolling")),
    # labelled unbalance / misalignment records (validation.sweep.rotor_dataset)
    "rotor_dataset": SweepAnalysis("rotor_dataset", rotor_dataset_case, rotor_dataset_case,
                                   warm=("validation.sweep.rotor_dataset", "models.exudyn")),
    # labelled planetary-stage tooth faults at the ring transducer
    "planetary_dataset": SweepAnalysis("planetary_dataset", planetary_dataset_case,
                                       planetary_dataset_case,
                                       warm=("validation.sweep.planetary_dataset",)),
}
#: The analysis names, in the table's order.
ANALYSES = tuple(SWEEP_ANALYSES)


def analysis_for(analysis: str) -> SweepAnalysis:
    """The table entry of ``analysis``; ValueError naming the known ones otherwise."""
    try:
        return SWEEP_ANALYSES[analysis]
    except (KeyError, TypeError):
        raise ValueError(f"analysis = {analysis!r}: expected one of "
                         f"{', '.join(ANALYSES)}") from None


def analysis_options(analysis: str) -> dict[str, Any]:
    """The options an analysis accepts, with their defaults (from its signature)."""
    sig = inspect.signature(analysis_for(analysis).signature)
    return {name: p.default for name, p in sig.parameters.items()
            if name not in ("gb", "model")}


def run_analysis(gb, analysis: str, options: dict | None = None) -> dict:
    """One sweep case: ``analysis`` in :data:`ANALYSES` with keyword ``options``; returns
    a JSON-ready dict whose scalar entries go into the sweep's summary table."""
    return analysis_for(analysis).run(gb, **dict(options or {}))
