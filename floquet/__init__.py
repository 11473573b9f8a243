"""Floquet analysis of linear time-periodic systems ``M x'' + C(t) x' + K(t) x = f(t)``.

Hill's hyper-eigenproblem with basis selection (:func:`hill`), the monodromy matrix
(:func:`monodromy`), stability over parameter grids (:func:`campbell`, :func:`stability_map`),
the response of piecewise-constant systems (:func:`floquet_response`) and the common period of
commensurate excitations (:func:`common_fundamental`).
"""

from .errors import FloquetInputError, IncommensurateError, PeriodError, ShapeError
from .exudyn import from_exudyn
from .hill import HillOperator, hill, hill_operator, match_exponents
from .result import FloquetResult
from .selection import STRATEGIES, register_strategy
from .system import PeriodicSystem, Piece

__all__ = [
    "STRATEGIES",
    "FloquetInputError",
    "FloquetResult",
    "HillOperator",
    "IncommensurateError",
    "PeriodError",
    "PeriodicSystem",
    "Piece",
    "ShapeError",
    "from_exudyn",
    "hill",
    "hill_operator",
    "match_exponents",
    "register_strategy",
]
