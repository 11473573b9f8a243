"""Common fundamental of commensurate excitation frequencies (multi-mesh gearboxes).

Two meshes excite at ``f_1`` and ``f_2``; the system is periodic with the common period when
``f_1 / f_2`` is rational, and its fundamental is the greatest common divisor of the
frequencies (``912.0`` and ``547.2`` Hz -> ``182.4`` Hz, harmonics 5 and 3).  From integer teeth
counts the frequencies are exact rationals of the input speed (:func:`gear_train_frequencies`).
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

from floquet.errors import IncommensurateError, PeriodError

__all__ = ["common_fundamental", "gear_train_frequencies", "harmonic_numbers"]


def _positive(values, name: str) -> list:
    if isinstance(values, list | tuple):
        vals = list(values)
    else:
        vals = list(np.atleast_1d(values).tolist())
    if not vals:
        raise PeriodError(name, "expected at least one frequency")
    for v in vals:
        if isinstance(v, Fraction | int):
            ok = v > 0
        else:
            ok = np.isfinite(float(v)) and float(v) > 0
        if not ok:
            raise PeriodError(name, f"frequencies must be positive and finite, got {v!r}")
    return vals


def common_fundamental(frequencies, *, rtol: float = 1e-9, max_denominator: int = 10000):
    """Greatest common divisor of commensurate frequencies.

    Parameters
    ----------
    frequencies : sequence of float, int or fractions.Fraction, shape (p,)
        Excitation frequencies (any unit; Hz typically).  Ints and Fractions are exact.
    rtol : float
        Floats: each ratio ``f_i / f_0`` must equal a fraction with denominator at most
        ``max_denominator`` within this relative tolerance.
    max_denominator : int

    Returns
    -------
    float or fractions.Fraction
        The fundamental; a Fraction when all inputs are ints/Fractions (exact), else a float.

    Raises
    ------
    IncommensurateError
        When a ratio is not rational within ``rtol`` and ``max_denominator``.

    Examples
    --------
    >>> common_fundamental([912.0, 547.2])
    182.4
    """
    vals = _positive(frequencies, "frequencies")
    if all(isinstance(v, Fraction | int) and not isinstance(v, bool) for v in vals):
        fr = [Fraction(v) for v in vals]
        num = math.gcd(*[(f * _lcm_den(fr)).numerator for f in fr])
        return Fraction(num, _lcm_den(fr))
    f0 = float(vals[0])
    ratios = []
    for v in vals:
        r = float(v) / f0
        q = Fraction(r).limit_denominator(max_denominator)
        if abs(float(q) - r) > rtol * r:
            raise IncommensurateError(
                "frequencies",
                f"{float(v)!r} / {f0!r} = {r!r} is not a ratio of integers up to "
                f"{max_denominator} within rtol={rtol:g}",
            )
        ratios.append(q)
    g = common_fundamental(ratios)  # exact gcd of the ratios
    return f0 * float(g)


def _lcm_den(fracs) -> int:
    return math.lcm(*[f.denominator for f in fracs])


def harmonic_numbers(frequencies, fundamental) -> np.ndarray:
    """Integer harmonic numbers ``round(f_i / fundamental)``, int array (p,)."""
    vals = _positive(frequencies, "frequencies")
    return np.array([int(round(float(Fraction(v) / Fraction(fundamental))
                               if isinstance(fundamental, Fraction) else float(v) / fundamental))
                     for v in vals])


def gear_train_frequencies(input_hz, stages):
    """Exact shaft and mesh frequencies of a serial gear train and their common fundamental.

    Parameters
    ----------
    input_hz : float, int or Fraction
        Input shaft speed (rev/s).
    stages : sequence of (int, int)
        ``(driving teeth, driven teeth)`` per stage, input first.

    Returns
    -------
    dict
        ``shaft_hz`` (p+1 values), ``mesh_hz`` (p), ``fundamental_hz``, ``harmonics`` (mesh
        frequency / fundamental, ints).  Values are floats; ratios are exact.
    """
    if isinstance(input_hz, bool):
        raise PeriodError("input_hz", f"expected a positive number, got {input_hz!r}")
    try:
        f_in = Fraction(input_hz)
    except (TypeError, ValueError):
        raise PeriodError("input_hz", f"expected a positive number, got {input_hz!r}") from None
    if f_in <= 0:
        raise PeriodError("input_hz", f"expected a positive number, got {input_hz!r}")
    shaft = [Fraction(1)]
    mesh = []
    for i, st in enumerate(stages):
        try:
            z1, z2 = st
        except (TypeError, ValueError):
            raise PeriodError(
                f"stages[{i}]", f"expected (driving, driven) teeth, got {st!r}"
            ) from None
        for z in (z1, z2):
            if isinstance(z, bool) or not isinstance(z, int | np.integer) or z < 1:
                raise PeriodError(f"stages[{i}]", f"teeth must be integers >= 1, got {st!r}")
        mesh.append(shaft[-1] * int(z1))
        shaft.append(shaft[-1] * Fraction(int(z1), int(z2)))
    g = common_fundamental(mesh)  # exact, in units of the input speed
    return {
        "shaft_hz": [float(s * f_in) for s in shaft],
        "mesh_hz": [float(m * f_in) for m in mesh],
        "fundamental_hz": float(g * f_in),
        "harmonics": [int(m / g) for m in mesh],
    }
