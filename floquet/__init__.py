"""Floquet analysis of linear time-periodic systems ``M x'' + C(t) x' + K(t) x = f(t)``.

Hill's hyper-eigenproblem with basis selection (:func:`hill`), the monodromy matrix
(:func:`monodromy`), the fast default route to the basis exponents (:func:`analyze`),
stability over parameter grids (:func:`campbell`, :func:`stability_map`), the response of
piecewise-constant systems (:func:`floquet_response`) and the common period of commensurate
excitations (:func:`common_fundamental`); :func:`from_exudyn` samples an Exudyn system's
linearization (Exudyn is imported inside that function only).
"""

from importlib.metadata import PackageNotFoundError, version

from .auto import analyze, converged_hill
from .errors import FloquetInputError, IncommensurateError, PeriodError, ShapeError
from .exudyn import from_exudyn
from .hill import HillOperator, hill, hill_operator, match_exponents
from .monodromy import fold_exponents, monodromy, monodromy_matrix, unfold_exponents
from .period import common_fundamental, gear_train_frequencies, harmonic_numbers
from .response import ResponseResult, floquet_response
from .result import FloquetResult
from .rigid import RigidBodySplit, split_rigid_body
from .selection import STRATEGIES, HillModes, register_strategy
from .stability import (
    CampbellResult,
    campbell,
    is_stable,
    max_growth_rate,
    scale_variation,
    stability_map,
)
from .system import PeriodicSystem, Piece

try:  # the distribution's version (pyproject.toml) is the single source
    __version__ = version("gearbox-floquet")
except PackageNotFoundError:  # a source tree that was never installed
    __version__ = "0+unknown"
del PackageNotFoundError, version

__all__ = [
    "STRATEGIES",
    "CampbellResult",
    "FloquetInputError",
    "FloquetResult",
    "HillModes",
    "HillOperator",
    "IncommensurateError",
    "PeriodError",
    "PeriodicSystem",
    "Piece",
    "ResponseResult",
    "RigidBodySplit",
    "ShapeError",
    "analyze",
    "campbell",
    "common_fundamental",
    "converged_hill",
    "floquet_response",
    "from_exudyn",
    "fold_exponents",
    "gear_train_frequencies",
    "harmonic_numbers",
    "hill",
    "hill_operator",
    "is_stable",
    "match_exponents",
    "max_growth_rate",
    "monodromy",
    "monodromy_matrix",
    "register_strategy",
    "scale_variation",
    "split_rigid_body",
    "stability_map",
    "unfold_exponents",
]

