"""Exceptions raised by :mod:`floquet` for bad input.

All of them derive from :class:`ValueError`, so ``except ValueError`` keeps working, and they carry
the name of the offending argument in :attr:`FloquetInputError.argument`.
"""

from __future__ import annotations

__all__ = [
    "FloquetInputError",
    "IncommensurateError",
    "PeriodError",
    "ShapeError",
]


class FloquetInputError(ValueError):
    """A bad argument; ``argument`` names it and the message starts with that name."""

    def __init__(self, argument: str, message: str):
        self.argument = argument
        super().__init__(f"{argument}: {message}")


class ShapeError(FloquetInputError):
    """An array argument has the wrong shape, is not finite, or is not square/symmetric."""


class PeriodError(FloquetInputError):
    """A period, duration or frequency is not a positive finite number."""


class IncommensurateError(FloquetInputError):
    """Frequencies have no common fundamental within the requested tolerance."""
