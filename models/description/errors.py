"""The error and warning types of the gearbox description (imported by every layer, importing none).

An invalid value raises :class:`DescriptionError` (a ``ValueError``) whose one-line message
names the field path, the value and what was expected; a legal but implausible value gives a
:class:`DescriptionWarning`.  The gear modules (:mod:`models.gears`) raise the same error for
what they check, so this module imports nothing of the project.
"""

from __future__ import annotations

from typing import Any

__all__ = ["DescriptionError", "DescriptionWarning"]


class DescriptionError(ValueError):
    """An invalid gearbox description; the message names the field path and value."""

    def __init__(self, path: str, value: Any, expected: str):
        self.path = path
        self.value = value
        self.expected = expected
        super().__init__(f"{path} = {value!r}: expected {expected}")


class DescriptionWarning(UserWarning):
    """A legal but implausible value; the message names the field and the likely fix."""
