"""Synthetic measurements from an independent model: the Exudyn beam-element gearbox under
random hammer hits while running (:func:`models.exudyn.impacts.impact_simulation`).

Unlike :mod:`validation.measure.synthetic` (the AMM equations integrated by an exponential
integrator), this record comes from another discretization of the description (beam
elements with shear, 8 per shaft by default, instead of assumed modes), another mesh route
(Exudyn's symbolic user function with the description's backlash and mesh damping, in
contact throughout: checked) and another integrator (generalized-alpha, spectral radius
0.9, a quarter of the sample period per step, whose period error ``(2 pi f h)^2 / 12`` is
1.2e-4 at 500 Hz and 1.9e-3 at 2 kHz).  The identification model (AMM) therefore differs from
the truth by a model-form error (the natural frequencies of the two models differ by 0.1-1 %
below 2 kHz on the testbed) that identification cannot remove: it is measured as the *bias
floor*, the parameters identified from the unchanged description's own record.

Records are cached in ``$TMPDIR/gearbox-floquet-cache`` (an ``.npz`` per description and
settings, keyed by a hash; ``cache=False`` to recompute).
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path

import numpy as np

from models.description.gearbox import Gearbox, dumps_gearbox
from models.exudyn.impacts import impact_simulation
from models.exudyn.sensors import exudyn_signals
from validation.measure.synthetic import ImpactResponse

__all__ = ["beam_impact_response", "cache_dir"]

_VERSION = 1  # bump when the simulation changes


def cache_dir() -> Path:
    """Folder of the cached records (``$TMPDIR/gearbox-floquet-cache``)."""
    return Path(tempfile.gettempdir()) / "gearbox-floquet-cache"


def beam_impact_response(gb: Gearbox, duration: float, sensors, *, elements_per_shaft: int = 8,
                         sample_rate_hz: float = 20000.0, impact_interval: float = 0.03,
                         impulse: float = 0.005, seed: int = 0, cache: bool = True,
                         ) -> ImpactResponse:
    """Sensor signals of the Exudyn beam model under random hits (see the module docstring).

    Parameters
    ----------
    gb : Gearbox
    duration : float
        Record length (s).
    sensors : sequence of str
        Sensor names the Exudyn simulation stores (:func:`models.exudyn.sensors.
        exudyn_signals`: angular velocities, gear displacements, mesh deflections and
        forces, bearing forces, housing accelerations).
    elements_per_shaft : int
    sample_rate_hz : float
    impact_interval, impulse, seed
        Hits of :func:`models.exudyn.impacts.impact_simulation` (s, N s).
    cache : bool

    Returns
    -------
    ImpactResponse
        ``signals`` in SI units, ``fs``, ``impact_times``, ``min_contact_margin`` and the
        description as ``gearbox``.

    Raises
    ------
    ValueError
        The meshes separate under the hits (``impulse`` too large).
    """
    sensors = list(sensors)
    key = repr((_VERSION, dumps_gearbox(gb), float(duration), sensors, int(elements_per_shaft),
                float(sample_rate_hz), float(impact_interval), float(impulse), int(seed)))
    path = cache_dir() / f"beam-{hashlib.sha256(key.encode()).hexdigest()[:20]}.npz"
    if cache and path.is_file():
        with np.load(path) as d:
            sig = {s: np.array(d[f"s:{s}"]) for s in sensors}
            return ImpactResponse(np.array(d["t"]), sig, float(d["fs"]),
                                  np.array(d["impact_times"]),
                                  float(d["min_contact_margin"]), None, gb)

    out = impact_simulation(gb, duration, sample_rate_hz=sample_rate_hz,
                            impact_interval=impact_interval, impulse=impulse, seed=seed,
                            elements_per_shaft=elements_per_shaft)
    margin = float(out["min_contact_margin"])
    if margin <= 0:
        raise ValueError(f"impulse = {impulse!r}: the meshes separate under the hits "
                         f"(margin {margin:.3g}); expected hits small enough to stay in contact")
    sig = exudyn_signals(out, sensors)
    t = np.asarray(out["t"], float) - float(out["t"][0])
    sig = {s: np.asarray(v, float) for s, v in sig.items()}
    if cache:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp.npz")
        np.savez(tmp, t=t, fs=float(sample_rate_hz), impact_times=out["impact_times"],
                 min_contact_margin=margin, **{f"s:{s}": v for s, v in sig.items()})
        os.replace(tmp, path)
    return ImpactResponse(t, sig, float(sample_rate_hz), np.asarray(out["impact_times"]),
                          margin, None, gb)
