"""The result types of the analyses behind the command line and the sweeps.

Each is a :class:`floquet.resultstyle.ResultBunch`: a dict with attribute access holding
exactly the keys the analysis always returned (so the command line's JSON of it is
unchanged), with the units of its arrays, a one-line repr, an HTML repr, a table and NPZ
save / load.  They live here, below :mod:`validation.analyses` and
:mod:`validation.faults.floquet`, because both produce a :class:`FloquetData`.
"""

from __future__ import annotations

from floquet.resultstyle import ResultBunch

__all__ = ["ModesData", "FloquetData", "SimulateData"]


class ModesData(ResultBunch):
    """Natural frequencies at mean mesh stiffness (:func:`validation.analyses.modes_data`).

    Keys: ``model``, ``n_dof``, ``frequencies_hz`` (n_modes,) Hz, ``rigid_body_modes``,
    and for the AMM ``basis``, ``modes_per_plane``, ``damping_ratio`` (n_modes,),
    ``damped_frequencies_hz`` (n_modes,) Hz, ``torsional_fraction`` (n_modes,), ``labels``;
    for the Exudyn models their build options.
    """

    UNITS = {"frequencies_hz": "Hz", "damping_ratio": "-", "damped_frequencies_hz": "Hz",
             "torsional_fraction": "-"}
    DESCRIPTIONS = {
        "frequencies_hz": "undamped natural frequencies, ascending",
        "damping_ratio": "modal damping ratio (NaN: overdamped)",
        "damped_frequencies_hz": "damped natural frequencies",
        "torsional_fraction": "share of the kinetic energy in torsion"}


class FloquetData(ResultBunch):
    """Floquet exponents of the linear periodic model (:func:`validation.analyses.floquet_data`).

    Keys: ``model``, ``method``, ``fundamental_hz`` (Hz), ``harmonics``, ``hill_size``,
    ``frequencies_hz`` (m,) Hz, ``exponents`` (m, 2) rad/s as ``[Re, Im]``,
    ``multipliers_abs`` (m,), ``stable``, ``stability_determined``, ``max_growth_rate``
    (1/s), ``rigid_body_modes``, ``success``, ``message``, ``stiffness_truncation_error``,
    ``reduction`` (dict or None), ``n_dof``, ``route``, ``error_estimate``; over a long
    period also ``exponent_error_estimate``, ``undetermined`` and ``long_period``.
    """

    UNITS = {"fundamental_hz": "Hz", "frequencies_hz": "Hz", "exponents": "rad/s",
             "multipliers_abs": "-", "max_growth_rate": "1/s",
             "stiffness_truncation_error": "-"}
    DESCRIPTIONS = {
        "frequencies_hz": "|Im(exponent)| / 2 pi of the basis exponents",
        "exponents": "basis Floquet exponents as [Re, Im]",
        "multipliers_abs": "|Floquet multiplier|"}


class SimulateData(ResultBunch):
    """Time response on a uniform grid (:func:`validation.analyses.simulate_data`).

    Keys: ``model``, ``t`` (n_t,) s, ``signals`` {name: (n_t,)} (``<gear>.angular_velocity``
    rad/s, ``<gear>.y`` / ``.z`` m, ``<mesh>.deflection`` m, ``<mesh>.force`` N,
    ``<mesh>.transmission_error`` m, ``<bearing>.force_y`` / ``.force_z`` N),
    ``wall_time_s``, ``realtime_factor`` (simulated s per wall s), ``method``.
    """

    UNITS = {"t": "s", "wall_time_s": "s"}
    DESCRIPTIONS = {"t": "output times", "signals": "signals by name (unit in the name's kind)"}

    def _unit(self, key: str) -> str:
        if key.startswith("signals/"):
            kind = key.rsplit(".", 1)[-1]
            return {"angular_velocity": "rad/s", "y": "m", "z": "m", "deflection": "m",
                    "force": "N", "transmission_error": "m", "force_y": "N",
                    "force_z": "N"}.get(kind, "")
        return super()._unit(key)
