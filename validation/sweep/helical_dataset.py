"""The helical part of a ``dataset`` case (:mod:`validation.sweep.dataset`).

A case on a description with helical gears gains the labels ``helix_angle_deg`` (the
faulty gear's reference helix angle, degrees) and ``overlap_ratio`` (eps_beta of the first
mesh of that gear, :func:`models.gears.helical.mesh_overlap_ratio`), and, when the gear's
shaft has a thrust bearing, the axial record ``signal_x``: the housing acceleration proxy in
the axial direction, the thrust bearing's force on the housing over
:data:`validation.faults.steady.HOUSING_MASS` (m/s^2), from the same periodic steady state
and on the same samples as the radial record, with its own seeded sensor noise
(``numpy.random.default_rng((seed, 1))``).  The export writes it as
``/<case>/housing_acceleration_x`` next to ``housing_acceleration``.
"""

from __future__ import annotations

import math

import numpy as np

from models.gears.helical import mesh_overlap_ratio
from validation.faults.steady import HOUSING_MASS

__all__ = ["HELICAL_LABELS", "AXIAL_SIGNAL", "helical_labels", "thrust_bearing",
           "axial_record"]

#: The label columns a helical case adds (export: ``labels.parquet``).
HELICAL_LABELS = ("helix_angle_deg", "overlap_ratio", "thrust_bearing")
#: The signals.h5 dataset name of the axial record.
AXIAL_SIGNAL = "housing_acceleration_x"


def helical_labels(gb, gear: str) -> dict:
    """``{"helix_angle_deg", "overlap_ratio"}`` of ``gear`` (see the module docstring); {}
    for a description without helical gears."""
    if not any(g.is_helical for g in gb.gears):
        return {}
    g = gb.gear(gear)
    i = next(i for i, m in enumerate(gb.meshes) if gear in (m.driver, m.driven))
    return {"helix_angle_deg": float(g.helix_angle_deg or 0.0),
            "overlap_ratio": float(mesh_overlap_ratio(gb, i))}


def thrust_bearing(gb, gear: str) -> int | None:
    """Index of the thrust bearing (one with ``axial_stiffness``) on ``gear``'s shaft."""
    shaft = gb.gear(gear).shaft
    return next((i for i, b in enumerate(gb.bearings)
                 if b.shaft == shaft and b.axial_stiffness), None)


def axial_record(sig, bearing: int, noise_rms: float, seed: int) -> np.ndarray:
    """The axial housing acceleration (m/s^2), shape ``sig.x.shape``, of the steady state
    of the radial record ``sig`` (:class:`validation.faults.steady.HousingSignal`) at the
    thrust bearing ``bearing``: the same harmonics (no DC, none above the Nyquist
    frequency), period and samples as :func:`validation.faults.steady.housing_signal`."""
    resp, model = sig.response, sig.model
    ka, ca = model.bearing_axial_force_rows(bearing)
    kr, cr = ka[0] / HOUSING_MASS, ca[0] / HOUSING_MASS
    Y = resp.X @ kr + 1j * resp.harmonics * resp.omega * (resp.X @ cr)
    n = int(sig.samples_per_revolution)
    R = int(round(sig.shaft_hz / (resp.omega / (2 * math.pi))))  # revolutions per period
    H = (resp.harmonics.size - 1) // 2
    NL = R * n
    spec = np.zeros(NL // 2 + 1, complex)
    keep = min(H, NL // 2 - 1)
    spec[1: keep + 1] = Y[H + 1: H + keep + 1]
    period = np.fft.irfft(spec * NL, NL)
    clean = np.tile(period, math.ceil(sig.x.size / NL))[: sig.x.size]
    return clean + noise_rms * np.random.default_rng((int(seed), 1)).standard_normal(clean.size)
