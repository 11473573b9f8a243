"""``START:STOP:N`` speed ranges of the command line (shared by ``campbell`` and
``nonlinear``; each command words its own error message and range rules):
:func:`validation.cli.campbell.parse_speeds` gives the speeds of a Campbell diagram (a range
or a list, ascending), :func:`validation.cli.nonlinear.parse_speed_range` the interval of a
continuation (``START`` may exceed ``STOP``)."""

from __future__ import annotations

__all__ = ["split_range"]


def split_range(text: str) -> tuple[float, float, int]:
    """``"START:STOP:N"`` -> ``(START, STOP, N)`` as (float, float, int).

    Raises
    ------
    ValueError
        Not three ``:``-separated fields, or a field that is not a number (N: an integer).
        The caller turns it into its own one-line message naming the option.
    """
    parts = str(text).split(":")
    if len(parts) != 3:
        raise ValueError(f"{text!r}: expected START:STOP:N")
    return float(parts[0]), float(parts[1]), int(parts[2])
