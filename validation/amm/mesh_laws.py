"""Scalar mesh-stiffness laws for the AMM time integration's right-hand side.

:func:`law_function` returns ``k(p)`` (N/m, ``p`` the mesh phase in cycles, a float) for a
mesh model, the same values as ``model.value(p)``.  The spur models go through
:func:`models.gears.mesh_stiffness.scalar_function`; a helical
:class:`models.gears.helical.SlicedStiffness` (the face width cut into ``n`` staggered spur
slices, ``k(p) = (1/n) sum_k k_s(p - s_k)``) is reduced once to an equivalent law, since its
generic ``value`` builds the offsets and a numpy mean at every call (about 0.3 ms, most of
a helical simulation's wall time):

* constant base: the constant;
* sinusoidal base ``m (1 + v cos 2 pi p)``: ``m (1 + v F_1 cos 2 pi p)`` with
  ``F_1 = (1/n) sum_k cos(2 pi s_k)`` (the offsets are symmetric about 0, the sine terms
  cancel), equal to round-off;
* rectangular base: piecewise constant between the sliced switch phases; the level of each
  interval is the generic value at its midpoint (the same floating-point sum), looked up by
  bisection;
* tabulated / potential-energy base (periodic linear interpolation of N samples): the mean
  of the shifted interpolants is linear between the union of the shifted nodes; the generic
  value at those nodes, interpolated linearly, equal to round-off;
* anything else (a faulted or revolution-periodic law): the generic ``value``.

:func:`reference_evaluation` switches the reduction off (every law through
``scalar_function``), for measuring the two side by side (``bench helical``).
"""

from __future__ import annotations

import bisect
import contextlib

import numpy as np

from models.gears.helical import SlicedStiffness
from models.gears.mesh_stiffness import (
    ConstantStiffness,
    RectangularStiffness,
    SinusoidalStiffness,
    TabulatedStiffness,
    scalar_function,
)

__all__ = ["law_function", "reference_evaluation"]

_STATE = {"reduce": True}


@contextlib.contextmanager
def reference_evaluation():
    """Within the block :func:`law_function` returns the generic evaluation of every law
    (``scalar_function(model)``, for a sliced law its numpy ``value``)."""
    old = _STATE["reduce"]
    _STATE["reduce"] = False
    try:
        yield
    finally:
        _STATE["reduce"] = old


def law_function(model):
    """``k(p)``: the stiffness (N/m) of ``model`` at one mesh phase ``p`` (cycles, float).

    Parameters
    ----------
    model : mesh stiffness model
        Any model of :mod:`models.gears.mesh_stiffness` or a
        :class:`~models.gears.helical.SlicedStiffness`.

    Returns
    -------
    callable
        ``float -> float``, the values of ``model.value`` (to round-off for the reduced
        sliced laws, see the module notes).
    """
    if not (_STATE["reduce"] and isinstance(model, SlicedStiffness)):
        return scalar_function(model)
    base, s = model.base, model.offsets
    if s.size == 1:
        return scalar_function(base)
    if isinstance(base, ConstantStiffness):
        return scalar_function(base)
    if isinstance(base, SinusoidalStiffness):
        f1 = float(np.mean(np.cos(2 * np.pi * s)))
        return scalar_function(SinusoidalStiffness(base.mean, base.variation * f1))
    if isinstance(base, RectangularStiffness):
        return _staircase(model)
    if isinstance(base, TabulatedStiffness) and type(base).value is TabulatedStiffness.value:
        return _piecewise_linear(model, len(base.samples))
    return scalar_function(model)


def _staircase(model: SlicedStiffness):
    """The sliced rectangular law as a lookup of its levels between switch phases."""
    sw = list(model.switch_phases())
    if not sw:
        return scalar_function(model)
    edges = [0.0, *sw, 1.0]
    mids = np.array([0.5 * (a + b) for a, b in zip(edges[:-1], edges[1:], strict=True)])
    levels = [float(v) for v in model.value(mids)]

    def stair(p):
        return levels[bisect.bisect_right(sw, p % 1.0)]

    return stair


def _piecewise_linear(model: SlicedStiffness, n_samples: int):
    """The sliced periodic piecewise-linear law on the union of its shifted nodes."""
    nodes = np.mod(np.add.outer(np.arange(n_samples) / n_samples, model.offsets), 1.0)
    x = np.unique(np.concatenate([nodes.ravel(), [0.0]]))
    x = x[(np.diff(x, prepend=-1.0) > 1e-12) & (x < 1.0 - 1e-12)]  # 0 kept, no near pairs
    x = np.append(x, 1.0)
    y = np.asarray(model.value(x), float)
    xs, ys = [float(v) for v in x], [float(v) for v in y]
    last = len(xs) - 2

    def lin(p):
        q = p % 1.0
        i = min(bisect.bisect_right(xs, q) - 1, last)
        a = xs[i]
        return ys[i] + (q - a) * (ys[i + 1] - ys[i]) / (xs[i + 1] - a)

    return lin
