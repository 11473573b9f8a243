"""Periodic orbits of nonlinear periodic systems with backlash-type elements.

``M x'' + C x' + K x + sum_i w_i g_i(tau, w_i . x, w_i . x') = s F(tau)``, ``tau = omega t``:
harmonic balance with AFT (:func:`harmonic_balance`), shooting exact through the contact
switches (:func:`shooting`), Floquet stability of the orbits (:func:`orbit_multipliers`,
:func:`hill_multipliers`), pseudo-arclength continuation with folds and bifurcations
(:func:`continuation`) and branch switching at period doubling
(:func:`switch_period_doubling`).  Imports nothing of the project but :mod:`floquet`.
"""

from floquet.nonlinear.continuation import (
    Bifurcation,
    Branch,
    continuation,
    subharmonic_fraction,
    switch_period_doubling,
)
from floquet.nonlinear.hbm import HarmonicBalance, HBMSolution, harmonic_balance
from floquet.nonlinear.laws import BacklashLaw, CallableLaw, cubic_law
from floquet.nonlinear.shooting import ShootingResult, integrate_period, shooting
from floquet.nonlinear.stability import (
    classify,
    hill_multipliers,
    orbit_monodromy,
    orbit_multipliers,
)
from floquet.nonlinear.system import NonlinearSystem

__all__ = [
    "BacklashLaw",
    "Bifurcation",
    "Branch",
    "CallableLaw",
    "HBMSolution",
    "HarmonicBalance",
    "NonlinearSystem",
    "ShootingResult",
    "classify",
    "continuation",
    "cubic_law",
    "harmonic_balance",
    "hill_multipliers",
    "integrate_period",
    "orbit_monodromy",
    "orbit_multipliers",
    "shooting",
    "subharmonic_fraction",
    "switch_period_doubling",
]
