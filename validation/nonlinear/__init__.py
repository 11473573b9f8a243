"""Nonlinear backlash dynamics of the gearbox and its Exudyn cross-check (the command line
``gearbox-floquet nonlinear`` is :mod:`validation.cli.nonlinear`)."""

from validation.nonlinear.gearbox import (
    gearbox_system,
    nonlinear_data,
    plot_nonlinear,
    with_load,
)

__all__ = [
    "gearbox_system",
    "nonlinear_data",
    "plot_nonlinear",
    "with_load",
]
